"""Rule-based prediction of a changed vehicle's status (spec 3.5.1).

The thesis predicts the status of a vehicle whose parameters change from the
univariate sensitivity data, without simulating: for each changed parameter the
%-change of every figure is read off its sensitivity curve by linear interpolation
(the curve through the analysed variations and the origin; outside the analysed range
the end segment is extended), and the effects of the parameters are added:

    predicted = baseline x (1 + Σ_i Δ_i(change_i) / 100)

The curves are vehicle-specific (default: the analysis of the vehicle itself) or
averaged over a set of reference vehicles, as the thesis did with its sedan, SUV and
sport architectures (:data:`THESIS_REFERENCE_CODES`). The prediction takes
milliseconds; :func:`rule_based` then simulates the changed vehicle and reports per
figure baseline / rule based / simulated / reliability, with

    reliability = 1 - |rule - simulated| / |simulated|        (spec 3.5.1)

and the mean reliability (the thesis reports 99.21 % on its example of Tables 25-26,
:func:`thesis_example_vehicle` and :data:`THESIS_TABLE26_CHANGES_PCT`).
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
from bevtarget.sensitivity.evaluate import ProgressArg, figure_label
from bevtarget.sensitivity.parameters import apply_changes, get_parameter
from bevtarget.sensitivity.univariate import MEAN, UnivariateResult, univariate
from bevtarget.vehicle.load import with_overrides
from bevtarget.vehicle.schema import Vehicle

#: The thesis's reference architectures for the averaged sensitivity (spec Table 13: sedan, SUV, sport).
THESIS_REFERENCE_CODES: tuple[str, ...] = ("111111011011", "5222211011021", "8333333022012")

#: The parameter changes of the thesis's optimization example (spec Table 26) [%].
THESIS_TABLE26_CHANGES_PCT: dict[str, float] = {
    "drag_coefficient": 3.0, "frontal_area_m2": -3.0, "curb_mass_kg": 5.0, "friction_coefficient": -2.0,
    "rolling_resistance_kg_per_t": 5.0, "front_torque_share": 0.0, "gear_ratio_front": -2.0,
    "gear_ratio_rear": -4.0, "cells_series": 0.0, "cells_parallel": 0.0,
}

#: Baseline of the thesis's example (spec Table 25).
THESIS_TABLE25: dict[str, float] = {
    "usable_energy_kwh": 105.0, "drag_coefficient": 0.26, "frontal_area_m2": 2.7, "curb_mass_kg": 2326.0,
    "friction_coefficient": 1.15, "rolling_resistance_kg_per_t": 8.4, "aux_load_w": 300.0,
    "gear_ratio_front": 9.19, "gear_ratio_rear": 9.19, "rolling_radius_m": 0.390,
}


def reference_vehicles() -> list[Vehicle]:
    """The thesis's three reference architectures (spec Table 13), composed from the catalog."""
    from bevtarget.architecture import compose_vehicle

    return [compose_vehicle(c) for c in THESIS_REFERENCE_CODES]


def thesis_example_vehicle() -> Vehicle:
    """The baseline of the thesis's rule-based example (spec Table 25).

    Built from the thesis SUV architecture ``5222211011021`` (the Table 13 SUV: 2 front +
    1 rear MTR1 with TRSM1 9.19, 0.39 m wheels, curb mass 2326 kg in Table 13) with the
    Table 25 values written over it: Cx 0.260, S 2.7 m², curb mass 2326 kg, μ 1.15,
    rolling resistance 8.4 kg/t, auxiliary load 300 W, gear ratios 9.19, rolling radius
    0.390 m, and the pack's cells in parallel raised until the usable energy is the
    nearest to 105 kWh (same cell and series count as the SUV's HVBS 5).
    """
    from bevtarget.architecture import compose_vehicle
    from bevtarget.components.battery import usable_energy_wh

    v = compose_vehicle(THESIS_REFERENCE_CODES[1])
    per_parallel_kwh = usable_energy_wh(v.battery) / 1000.0 / v.battery.pack.cells_parallel
    n_par = int(round(THESIS_TABLE25["usable_energy_kwh"] / per_parallel_kwh))
    t = THESIS_TABLE25
    ov: dict[str, Any] = {
        "name": "thesis Table 25 example (SUV 5222211011021, 105 kWh)",
        "body.drag_coefficient": t["drag_coefficient"], "body.frontal_area_m2": t["frontal_area_m2"],
        "body.curb_mass_kg": t["curb_mass_kg"],
        # aux_load_w = 12 V + HV loads (the database column): Table 25's 300 W is all on the 12 V side
        "auxiliaries.lv_load_w": t["aux_load_w"], "auxiliaries.hv_load_w": 0.0,
        "battery.pack.cells_parallel": n_par,
    }
    for side in ("front", "rear"):
        ov[f"{side}.tire.friction_coefficient"] = t["friction_coefficient"]
        ov[f"{side}.tire.rolling_resistance_kg_per_t"] = t["rolling_resistance_kg_per_t"]
        ov[f"{side}.tire.rolling_radius_m"] = t["rolling_radius_m"]
        if getattr(v, side).drive is not None:
            ov[f"{side}.drive.transmission.ratio"] = t[f"gear_ratio_{side}"]
    src = dict(v.sources)
    for k in ov:
        if k != "name":
            src[k] = "spec Table 25 (baseline of the rule-based optimization example)"
    src["battery.pack.cells_parallel"] = (f"{n_par} in parallel: the usable energy nearest to spec Table 25's "
                                          "UBE of 105 kWh with the SUV's cell and series count")
    ov["sources"] = src
    return with_overrides(v, ov)


