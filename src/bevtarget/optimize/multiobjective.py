"""Multi-objective optimization of a vehicle (pymoo NSGA-II over mixed variables).

Variables: relative changes of continuous design parameters (``Real``), whole cell
counts (``Integer``) and, when the vehicle is an architecture code, discrete catalog
choices (``Choice`` over a code field, e.g. ``hvbs`` in ``[5, 6, 7, 8]`` or
``mtr_front`` in ``[1, 2, 3]``). Objectives are status figures or ``cost_usd`` (the
catalog cost model), each minimised or maximised; targets are constraints
(``wltc_range_km>=526``). The algorithm is pymoo's mixed-variable genetic algorithm
with NSGA-II survival (non-dominated rank and crowding distance, Deb et al. 2002). The
seed is passed in: the same seed gives the same front. Each generation is evaluated
as one batch on the executor of the database build (local processes or Dask).

Cost of a changed vehicle: the architecture's catalog cost
(``bevtarget.architecture.cost_breakdown_usd``) with the battery cost scaled by the
nominal energy (cell-count and capacity changes); other parameter changes have no cost
model and keep their component costs (documented in docs/SENSITIVITY.md).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from bevtarget import units
from bevtarget.errors import InputError
from bevtarget.io.plots import save_figure
from bevtarget.loader import load_vehicle
from bevtarget.optimize.inverse import Target, parse_target
from bevtarget.procedures.status import FIGURE_LABELS
from bevtarget.sensitivity.evaluate import Progress, procedures_for, run_jobs
from bevtarget.sensitivity.parameters import (
    apply_changes,
    base_value,
    get_parameter,
    not_applicable,
    resolve_parameters,
)
from bevtarget.vehicle.schema import Vehicle

COST = "cost_usd"


@dataclass(frozen=True)
class Objective:
    key: str
    sense: str  # "min" | "max"

    @property
    def sign(self) -> float:
        return 1.0 if self.sense == "min" else -1.0

    def __str__(self) -> str:
        return f"{self.key}:{self.sense}"


def parse_objective(text: str | Objective) -> Objective:
    """``"wltc_range_km:max"``, ``"t_0_100kmh_s:min"``, or a key alone when its better direction is known."""
    if isinstance(text, Objective):
        return text
    key, _, sense = text.strip().partition(":")
    key = key.strip()
    if key != COST and key not in FIGURE_LABELS:
        import difflib

        close = difflib.get_close_matches(key, [*FIGURE_LABELS, COST], n=1)
        raise InputError([f"objective '{text}': unknown figure '{key}'" + (f"; did you mean '{close[0]}'?" if close
                                                                           else "")])
    sense = sense.strip().lower()
    if not sense:
        from bevtarget.targeting.priorities import direction

        d = direction(key)
        if d == 0:
            raise InputError([f"objective '{text}': say whether to minimise or maximise it ('{key}:min' or "
                              f"'{key}:max')"])
        sense = "max" if d > 0 else "min"
    if sense not in ("min", "max"):
        raise InputError([f"objective '{text}': the direction must be 'min' or 'max' (got '{sense}')"])
    return Objective(key, sense)


def _architecture_of(ref: Vehicle | str) -> Any:
    """The Architecture when ``ref`` is an architecture code, else None."""
    if not isinstance(ref, str):
        return None
    from bevtarget.architecture import looks_like_code, parse_code

    return parse_code(ref) if looks_like_code(ref) else None


def vehicle_cost_usd(arch: Any, composed: Vehicle, changed: Vehicle) -> float:
    """Catalog cost of ``arch`` with the battery cost scaled by the nominal energy of ``changed``."""
    from bevtarget.architecture import cost_breakdown_usd

    c = cost_breakdown_usd(arch)

    def e_nom(v: Vehicle) -> float:
        pk, cell = v.battery.pack, v.battery.cell
        return pk.cells_series * pk.cells_parallel * cell.capacity_ah * cell.nominal_voltage_v

    return float(c["cost_usd"] + c["battery_cost_usd"] * (e_nom(changed) / e_nom(composed) - 1.0))


@dataclass(frozen=True)
class ParetoResult:
    """The non-dominated set and every evaluated candidate.

    ``front`` and ``history``: one row per candidate with the architecture code (when
    choices are used), each parameter's applied change ``<name>_pct`` and new value,
    each objective, each target's margin, ``feasible``.
    """

    objectives: tuple[Objective, ...]
    targets: tuple[Target, ...]
    params: tuple[str, ...]
    choices: dict[str, list[int]]
    front: pd.DataFrame
    history: pd.DataFrame
    n_evaluations: int
    n_gen: int
    pop_size: int
    seed: int
    elapsed_s: float
    base_name: str
    coupled: bool
    notes: tuple[str, ...] = ()
    _base: Any = field(default=None, repr=False)

    def to_json_dict(self) -> dict[str, Any]:
        return {
            "objectives": [str(o) for o in self.objectives], "targets": [str(t) for t in self.targets],
            "parameters": list(self.params), "choices": self.choices, "seed": self.seed,
            "n_gen": self.n_gen, "pop_size": self.pop_size, "n_evaluations": self.n_evaluations,
            "elapsed_s": self.elapsed_s, "base": self.base_name, "coupled": self.coupled,
            "front": self.front.to_dict(orient="records"), "notes": list(self.notes),
        }

    def vehicle(self, i: int) -> Vehicle:
        """The vehicle of Pareto point ``i`` (row of ``front``)."""
        row = self.front.iloc[i]
        base = self._base
        if self.choices:
            from bevtarget.architecture import compose_vehicle

            base = compose_vehicle(str(row["code"]))
        changes = {p: float(row[f"{p}_pct"]) / 100.0 for p in self.params}
        v = apply_changes(base, changes, coupled=self.coupled).vehicle
        return v.model_copy(update={"name": f"{self.base_name} pareto {i}"})

    def write_vehicle(self, i: int, folder: Path, force: bool = False) -> Path:
        """Write Pareto point ``i`` as a vehicle definition folder (Excel workbooks, thesis §3.3)."""
        from bevtarget.io.vehicle_folder import write_vehicle_folder

        return write_vehicle_folder(self.vehicle(i), folder, force=force)

    def plot(self, path: Path) -> Path:
        """Every evaluated candidate (grey: infeasible hollow) and the front, first two objectives."""
        from bevtarget.sensitivity.global_ import _plt

        plt = _plt()
        o1 = self.objectives[0].key
        o2 = self.objectives[1].key if len(self.objectives) > 1 else None
        fig, ax = plt.subplots(figsize=(7, 5))
        h = self.history
        if o2 is None:
            ax.hist(h[o1].dropna(), bins=30, color="0.7")
            for v in self.front[o1]:
                ax.axvline(v, color="tab:red")
            ax.set_xlabel(_label(o1))
        else:
            feas = h["feasible"].astype(bool)
            ax.scatter(h.loc[feas, o1], h.loc[feas, o2], s=10, color="0.6", label="evaluated, feasible")
            ax.scatter(h.loc[~feas, o1], h.loc[~feas, o2], s=10, facecolors="none", edgecolors="0.75",
                       label="evaluated, misses a target")
            f = self.front.sort_values(o1)
            if len(self.objectives) > 2:
                o3 = self.objectives[2].key
                sc = ax.scatter(f[o1], f[o2], c=f[o3], cmap="viridis", s=40, zorder=3, label="Pareto front")
                fig.colorbar(sc, ax=ax, label=_label(o3))
            else:
                ax.plot(f[o1], f[o2], "o-", color="tab:red", zorder=3, label="Pareto front")
            for i, (_, r) in enumerate(f.iterrows()):
                ax.annotate(str(int(r["point"])) if "point" in r else str(i), (r[o1], r[o2]), fontsize=7)
            ax.set_xlabel(_label(o1))
            ax.set_ylabel(_label(o2))
            ax.legend(fontsize=8)
        ax.set_title(f"NSGA-II, {self.pop_size} x {self.n_gen} generations, seed {self.seed}", fontsize=9)
        return save_figure(fig, path, dpi=120)


def _label(key: str) -> str:
    return units.label(key)


def pareto_front(vehicle: Vehicle | str, params: Sequence[str] | Mapping[str, tuple[float, float]] | None,
                 objectives: Sequence[str | Objective], targets: Sequence[str | Target] = (), *,
                 choices: Mapping[str, Sequence[int]] | None = None, pop_size: int = 24, n_gen: int = 10,
                 seed: int = 0, coupled: bool = True, workers: int | None = None, scheduler: str | None = None,
                 progress: bool | Callable[[int, int], None] | None = False) -> ParetoResult:
    """Pareto front of ``objectives`` over parameter changes (and catalog choices), targets as constraints.

    Parameters
    ----------
    vehicle : Vehicle or str
        Baseline; an architecture code enables ``choices`` and the ``cost_usd`` objective.
    params : sequence of names, or mapping name -> (lower %, upper %)
        Continuous/integer design parameters (default bounds: the registry's ``range_pct``).
    objectives : sequence of str
        ``"key:min"`` / ``"key:max"`` (status figure keys or ``cost_usd``).
    targets : sequence of str
        Constraints, e.g. ``"t_0_100kmh_s<=3.5"``.
    choices : mapping, optional
        Architecture code field -> allowed codes, e.g. ``{"hvbs": [5, 6, 7, 8]}``.
    pop_size, n_gen, seed
        NSGA-II population, generations and seed (reproducible).
    progress : bool or callable
        ``True``: a bar over generations on stderr; or ``fn(generation, n_gen)``.
    """
    from pymoo.algorithms.moo.nsga2 import RankAndCrowding
    from pymoo.core.callback import Callback
    from pymoo.core.mixed import MixedVariableGA
    from pymoo.core.problem import Problem
    from pymoo.core.variable import Choice, Integer, Real
    from pymoo.optimize import minimize

    t0 = time.perf_counter()
    objs = [parse_objective(o) for o in objectives]
    if not objs:
        raise InputError(["give at least one objective, e.g. wltc_range_km:max"])
    tgts = [parse_target(t) for t in targets]
    arch = _architecture_of(vehicle)
    base = load_vehicle(vehicle)
    choices = {k: [int(c) for c in v] for k, v in (choices or {}).items()}
    if (choices or any(o.key == COST for o in objs)) and arch is None:
        raise InputError(["catalog choices and the cost_usd objective need the vehicle as an architecture code "
                          "(e.g. 5222211011021), so its components and costs come from the catalog"])
    if choices:
        from bevtarget.architecture import FIELDS

        for k in choices:
            if k not in FIELDS:
                import difflib

                close = difflib.get_close_matches(k, FIELDS, n=1)
                raise InputError([f"choice '{k}': not an architecture code field"
                                  + (f"; did you mean '{close[0]}'?" if close else f" ({', '.join(FIELDS)})")])
            if not choices[k]:
                raise InputError([f"choice '{k}': give at least one code"])
    # parameters and bounds
    if params is None:
        plist = []
        rng: dict[str, tuple[float, float]] = {}
    elif isinstance(params, Mapping):
        plist = resolve_parameters(list(params))
        rng = {get_parameter(k).name: (float(v[0]), float(v[1])) for k, v in params.items()}
    else:
        plist = resolve_parameters(list(params))
        rng = {}
    notes: list[str] = []
    kept = []
    for p in plist:
        why = not_applicable(p, base)
        if why:
            notes.append(why + " (left out)")
        else:
            kept.append(p)
    plist = kept
    if not plist and not choices:
        raise InputError(["give at least one design parameter or catalog choice to optimise over"])
    variables: dict[str, Any] = {}
    for p in plist:
        lo, hi = rng.get(p.name, p.range_pct)
        if p.integer:
            b = base_value(p, base)
            variables[p.name] = Integer(bounds=(int(math.ceil(b * (1 + lo / 100) - 1e-9)),
                                                int(math.floor(b * (1 + hi / 100) + 1e-9))))
        else:
            variables[p.name] = Real(bounds=(lo / 100.0, hi / 100.0))
    for k, opts in choices.items():
        variables[f"choice:{k}"] = Choice(options=list(opts))
    fig_keys = sorted({o.key for o in objs if o.key != COST} | {t.key for t in tgts if not t.is_parameter})
    tests = procedures_for(fig_keys) if fig_keys else []
    pnames = [p.name for p in plist]
    history: list[dict[str, Any]] = []

    def decode(x: dict[str, Any]) -> tuple[Any, Vehicle, dict[str, float]]:
        a = arch
        bv = base
        if choices:
            from dataclasses import replace

            from bevtarget.architecture import compose_vehicle

            a = replace(arch, **{k: int(x[f"choice:{k}"]) for k in choices})
            bv = compose_vehicle(a)
        ch: dict[str, float] = {}
        for p in plist:
            if p.integer:
                ch[p.name] = int(x[p.name]) / base_value(p, bv) - 1.0
            else:
                ch[p.name] = float(x[p.name])
        return a, bv, ch

    class _Problem(Problem):
        def __init__(self) -> None:
            super().__init__(vars=variables, n_obj=len(objs), n_ieq_constr=len(tgts))

        def _evaluate(self, X: Any, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
            decoded = []
            vehicles: list[Vehicle] = []
            vindex: dict[str, int] = {}
            problems: dict[int, str] = {}
            for i, x in enumerate(X):
                try:
                    a, bv, ch = decode(x)
                except InputError as exc:
                    problems[i] = " ".join(exc.problems)
                    decoded.append((None, base, {}, 0))
                    continue
                key = a.code if a is not None else "base"
                if key not in vindex:
                    vindex[key] = len(vehicles)
                    vehicles.append(bv)
                decoded.append((a, bv, ch, vindex[key]))
            if not vehicles:
                vehicles.append(base)
            Xc = np.array([[d[2].get(p, 0.0) for p in pnames] for d in decoded]).reshape(len(decoded), len(pnames))
            vi = np.array([d[3] for d in decoded])
            ev = run_jobs(vehicles, vi, Xc, pnames, fig_keys, tests=tests, coupled=coupled, workers=workers,
                          scheduler=scheduler, progress=False)
            F = np.zeros((len(X), len(objs)))
            G = np.zeros((len(X), len(tgts)))
            for i, (a, bv, ch, _) in enumerate(decoded):
                err = problems.get(i) or ev.errors.get(i)
                vals = {k: ev.Y[i, j] for j, k in enumerate(fig_keys)}
                changed = None
                if err is None:
                    try:
                        changed = apply_changes(bv, ch, coupled=coupled).vehicle
                    except InputError as exc:
                        err = " ".join(exc.problems)
                if changed is not None and any(o.key == COST for o in objs):
                    vals[COST] = vehicle_cost_usd(a, bv, changed)
                for t in tgts:
                    if t.is_parameter and changed is not None:
                        vals[t.key] = base_value(get_parameter(t.key), changed)
                row: dict[str, Any] = {"code": a.code if a is not None else None}
                for p in plist:
                    c = float(ev.applied[i, pnames.index(p.name)]) if err is None else ch.get(p.name, np.nan)
                    row[f"{p.name}_pct"] = 100.0 * c
                    row[p.name] = base_value(p, changed) if changed is not None else np.nan
                for j, o in enumerate(objs):
                    v = vals.get(o.key, np.nan)
                    row[o.key] = v
                    F[i, j] = o.sign * v if np.isfinite(v) else 1e12
                feasible = err is None
                no_value = [o.key for o in objs if not np.isfinite(row[o.key])]
                if no_value and err is None:  # a withheld (or unreached) objective never enters the front
                    why = ev.reasons.get(i, {})
                    err = "; ".join(f"no value for {k}: {why.get(k, 'no value')}" for k in no_value)
                    feasible = False
                for j, t in enumerate(tgts):
                    m = t.solver_margin(vals.get(t.key))
                    row[f"margin: {t}"] = m
                    G[i, j] = -m / t.scale() if math.isfinite(m) else 1e3
                    feasible = feasible and m >= 0
                if err is not None:
                    G[i, :] = 1e3 if len(tgts) else G[i, :]
                    F[i, :] = 1e12
                row["feasible"] = bool(feasible)
                row["error"] = err or ""
                history.append(row)
            out["F"] = F
            if tgts:
                out["G"] = G

    bar = Progress(progress, n_gen, "NSGA-II generations")

    class _CB(Callback):
        def notify(self, algorithm: Any) -> None:
            bar.advance()

    algorithm = MixedVariableGA(pop_size=pop_size, survival=RankAndCrowding())
    try:
        res = minimize(_Problem(), algorithm, ("n_gen", n_gen), seed=seed, callback=_CB(), verbose=False)
    finally:
        bar.close()
    hist = pd.DataFrame(history)
    # front = the non-dominated feasible rows of the history (same as res.opt, with every column)
    front = _nondominated(hist, objs)
    front.insert(0, "point", range(len(front)))
    n_eval = int(res.algorithm.evaluator.n_eval) if res.algorithm is not None else len(hist)
    if front.empty:
        notes.append("no evaluated candidate meets every target: widen the bounds or relax the targets")
    if len(hist) and "error" in hist:
        n_nv = int(hist["error"].astype(str).str.startswith("no value for").sum())
        if n_nv:
            notes.append(f"{n_nv} evaluated candidates had no value for an objective (not reached or withheld "
                         "as not valid): marked infeasible, see the 'error' column of the history")
    return ParetoResult(tuple(objs), tuple(tgts), tuple(pnames), choices, front, hist, n_eval, n_gen, pop_size,
                        seed, time.perf_counter() - t0, base.name, coupled, tuple(notes), base)


def _nondominated(hist: pd.DataFrame, objs: list[Objective]) -> pd.DataFrame:
    if hist.empty:
        return hist
    h = hist[hist["feasible"]].copy()
    if h.empty:
        return h
    F = np.column_stack([o.sign * h[o.key].to_numpy(float) for o in objs])
    keys = [o.key for o in objs] + [c for c in h.columns if c.endswith("_pct")] + ["code"]
    h = h.assign(_k=[tuple(r) for r in h[keys].astype(str).to_numpy()])
    keep = ~h["_k"].duplicated().to_numpy()
    h, F = h[keep], F[keep]
    n = len(F)
    dominated = np.zeros(n, dtype=bool)
    for i in range(n):
        better_eq = np.all(F <= F[i], axis=1)
        strictly = np.any(F < F[i], axis=1)
        dominated[i] = bool(np.any(better_eq & strictly))
    out = h[~dominated].drop(columns="_k")
    return out.sort_values(objs[0].key, ascending=objs[0].sense == "min").reset_index(drop=True)
