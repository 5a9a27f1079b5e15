"""Univariate sensitivity, the thesis method (spec 3.4).

Each design parameter is varied alone by a list of percentages, the status is rerun,
and for every status figure the report gives

* the %-change per parameter and variation, ``100 (value - baseline) / baseline``;
* the trend (increasing, decreasing, flat, non-monotonic) over the variations;
* the sensitivity matrix, ``sensitivity = performance variation % / parameter variation %``
  (spec 3.4), here the least-squares slope through the origin over all variations of the
  parameter, ``s = Σ x y / Σ x²`` (x = applied change %, y = figure change %); for a single
  variation this is exactly the thesis's ratio.

With several vehicles (the thesis used its sedan, SUV and sport architectures) the
%-changes are averaged over the vehicles at each requested variation, as the thesis's
Tables 14-24 are. The applied change of integer parameters (cells) differs from the
requested one; the tables use the applied change (averaged over vehicles).
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from bevtarget.errors import InputError
from bevtarget.io.plots import save_figure
from bevtarget.loader import load_vehicle
from bevtarget.procedures.status import run_status
from bevtarget.sensitivity.evaluate import (
    ProgressArg,
    default_outputs,
    figure_label,
    figure_procedures,
    procedures_for,
    run_jobs,
)
from bevtarget.sensitivity.parameters import get_parameter, not_applicable, resolve_parameters
from bevtarget.vehicle.schema import Vehicle

FLAT_PCT = 1e-3  # |change| below this [%] everywhere: the figure does not respond ("flat")
TREND_SYMBOLS = {"increasing": "↑", "decreasing": "↓", "flat": "=", "non-monotonic": "~", "n/a": ""}

MEAN = "mean"  # vehicle name used for the average over the vehicles


def _trend(xs: np.ndarray, ys: np.ndarray) -> str:
    ok = np.isfinite(ys)
    if ok.sum() < 1:
        return "n/a"
    x = np.append(xs[ok], 0.0)
    y = np.append(ys[ok], 0.0)
    order = np.argsort(x)
    y = y[order]
    if np.max(np.abs(y)) < FLAT_PCT:
        return "flat"
    dy = np.diff(y)
    if np.all(dy >= -FLAT_PCT):
        return "increasing"
    if np.all(dy <= FLAT_PCT):
        return "decreasing"
    return "non-monotonic"


def _slope(xs: np.ndarray, ys: np.ndarray) -> float:
    ok = np.isfinite(ys) & np.isfinite(xs) & (xs != 0)
    if not ok.any():
        return float("nan")
    x, y = xs[ok], ys[ok]
    return float(np.dot(x, y) / np.dot(x, x))


@dataclass(frozen=True)
class UnivariateResult:
    """Outcome of :func:`univariate`.

    Attributes
    ----------
    vehicles : tuple of str
        Names of the vehicles analysed.
    coupled : bool
        Whether cell-count changes carried their pack mass into the curb mass.
    params, outputs : tuple of str
        Parameters varied and figures reported.
    baselines : dict
        Vehicle name -> figure -> baseline value (figure units).
    long : DataFrame
        One row per vehicle, parameter, variation and figure: ``vehicle, parameter,
        requested_pct, applied_pct, figure, baseline, value, change_pct, sensitivity``.
    notes : tuple of str
        Rounding of integer parameters, coupling, parameters that do not apply.
    """

    vehicles: tuple[str, ...]
    coupled: bool
    params: tuple[str, ...]
    outputs: tuple[str, ...]
    baselines: dict[str, dict[str, float]]
    long: pd.DataFrame
    notes: tuple[str, ...] = ()
    n_statuses: int = 0
    elapsed_s: float = 0.0
    errors: dict[str, str] = field(default_factory=dict)

    # ------------------------------------------------------------------ views
    def _rows(self, vehicle: str | None) -> pd.DataFrame:
        """Per (parameter, requested_pct, figure): applied_pct and change_pct, one vehicle or the mean."""
        df = self.long
        if vehicle is None and len(self.vehicles) == 1:
            vehicle = self.vehicles[0]
        if vehicle is not None and vehicle != MEAN:
            if vehicle not in self.vehicles:
                raise InputError([f"vehicle '{vehicle}' is not in this analysis ({', '.join(self.vehicles)})"])
            return df[df["vehicle"] == vehicle][["parameter", "requested_pct", "figure", "applied_pct",
                                                 "change_pct"]]
        g = df.groupby(["parameter", "requested_pct", "figure"], sort=False)
        # a vehicle without a value makes the mean NaN: a missing value is never averaged away
        return g[["applied_pct", "change_pct"]].agg(lambda s: s.mean(skipna=False)).reset_index()

    def changes(self, vehicle: str | None = None) -> pd.DataFrame:
        """%-change of every figure (columns) per parameter and variation (rows); ``vehicle=None``: the mean."""
        r = self._rows(vehicle)
        keys = list(dict.fromkeys(zip(r["parameter"], r["requested_pct"], strict=True)))
        wide = r.set_index(["parameter", "requested_pct", "figure"])["change_pct"].unstack("figure")
        wide = wide.reindex(pd.MultiIndex.from_tuples(keys, names=["parameter", "requested_pct"]))
        ap = r.groupby(["parameter", "requested_pct"], sort=False)["applied_pct"].mean()
        wide.insert(0, "applied_pct", ap.reindex(wide.index))
        cols = ["applied_pct"] + [o for o in self.outputs if o in wide.columns]
        return wide[cols]

    def matrix(self, vehicle: str | None = None) -> pd.DataFrame:
        """Sensitivity (figure % / parameter %): figures as rows, parameters as columns."""
        r = self._rows(vehicle)
        out = pd.DataFrame(index=list(self.outputs), columns=list(self.params), dtype=float)
        for (p, f), g in r.groupby(["parameter", "figure"], sort=False):
            out.loc[f, p] = _slope(g["applied_pct"].to_numpy(float), g["change_pct"].to_numpy(float))
        return out

    def trend(self, vehicle: str | None = None) -> pd.DataFrame:
        """Trend of each figure (rows) against each parameter (columns)."""
        r = self._rows(vehicle)
        out = pd.DataFrame("n/a", index=list(self.outputs), columns=list(self.params), dtype=object)
        for (p, f), g in r.groupby(["parameter", "figure"], sort=False):
            out.loc[f, p] = _trend(g["applied_pct"].to_numpy(float), g["change_pct"].to_numpy(float))
        return out

    def curve(self, parameter: str, figure: str, vehicle: str | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Points (applied change %, figure change %) incl. (0, 0), sorted: the rule-based interpolant."""
        p = get_parameter(parameter).name
        r = self._rows(vehicle)
        g = r[(r["parameter"] == p) & (r["figure"] == figure)]
        x = np.append(g["applied_pct"].to_numpy(float), 0.0)
        y = np.append(g["change_pct"].to_numpy(float), 0.0)
        ok = np.isfinite(x) & np.isfinite(y)
        x, y = x[ok], y[ok]
        # duplicate x (an integer change that rounds to zero): keep the mean
        ux, inv = np.unique(x, return_inverse=True)
        uy = np.bincount(inv, weights=y) / np.bincount(inv)
        return ux, uy

    # ------------------------------------------------------------------ output
    def labelled_matrix(self, vehicle: str | None = None) -> pd.DataFrame:
        m = self.matrix(vehicle)
        m.index = [figure_label(f) for f in m.index]
        m.columns = [get_parameter(p).label for p in m.columns]
        return m

    def sheets(self) -> dict[str, pd.DataFrame]:
        """Sheets of the Excel workbook (sensitivity matrix, trends, %-changes, raw rows)."""
        out: dict[str, pd.DataFrame] = {}
        who = [MEAN] if len(self.vehicles) > 1 else []
        for v in who + list(self.vehicles):
            tag = "" if v == self.vehicles[0] and len(self.vehicles) == 1 else f" {v}"
            out[f"matrix{tag}"[:31]] = self.labelled_matrix(v)
            t = self.trend(v).replace(TREND_SYMBOLS)
            t.index = [figure_label(f) for f in t.index]
            out[f"trend{tag}"[:31]] = t
            c = self.changes(v).T
            c.index = ["Applied change [%]"] + [figure_label(f) for f in c.index[1:]]
            out[f"changes{tag}"[:31]] = c
        info = pd.DataFrame({"item": ["vehicles", "coupled", "statuses", "elapsed [s]"] + ["note"] * len(self.notes),
                             "value": [", ".join(self.vehicles),
                                       "yes: cell-count changes carry their pack mass into the curb mass"
                                       if self.coupled else "no: curb mass held when cell counts change",
                                       self.n_statuses, round(self.elapsed_s, 2)] + list(self.notes)})
        out["info"] = info
        out["rows"] = self.long
        return out

    def write_excel(self, path: Path) -> Path:
        """Write :meth:`sheets` to an .xlsx file (atomic)."""
        import os

        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.stem + ".tmp.xlsx")
        with pd.ExcelWriter(tmp, engine="openpyxl") as xw:
            for name, df in self.sheets().items():
                df.to_excel(xw, sheet_name=name, index=name != "rows")
        os.replace(tmp, path)
        return path

    def plot_heatmap(self, path: Path, vehicle: str | None = None) -> Path:
        """PNG heatmap of the sensitivity matrix (annotated)."""
        from bevtarget.sensitivity.global_ import _plt

        plt = _plt()
        m = self.labelled_matrix(vehicle)
        vals = m.to_numpy(float)
        vmax = float(np.nanmax(np.abs(vals))) if np.isfinite(vals).any() else 1.0
        vmax = min(max(vmax, 1e-6), 2.0)
        fig, ax = plt.subplots(figsize=(2.0 + 0.9 * m.shape[1], 1.5 + 0.32 * m.shape[0]))
        im = ax.imshow(np.nan_to_num(vals), cmap="RdBu_r", vmin=-vmax, vmax=vmax, aspect="auto")
        ax.set_xticks(range(m.shape[1]), m.columns, rotation=40, ha="right", fontsize=8)
        ax.set_yticks(range(m.shape[0]), m.index, fontsize=7)
        for i in range(m.shape[0]):
            for j in range(m.shape[1]):
                v = vals[i, j]
                ax.text(j, i, "" if not np.isfinite(v) else f"{v:.2f}", ha="center", va="center", fontsize=6,
                        color="white" if np.isfinite(v) and abs(v) > 0.6 * vmax else "black")
        who = vehicle or (self.vehicles[0] if len(self.vehicles) == 1 else "mean of " + ", ".join(self.vehicles))
        ax.set_title(f"Sensitivity [% / %], {who}" + (" (coupled)" if self.coupled else " (decoupled)"), fontsize=9)
        fig.colorbar(im, ax=ax, shrink=0.6, label="figure change % / parameter change %")
        return save_figure(fig, path, dpi=130)

    def to_json_dict(self) -> dict[str, Any]:
        who = [MEAN] if len(self.vehicles) > 1 else []
        return {
            "vehicles": list(self.vehicles),
            "coupled": self.coupled,
            "parameters": list(self.params),
            "outputs": list(self.outputs),
            "baselines": self.baselines,
            "matrix": {v: self.matrix(v).to_dict() for v in who + list(self.vehicles)},
            "trend": {v: self.trend(v).to_dict() for v in who + list(self.vehicles)},
            "changes": self.long.to_dict(orient="records"),
            "notes": list(self.notes),
            "n_statuses": self.n_statuses,
            "elapsed_s": self.elapsed_s,
        }