# ----------------------------------------------------------------- the rule
class RuleModel:
    """Linear-interpolation rule built from a univariate sensitivity analysis.

    Parameters
    ----------
    sensitivity : UnivariateResult
        The analysis the curves come from.
    vehicle : str, optional
        Which vehicle's curves (a name in ``sensitivity.vehicles``); ``None``: the
        only vehicle, or the mean over all vehicles when there are several.
    """

    def __init__(self, sensitivity: UnivariateResult, vehicle: str | None = None):
        self.sensitivity = sensitivity
        if vehicle is None:
            vehicle = sensitivity.vehicles[0] if len(sensitivity.vehicles) == 1 else MEAN
        self.vehicle = vehicle
        self.mode = ("vehicle-specific" if vehicle != MEAN
                     else "averaged over " + ", ".join(sensitivity.vehicles))
        self.outputs = list(sensitivity.outputs)
        self.params = list(sensitivity.params)
        # curves[param] = (x %, Y % of shape (n_points, K)), through the origin
        self._curves: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        rows = sensitivity._rows(vehicle)
        for p in self.params:
            g = rows[rows["parameter"] == p]
            wide = g.pivot_table(index="applied_pct", columns="figure", values="change_pct", aggfunc="mean",
                                 dropna=False)
            wide.loc[0.0] = 0.0
            wide = wide.sort_index()
            xs = wide.index.to_numpy(float)
            ys = np.full((len(xs), len(self.outputs)), np.nan)
            for k, o in enumerate(self.outputs):
                if o in wide.columns:
                    ys[:, k] = _interp_extrap(xs, xs, wide[o].to_numpy(float))
            self._curves[p] = (xs, ys)

    def range_pct(self, parameter: str) -> tuple[float, float]:
        xs, _ = self._curves[get_parameter(parameter).name]
        return float(xs.min()), float(xs.max())

    def predict_changes_pct(self, changes_pct: Mapping[str, float]) -> tuple[np.ndarray, list[str]]:
        """Summed %-change of every output (array aligned with ``outputs``) and notes."""
        total = np.zeros(len(self.outputs))
        notes = []
        for name, c in changes_pct.items():
            if c == 0:
                continue
            p = get_parameter(name).name
            if p not in self._curves:
                raise InputError([f"no sensitivity data for '{p}': analysed parameters are {', '.join(self.params)}"])
            xs, ys = self._curves[p]
            lo, hi = xs.min(), xs.max()
            if c < lo - 1e-9 or c > hi + 1e-9:
                notes.append(f"{p} {c:+.2f} % is outside the analysed range [{lo:+.2f}, {hi:+.2f}] %: extrapolated")
            total += _segment(c, xs, ys)
        return total, notes

    def predict(self, baseline: Mapping[str, float | None], changes_pct: Mapping[str, float]) -> dict[str, float]:
        """Predicted figures: ``baseline x (1 + Σ %-changes / 100)``."""
        total, _ = self.predict_changes_pct(changes_pct)
        out = {}
        for k, o in enumerate(self.outputs):
            b = baseline.get(o)
            out[o] = float("nan") if b is None or not np.isfinite(b) else float(b) * (1.0 + total[k] / 100.0)
        return out


