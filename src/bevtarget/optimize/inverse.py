"""Inverse target solve: which parameter change reaches a target (spec 3.5, issue part 4).

Given targets (``wltc_range_km >= 526``, ``t_0_100kmh_s <= 3.3``, ``drag_coefficient <= 0.314``)
and free design parameters within relative bounds, find the smallest change that meets
every target *by simulation*:

* one free parameter and one target: the change is the root of the target's margin,
  bracketed between the baseline and the bound on the side that meets it, found with
  Brent's method (``scipy.optimize.brentq``); for an integer parameter (cells) the
  nearest whole count that meets the target;
* otherwise: minimise the normalised change ``Σ (x_i / s_i)²`` (``s_i`` the larger bound
  of parameter i) subject to every margin ≥ 0 with the derivative-free COBYQA method
  (``scipy.optimize.minimize``; the status is piecewise smooth, finite differences are
  not reliable on it).

A target on a design parameter (its name, e.g. ``drag_coefficient``) constrains the
parameter's absolute value; any other key is a status figure. The result says whether
the targets are feasible within the bounds, the change needed, and what it costs the
other figures (full status before and after).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from bevtarget.errors import InputError
from bevtarget.loader import load_vehicle
from bevtarget.procedures.status import FIGURE_LABELS, run_status
from bevtarget.sensitivity.evaluate import default_outputs, figure_label, procedures_for
from bevtarget.sensitivity.parameters import (
    PARAMETERS,
    apply_changes,
    base_value,
    get_parameter,
    not_applicable,
)
from bevtarget.targeting.targets import Target
from bevtarget.targeting.targets import parse_target as _parse_target
from bevtarget.vehicle.schema import Vehicle


def parse_target(text: str | Target) -> Target:
    """``"wltc_range_km>=526"`` -> Target: a status figure or a design parameter (name or alias).

    The one parser (``bevtarget.targeting.targets.parse_target``), limited to the keys a
    solve can evaluate; ``key=min:max`` is read too.
    """
    return _parse_target(text, keys=[*FIGURE_LABELS, *PARAMETERS])


@dataclass(frozen=True)
class InverseResult:
    """Outcome of :func:`solve`.

    Attributes
    ----------
    feasible : bool
        Every target met within the bounds.
    changes_pct : dict
        Applied change per free parameter [%] (rounded cells for integer parameters).
    new_values : dict
        New absolute value per free parameter (the label's unit).
    targets : DataFrame
        target, baseline, achieved, met, margin.
    side_effects : DataFrame
        Every status figure before and after, and its %-change.
    """

    feasible: bool
    message: str
    changes_pct: dict[str, float]
    new_values: dict[str, float]
    targets: pd.DataFrame
    side_effects: pd.DataFrame
    n_evaluations: int
    elapsed_s: float
    method: str
    notes: tuple[str, ...] = ()
    vehicle: Vehicle | None = field(default=None, repr=False)

    def to_json_dict(self) -> dict[str, Any]:
        return {
            "feasible": self.feasible, "message": self.message, "method": self.method,
            "changes_pct": self.changes_pct, "new_values": self.new_values,
            "targets": self.targets.to_dict(orient="records"),
            "side_effects": self.side_effects.to_dict(orient="records"),
            "n_evaluations": self.n_evaluations, "elapsed_s": self.elapsed_s, "notes": list(self.notes),
        }


class _Evaluator:
    """Cached target values of the vehicle changed by x (fractions)."""

    def __init__(self, vehicle: Vehicle, free: list[str], targets: list[Target], coupled: bool):
        self.v = vehicle
        self.free = free
        self.targets = targets
        self.coupled = coupled
        figs = [t.key for t in targets if not t.is_parameter]
        self.tests = procedures_for(figs) if figs else []
        self.cache: dict[tuple[float, ...], tuple[dict[str, float], dict[str, float]]] = {}
        self.n = 0

    def __call__(self, x: Sequence[float]) -> tuple[dict[str, float], dict[str, float]]:
        """(values per target key, applied changes) at x."""
        key = tuple(round(float(a), 12) for a in x)
        if key in self.cache:
            return self.cache[key]
        ch = apply_changes(self.v, dict(zip(self.free, key, strict=True)), coupled=self.coupled)
        vals: dict[str, float] = {}
        figs = [t for t in self.targets if not t.is_parameter]
        if figs:
            self.n += 1
            st = run_status(ch.vehicle, tests=self.tests)
            for t in figs:
                f = st.figures.get(t.key)
                vals[t.key] = math.nan if f is None else float(f)
        for t in self.targets:
            if t.is_parameter:
                vals[t.key] = base_value(get_parameter(t.key), ch.vehicle)
        self.cache[key] = (vals, ch.applied)
        return self.cache[key]

    def margins(self, x: Sequence[float]) -> np.ndarray:
        vals, _ = self(x)
        return np.array([t.solver_margin(vals[t.key]) for t in self.targets])

    def constraint_margins(self, x: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
        """(smooth margins, their scales) for the optimizer."""
        vals, _ = self(x)
        m, sc = [], []
        for t in self.targets:
            for v in t.constraint_margins(vals[t.key]):
                m.append(v)
                sc.append(t.scale())
        return np.array(m), np.array(sc)


def _bounds(vehicle: Vehicle, free: Sequence[str] | Mapping[str, tuple[float, float]]) -> dict[str, tuple[float, float]]:
    out: dict[str, tuple[float, float]] = {}
    items = free.items() if isinstance(free, Mapping) else ((f, None) for f in free)
    for name, rng in items:
        p = get_parameter(name)
        why = not_applicable(p, vehicle)
        if why:
            raise InputError([why])
        lo, hi = (p.range_pct if rng is None else (float(rng[0]), float(rng[1])))
        if not lo <= 0.0 <= hi or lo == hi:
            raise InputError([f"bounds of '{p.name}': need lower <= 0 <= upper [%] (got {lo:g}, {hi:g})"])
        out[p.name] = (lo / 100.0, hi / 100.0)
    if not out:
        raise InputError(["give at least one free parameter"])
    return out


def _solve_1d(ev: _Evaluator, lo: float, hi: float, integer: bool, xtol: float) -> tuple[float, bool, str]:
    """Smallest |x| in [lo, hi] with margin >= 0 (one target)."""
    from scipy.optimize import brentq

    def m(x: float) -> float:
        return float(ev.margins([x])[0])

    t = ev.targets[0]
    if t.op == "==":
        def d(x: float) -> float:
            vals, _ = ev([x])
            v = vals[t.key]
            return v - t.value if math.isfinite(v) else math.nan

        d0 = d(0.0)
        if math.isfinite(d0) and abs(d0) <= t.tol:
            return 0.0, True, "the baseline already meets the target"
        roots = []
        for side in (hi, lo):
            ds = d(side) if side != 0.0 else math.nan
            if math.isfinite(d0) and math.isfinite(ds) and d0 * ds <= 0:
                roots.append(brentq(d, 0.0, side, xtol=xtol, maxiter=60))
        if not roots:
            best = min((lo, hi), key=lambda x: abs(d(x)) if math.isfinite(d(x)) else math.inf)
            return best, False, "the target value is not reached anywhere within the bounds; the closest bound is shown"
        x = min(roots, key=abs)
        return x, m(x) >= 0, "root found by Brent's method"

    m0 = m(0.0)
    if m0 >= 0:
        return 0.0, True, "the baseline already meets the target"
    cands = []
    for side in (hi, lo):
        if side == 0.0:
            continue
        ms = m(side)
        if ms >= 0:
            if not math.isfinite(m0):
                # baseline not reached: bisect on feasibility
                a, b = 0.0, side
                while abs(b - a) > xtol:
                    c = 0.5 * (a + b)
                    a, b = (a, c) if m(c) >= 0 else (c, b)
                cands.append(b)
            else:
                r = brentq(m, 0.0, side, xtol=xtol, maxiter=60)
                # step onto the feasible side of the root
                step = math.copysign(xtol, side)
                while m(r) < 0 and abs(r) < abs(side):
                    r = r + step if abs(r + step) <= abs(side) else side
                cands.append(r)
    if not cands:
        best = max((lo, hi), key=m)
        return best, False, "the target is not met anywhere within the bounds; the bound shown is the closest"
    x = min(cands, key=abs)
    if integer:
        return x, m(x) >= 0, "whole cells: the smallest count that meets the target"
    return x, True, "root found by Brent's method"


_FEAS_MARGIN = 1e-7  # relative margin asked of the optimizer so that its answer lands inside the targets


def _integer_values(ev: _Evaluator, i: int, lo: float, hi: float) -> list[float]:
    """Relative changes of the whole counts of integer parameter ``i`` within [lo, hi]."""
    base = float(base_value(get_parameter(ev.free[i]), ev.v))
    n_lo, n_hi = math.ceil(base * (1 + lo) - 1e-9), math.floor(base * (1 + hi) + 1e-9)
    return [n / base - 1.0 for n in range(int(n_lo), int(n_hi) + 1)]


def _solve_continuous(ev: _Evaluator, x_fixed: np.ndarray, cont: list[int], bounds: list[tuple[float, float]],
                      s: np.ndarray, scales: np.ndarray, max_evaluations: int, xtol: float) -> tuple[np.ndarray, bool]:
    """Minimise Σ (x_i / s_i)² over the continuous parameters ``cont`` (others fixed) with margins >= 0."""
    from scipy.optimize import Bounds, NonlinearConstraint, minimize

    if not cont:
        return x_fixed, bool((ev.margins(x_fixed) >= 0).all())

    def full(u: np.ndarray) -> np.ndarray:
        x = x_fixed.copy()
        x[cont] = u * s[cont]
        return x

    def cons(u: np.ndarray) -> np.ndarray:
        mm, sc = ev.constraint_margins(full(u))
        return np.where(np.isfinite(mm), mm, -1e3) / sc

    lb = np.array([bounds[i][0] for i in cont]) / s[cont]
    ub = np.array([bounds[i][1] for i in cont]) / s[cont]
    res = minimize(lambda u: float(np.dot(u, u)), np.zeros(len(cont)), method="COBYQA", bounds=Bounds(lb, ub),
                   constraints=[NonlinearConstraint(cons, _FEAS_MARGIN, np.inf)],
                   options={"maxfev": max_evaluations, "initial_tr_radius": 0.3,
                            "final_tr_radius": max(xtol / float(s.max()), 1e-6)})
    x = full(np.clip(res.x, lb, ub))
    return x, bool((ev.margins(x) >= 0).all())


def _solve_nd(ev: _Evaluator, bounds: list[tuple[float, float]], s: np.ndarray, scales: np.ndarray,
              max_evaluations: int, xtol: float) -> tuple[np.ndarray, bool, str]:
    """Several parameters or targets: COBYQA over the continuous parameters, whole counts enumerated.

    The integer combinations are visited in order of their own normalised change; the search
    stops once that alone exceeds the best total found (branch and bound).
    """
    import itertools

    ints = [i for i, n in enumerate(ev.free) if get_parameter(n).integer]
    cont = [i for i in range(len(ev.free)) if i not in ints]
    grids = [_integer_values(ev, i, *bounds[i]) for i in ints]
    combos = list(itertools.product(*grids)) if ints else [()]
    if len(combos) > 400:
        raise InputError([f"{len(combos)} combinations of whole cell counts: narrow the bounds of "
                          + ", ".join(ev.free[i] for i in ints)])

    def norm(vals: Sequence[float], idx: list[int]) -> float:
        return float(sum((v / s[i]) ** 2 for v, i in zip(vals, idx, strict=True)))

    combos.sort(key=lambda c: norm(c, ints))
    best: tuple[float, np.ndarray] | None = None
    closest: tuple[float, np.ndarray] | None = None
    budget = max_evaluations
    for c in combos:
        n_int = norm(c, ints)
        if best is not None and n_int >= best[0]:
            break
        x0 = np.zeros(len(ev.free))
        x0[ints] = c
        n_before = ev.n
        x, ok = _solve_continuous(ev, x0, cont, bounds, s, scales, max(20, budget), xtol)
        budget -= ev.n - n_before
        total = n_int + norm(x[cont], cont)
        if ok and (best is None or total < best[0]):
            best = (total, x)
        viol = float(np.sum(np.minimum(ev.margins(x) / scales, 0.0) ** 2))
        if closest is None or viol < closest[0]:
            closest = (viol, x)
        if budget <= 0:
            break
    method = "cobyqa" + (" + whole-count enumeration" if ints else "")
    if best is not None:
        return best[1], True, method
    assert closest is not None
    return closest[1], False, method


def _integer_round(ev: _Evaluator, x: np.ndarray, bounds: list[tuple[float, float]]) -> np.ndarray:
    """Move integer parameters to whole counts, away from zero first, keeping the targets if possible."""
    x = x.copy()
    for i, name in enumerate(ev.free):
        p = get_parameter(name)
        if not p.integer or x[i] == 0:
            continue
        base = float(base_value(p, ev.v))
        n_exact = base * (1 + x[i])
        opts = sorted({math.floor(n_exact), math.ceil(n_exact)}, key=lambda n: abs(n - base), reverse=True)
        for n in opts:
            xi = n / base - 1.0
            if bounds[i][0] - 1e-12 <= xi <= bounds[i][1] + 1e-12:
                trial = x.copy()
                trial[i] = xi
                if (ev.margins(trial) >= 0).all():
                    x = trial
                    break
        else:
            x[i] = round(n_exact) / base - 1.0
    return x


def solve(vehicle: Vehicle | str, targets: Sequence[str | Target], free: Sequence[str] | Mapping[str, tuple[float, float]],
          *, coupled: bool = True, xtol_pct: float = 1e-3, max_evaluations: int = 300,
          side_effects: bool = True) -> InverseResult:
    """Find the change of the free parameters that meets the targets, by simulation.

    Parameters
    ----------
    vehicle : Vehicle or str
        Baseline.
    targets : sequence of str or Target
        E.g. ``["wltc_range_km>=526", "t_0_100kmh_s<=3.3"]``.
    free : sequence of names, or mapping name -> (lower %, upper %)
        Free parameters; default bounds: the parameter's ``range_pct``.
    coupled : bool
        Pack-mass coupling of cell-count parameters.
    xtol_pct : float
        Tolerance on the change [%] (Brent's method; COBYQA's final trust radius).
    max_evaluations : int
        Simulation budget of the multi-parameter search.
    side_effects : bool
        Run the full status at the solution and compare every figure with the baseline.
    """
    t0 = time.perf_counter()
    v = load_vehicle(vehicle)
    tlist = [parse_target(t) for t in targets]
    if not tlist:
        raise InputError(["give at least one target, e.g. wltc_range_km>=526"])
    bnd = _bounds(v, free)
    names = list(bnd)
    ev = _Evaluator(v, names, tlist, coupled)
    notes: list[str] = []
    xtol = xtol_pct / 100.0
    if len(names) == 1 and len(tlist) == 1:
        p = get_parameter(names[0])
        x1, ok, msg = _solve_1d(ev, *bnd[names[0]], p.integer, xtol)
        x = np.array([x1])
        if p.integer and ok:
            x = _integer_round(ev, x, [bnd[names[0]]])
        method = "brentq"
    else:
        s = np.array([max(abs(lo), abs(hi)) for lo, hi in bnd.values()])
        m0 = ev.margins(np.zeros(len(names)))
        if (m0 >= 0).all():
            x, ok, msg, method = np.zeros(len(names)), True, "the baseline already meets every target", "none"
        else:
            x, ok, method = _solve_nd(ev, list(bnd.values()), s, np.array([t.scale() for t in tlist]),
                                      max_evaluations, xtol)
            msg = ("smallest normalised change that meets every target" if ok else
                   "the targets cannot all be met within the bounds; the closest point found is shown")
    vals, applied = ev(x)
    base_vals, _ = ev(np.zeros(len(names)))
    trows = []
    for t in tlist:
        trows.append({"target": str(t), "key": t.key, "label": figure_label(t.key) if not t.is_parameter
                      else get_parameter(t.key).label, "baseline": base_vals[t.key], "achieved": vals[t.key],
                      "met": bool(t.solver_margin(vals[t.key]) >= -1e-12), "margin": t.solver_margin(vals[t.key])})
    tdf = pd.DataFrame(trows)
    feasible = bool(tdf["met"].all())
    if not feasible and ok:
        ok = False
        msg += "; not every target is met after rounding to whole cells"
    ch = apply_changes(v, {n: float(a) for n, a in zip(names, x, strict=True)}, coupled=coupled)
    notes += ch.notes
    new_values = {n: base_value(get_parameter(n), ch.vehicle) for n in names}
    side = pd.DataFrame(columns=["figure", "label", "baseline", "solved", "change_pct"])
    if side_effects:
        b = run_status(v)
        a = run_status(ch.vehicle)
        rows = []
        for k in default_outputs(b):
            bv, av = b.figures.get(k), a.figures.get(k)
            chg = 100 * (av - bv) / bv if av is not None and bv not in (None, 0) else np.nan
            rows.append({"figure": k, "label": figure_label(k), "baseline": bv,
                         "solved": np.nan if av is None else av, "change_pct": chg})
        side = pd.DataFrame(rows)
    return InverseResult(feasible, msg, {n: 100.0 * applied.get(n, 0.0) for n in names}, new_values, tdf, side,
                         ev.n, time.perf_counter() - t0, method, tuple(notes), ch.vehicle)