def _unique_names(vehicles: list[Vehicle]) -> list[str]:
    seen: dict[str, int] = {}
    out = []
    for v in vehicles:
        n = v.name
        if n in seen:
            seen[n] += 1
            n = f"{n}#{seen[v.name]}"
        else:
            seen[n] = 1
        out.append(n)
    return out


def univariate(vehicles: Vehicle | str | Sequence[Vehicle | str], params: Sequence[str] | None = None, *,
               variations: Mapping[str, Sequence[float]] | None = None, outputs: Sequence[str] | None = None,
               coupled: bool = True, workers: int | None = None, scheduler: str | None = None,
               progress: ProgressArg = False) -> UnivariateResult:
    """Vary each parameter alone and tabulate the %-change of every figure.

    Parameters
    ----------
    vehicles : Vehicle, str or sequence
        One vehicle or several (the %-changes are then averaged over them).
    params : sequence of str, optional
        Parameter names or aliases (default: every registered parameter).
    variations : mapping, optional
        Parameter -> variations in **percent** (default: the parameter's ``variations_pct``).
    outputs : sequence of str, optional
        Figure keys (default: every finite figure of the first vehicle's status, diagnostics left out).
    coupled : bool
        Cell-count changes carry their pack mass into the curb mass (default) or not.
    workers, scheduler, progress
        Executor and progress (see :func:`bevtarget.sensitivity.evaluate.evaluate`).

    Returns
    -------
    UnivariateResult
    """
    t0 = time.perf_counter()
    if isinstance(vehicles, Vehicle | str):
        vehicles = [vehicles]
    vs = [load_vehicle(v) for v in vehicles]
    if not vs:
        raise InputError(["univariate sensitivity needs at least one vehicle"])
    names = _unique_names(vs)
    plist = resolve_parameters(params)
    var: dict[str, list[float]] = {p.name: list(p.variations_pct) for p in plist}
    for k, vals in (variations or {}).items():
        p = get_parameter(k)
        if p.name not in var:
            plist.append(p)
        vals = [float(x) for x in vals if float(x) != 0.0]
        if not vals:
            raise InputError([f"variations of '{p.name}': give at least one non-zero percentage"])
        var[p.name] = vals
    base_status = [run_status(v) for v in vs]
    fmap = figure_procedures(base_status[0])
    outs = list(outputs) if outputs else default_outputs(base_status[0])
    tests = procedures_for(outs, fmap)
    baselines = {n: {o: (np.nan if st.figures.get(o) is None else float(st.figures[o])) for o in outs}
                 for n, st in zip(names, base_status, strict=True)}

    notes: list[str] = []
    jobs: list[tuple[int, str, float]] = []
    for vi, v in enumerate(vs):
        for p in plist:
            why = not_applicable(p, v)
            if why:
                notes.append(why + " (left out)")
                continue
            for pct in var[p.name]:
                jobs.append((vi, p.name, pct))
    if not jobs:
        raise InputError(["no parameter applies to the given vehicle(s): " + "; ".join(notes)])
    pnames = [p.name for p in plist]
    X = np.zeros((len(jobs), len(pnames)))
    for r, (_, pn, pct) in enumerate(jobs):
        X[r, pnames.index(pn)] = pct / 100.0
    vidx = np.array([j[0] for j in jobs])
    ev = run_jobs(vs, vidx, X, pnames, outs, tests=tests, coupled=coupled, workers=workers, scheduler=scheduler,
                  progress=progress, description="sensitivity")
    rows = []
    errors: dict[str, str] = {}
    for r, (vi, pn, pct) in enumerate(jobs):
        applied = float(ev.applied[r, pnames.index(pn)]) * 100.0
        if r in ev.errors:
            errors[f"{names[vi]} {pn} {pct:+g} %"] = ev.errors[r]
        for k, o in enumerate(outs):
            b = baselines[names[vi]][o]
            val = ev.Y[r, k]
            ch = 100.0 * (val - b) / b if np.isfinite(b) and b != 0 and np.isfinite(val) else np.nan
            sens = ch / applied if np.isfinite(ch) and applied not in (0.0,) and np.isfinite(applied) else np.nan
            rows.append({"vehicle": names[vi], "parameter": pn, "requested_pct": pct, "applied_pct": applied,
                         "figure": o, "baseline": b, "value": val, "change_pct": ch, "sensitivity": sens})
    # rounding notes (integer parameters), once per vehicle/parameter/variation
    for r, (vi, pn, pct) in enumerate(jobs):
        a = float(ev.applied[r, pnames.index(pn)]) * 100.0
        if get_parameter(pn).integer and np.isfinite(a) and abs(a - pct) > 1e-9:
            notes.append(f"{names[vi]}: {pn} {pct:+g} % requested, {a:+.2f} % applied (whole cells)")
    notes.append("coupled: cell-count changes carry their pack mass into the curb mass" if coupled
                 else "decoupled: cell-count changes keep the curb mass (pack mass change neglected)")
    for k, e in errors.items():
        notes.append(f"failed: {k}: {e}")
    for n, st in zip(names, base_status, strict=True):
        for o, why in st.invalid_reasons.items():
            if o in outs:
                notes.append(f"{n}: baseline {o} withheld: {why}")
    notes.extend(ev.nan_report())
    long = pd.DataFrame(rows)
    used = [p for p in pnames if (long["parameter"] == p).any()]
    return UnivariateResult(tuple(names), coupled, tuple(used), tuple(outs), baselines, long, tuple(notes),
                            n_statuses=len(jobs) + len(vs), elapsed_s=time.perf_counter() - t0, errors=errors)