def _segment(c: float, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """Row of ``ys`` linearly interpolated at ``c`` (end segments extended), all columns at once."""
    if len(xs) == 1:
        return ys[0].copy()
    i = int(np.clip(np.searchsorted(xs, c), 1, len(xs) - 1))
    w = (c - xs[i - 1]) / (xs[i] - xs[i - 1])
    return ys[i - 1] + w * (ys[i] - ys[i - 1])


def _interp_extrap(xq: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Piecewise-linear interpolation; linear extension of the end segments outside [x0, xn]."""
    ok = np.isfinite(y)
    x, y = x[ok], y[ok]
    if len(x) == 0:
        return np.full(len(xq), np.nan)
    if len(x) == 1:
        return np.full(len(xq), y[0])
    out = np.interp(xq, x, y)
    lo, hi = xq < x[0], xq > x[-1]
    out[lo] = y[0] + (xq[lo] - x[0]) * (y[1] - y[0]) / (x[1] - x[0])
    out[hi] = y[-1] + (xq[hi] - x[-1]) * (y[-1] - y[-2]) / (x[-1] - x[-2])
    return out


# ----------------------------------------------------------------- check against the simulation
@dataclass(frozen=True)
class RuleBasedReport:
    """Baseline / rule based / simulated / reliability per figure (spec 3.5.1, Table 27).

    ``table`` columns: figure, label, baseline, rule_based, simulated, reliability (NaN
    where the simulation gives no value or zero). ``mean_reliability`` is over every
    figure with a reliability; ``mean_reliability_changed`` only over the figures the
    change actually moves (|simulated - baseline| > 1e-6 relative), which the overall mean
    flatters with the unaffected ones.
    """

    vehicle: str
    mode: str
    requested_pct: dict[str, float]
    applied_pct: dict[str, float]
    table: pd.DataFrame
    mean_reliability: float
    mean_reliability_changed: float
    predict_ms: float
    simulate_s: float | None
    coupled: bool
    notes: tuple[str, ...] = ()
    changed_vehicle: Vehicle | None = field(default=None, repr=False)

    def to_json_dict(self) -> dict[str, Any]:
        return {
            "vehicle": self.vehicle, "mode": self.mode, "coupled": self.coupled,
            "requested_pct": self.requested_pct, "applied_pct": self.applied_pct,
            "mean_reliability": self.mean_reliability, "mean_reliability_changed": self.mean_reliability_changed,
            "predict_ms": self.predict_ms, "simulate_s": self.simulate_s,
            "figures": self.table.to_dict(orient="records"), "notes": list(self.notes),
        }

    def sheets(self) -> dict[str, pd.DataFrame]:
        t = self.table.copy()
        t["reliability [%]"] = 100 * t.pop("reliability")
        ch = pd.DataFrame({"parameter": [get_parameter(p).label for p in self.requested_pct],
                           "requested [%]": list(self.requested_pct.values()),
                           "applied [%]": [self.applied_pct.get(p, 0.0) for p in self.requested_pct]})
        info = pd.DataFrame({"item": ["vehicle", "mode", "mean reliability [%]",
                                      "mean reliability, changed figures [%]", "prediction [ms]", "coupled"]
                             + ["note"] * len(self.notes),
                             "value": [self.vehicle, self.mode, 100 * self.mean_reliability,
                                       100 * self.mean_reliability_changed, self.predict_ms, self.coupled]
                             + list(self.notes)})
        return {"rule based": t, "changes": ch, "info": info}

    def plot(self, path: Path) -> Path:
        """Bar chart of the reliability per figure."""
        from bevtarget.sensitivity.global_ import _plt

        plt = _plt()
        t = self.table.dropna(subset=["reliability"])
        fig, ax = plt.subplots(figsize=(8, 1 + 0.25 * len(t)))
        ax.barh(t["label"], 100 * t["reliability"])
        lo = max(0.0, float(100 * t["reliability"].min()) - 1) if len(t) else 0.0
        ax.set_xlim(lo, 100.2)
        ax.invert_yaxis()
        ax.tick_params(axis="y", labelsize=7)
        ax.set_xlabel("Reliability 1 - |rule - simulated| / simulated [%]")
        ax.set_title(f"Rule based vs simulated, {self.vehicle}: mean {100 * self.mean_reliability:.2f} %", fontsize=9)
        return save_figure(fig, path, dpi=120)


def rule_based(vehicle: Vehicle | str, changes_pct: Mapping[str, float], *,
               sensitivity: UnivariateResult | None = None, reference: Sequence[Vehicle | str] | str | None = None,
               coupled: bool = True, simulate: bool = True, outputs: Sequence[str] | None = None,
               workers: int | None = None, scheduler: str | None = None,
               progress: ProgressArg = False) -> RuleBasedReport:
    """Predict the changed vehicle's status by the rule, then (optionally) simulate it.

    Parameters
    ----------
    vehicle : Vehicle or str
        The baseline vehicle.
    changes_pct : mapping
        Parameter -> change in **percent** (e.g. ``{"drag_coefficient": 3, "curb_mass_kg": 5}``).
    sensitivity : UnivariateResult, optional
        Sensitivity data to use. Default: a univariate analysis of the changed
        parameters on ``vehicle`` (vehicle-specific) or on ``reference``.
    reference : sequence of vehicles or "thesis", optional
        Average the curves over these vehicles (``"thesis"``: the three spec Table 13
        architectures) instead of using the vehicle's own.
    coupled : bool
        Pack-mass coupling of cell-count changes (prediction and simulation alike).
    simulate : bool
        Also simulate the changed vehicle and compute the reliability.
    """
    v = load_vehicle(vehicle)
    req = {get_parameter(k).name: float(c) for k, c in changes_pct.items()}
    if not any(req.values()):
        raise InputError(["give at least one non-zero parameter change"])
    changed = [p for p, c in req.items() if c != 0]
    if sensitivity is None:
        if isinstance(reference, str):
            if reference.lower() != "thesis":
                raise InputError([f"reference '{reference}': use 'thesis' or a list of vehicles"])
            refs: list[Vehicle | str] = list(reference_vehicles())
        else:
            refs = list(reference) if reference else [v]
        sensitivity = univariate(refs, changed, outputs=outputs, coupled=coupled, workers=workers,
                                 scheduler=scheduler, progress=progress)
    model = RuleModel(sensitivity)
    ch = apply_changes(v, {p: c / 100.0 for p, c in req.items()}, coupled=coupled)
    applied_pct = {p: 100.0 * a for p, a in ch.applied.items()}
    base = run_status(v)
    t0 = time.perf_counter()
    total, notes = model.predict_changes_pct(applied_pct)
    pred = {o: (np.nan if base.figures.get(o) is None else base.figures[o]) * (1 + total[k] / 100.0)
            for k, o in enumerate(model.outputs)}
    predict_ms = 1000.0 * (time.perf_counter() - t0)
    notes = list(ch.notes) + notes
    notes += [f"baseline {o} withheld, no prediction: {why}" for o, why in base.invalid_reasons.items()
              if o in model.outputs]
    if sensitivity.coupled != coupled:
        notes.append(f"the sensitivity data is {'coupled' if sensitivity.coupled else 'decoupled'} but the change "
                     f"is {'coupled' if coupled else 'decoupled'}")
    sim: dict[str, float | None] = {}
    simulate_s = None
    if simulate:
        t1 = time.perf_counter()
        sim = dict(run_status(ch.vehicle).figures)
        simulate_s = time.perf_counter() - t1
    rows = []
    for o in model.outputs:
        b = base.figures.get(o)
        s = sim.get(o)
        r = pred[o]
        rel = np.nan
        if s is not None and np.isfinite(s) and s != 0 and np.isfinite(r):
            rel = 1.0 - abs(r - s) / abs(s)
        rows.append({"figure": o, "label": figure_label(o), "baseline": np.nan if b is None else b, "rule_based": r,
                     "simulated": np.nan if s is None else s, "reliability": rel})
    table = pd.DataFrame(rows)
    rel = table["reliability"].dropna()
    moved = table.dropna(subset=["reliability"])
    moved = moved[np.abs(moved["simulated"] - moved["baseline"]) > 1e-6 * np.abs(moved["baseline"])]
    return RuleBasedReport(
        vehicle=v.name, mode=model.mode, requested_pct=req, applied_pct=applied_pct, table=table,
        mean_reliability=float(rel.mean()) if len(rel) else float("nan"),
        mean_reliability_changed=float(moved["reliability"].mean()) if len(moved) else float("nan"),
        predict_ms=predict_ms, simulate_s=simulate_s, coupled=coupled, notes=tuple(notes),
        changed_vehicle=ch.vehicle)
