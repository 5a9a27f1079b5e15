"""Global sensitivity: Sobol indices and Morris screening (SALib).

Where the univariate method (``univariate.py``) moves one parameter at a time around
the baseline, these methods move all parameters together over their ranges, so they
also see interactions (the thesis lists multivariate sensitivity as future work,
spec 4):

* **Sobol** (Saltelli sampling, Sobol' sequence): first-order index ``S1`` (share of
  the output variance explained by the parameter alone), total-order ``ST`` (including
  every interaction), both with bootstrap confidence intervals; ``ST - S1`` is the part
  the univariate method cannot see. Cost ``N (D + 2)`` evaluations (``N (2D + 2)`` with
  second-order indices ``S2``). Saltelli et al. 2010, "Variance based sensitivity
  analysis of model output", Comput. Phys. Commun. 181.
* **Morris** (elementary effects): ``mu_star`` (mean |effect|, ranks importance) and
  ``sigma`` (spread: non-linearity or interactions). Cost ``r (D + 1)``. Campolongo et
  al. 2007.

Both take any ``model(X: (N, D)) -> Y: (N, K)``: an analytic function (tests use the
Ishigami function) or a :class:`bevtarget.sensitivity.evaluate.VehicleModel`, which runs
the rows on the executor of the database build (local processes or a Dask cluster).
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from bevtarget.errors import InputError
from bevtarget.io.plots import save_figure
from bevtarget.loader import load_vehicle
from bevtarget.sensitivity.evaluate import ProgressArg, VehicleModel, figure_label
from bevtarget.sensitivity.parameters import get_parameter, not_applicable, resolve_parameters
from bevtarget.vehicle.schema import Vehicle

Model = Callable[[np.ndarray], np.ndarray]


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


@dataclass(frozen=True)
class Problem:
    """Names, display labels and bounds of the D inputs of a model (SALib's "problem")."""

    names: tuple[str, ...]
    bounds: tuple[tuple[float, float], ...]
    labels: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if len(self.names) != len(self.bounds):
            raise InputError([f"{len(self.names)} names but {len(self.bounds)} bounds"])
        bad = [n for n, (lo, hi) in zip(self.names, self.bounds, strict=True) if not hi > lo]
        if bad:
            raise InputError([f"range of '{n}': the upper bound must be above the lower bound" for n in bad])
        if not self.labels:
            object.__setattr__(self, "labels", tuple(self.names))

    @property
    def salib(self) -> dict[str, Any]:
        return {"num_vars": len(self.names), "names": list(self.names), "bounds": [list(b) for b in self.bounds]}


def vehicle_problem(vehicle: Vehicle | str, params: Sequence[str] | None = None,
                    ranges_pct: Mapping[str, tuple[float, float]] | None = None) -> Problem:
    """Problem over relative changes (fractions) of design parameters, default ranges from the registry.

    Parameters that do not apply to ``vehicle`` are left out (InputError if none is left).
    """
    v = load_vehicle(vehicle)
    plist = resolve_parameters(params)
    rng = {get_parameter(k).name: tuple(map(float, r)) for k, r in (ranges_pct or {}).items()}
    for k in rng:
        if k not in {p.name for p in plist}:
            plist.append(get_parameter(k))
    keep = [p for p in plist if not not_applicable(p, v)]
    if not keep:
        raise InputError([f"none of the parameters applies to '{v.name}'"])
    bounds = tuple((rng.get(p.name, p.range_pct)[0] / 100.0, rng.get(p.name, p.range_pct)[1] / 100.0) for p in keep)
    return Problem(tuple(p.name for p in keep), bounds, tuple(p.label for p in keep))


# ----------------------------------------------------------------- Sobol
@dataclass(frozen=True)
class SobolResult:
    """Sobol indices per output and parameter.

    ``indices`` columns: output, parameter, S1, S1_conf, ST, ST_conf, interaction (= ST - S1).
    ``second_order``: output, parameter_i, parameter_j, S2, S2_conf (empty unless asked).
    """

    problem: Problem
    outputs: tuple[str, ...]
    n_base: int
    n_evaluations: int
    indices: pd.DataFrame
    second_order: pd.DataFrame
    notes: tuple[str, ...] = ()
    elapsed_s: float = 0.0
    seed: int | None = None
    X: np.ndarray | None = field(default=None, repr=False)
    Y: np.ndarray | None = field(default=None, repr=False)

    def table(self, output: str, column: str = "ST") -> pd.Series:
        d = self.indices[self.indices["output"] == output].set_index("parameter")
        return d[column]

    def to_json_dict(self) -> dict[str, Any]:
        return {
            "method": "sobol", "parameters": list(self.problem.names),
            "bounds": [list(b) for b in self.problem.bounds], "outputs": list(self.outputs),
            "n_base": self.n_base, "n_evaluations": self.n_evaluations, "seed": self.seed,
            "indices": self.indices.to_dict(orient="records"),
            "second_order": self.second_order.to_dict(orient="records"),
            "notes": list(self.notes), "elapsed_s": self.elapsed_s,
        }

    def plot(self, path: Path) -> Path:
        """Bars of S1 and ST with their confidence intervals, one panel per output."""
        plt = _plt()
        k = len(self.outputs)
        fig, axes = plt.subplots(k, 1, figsize=(1.5 + 0.7 * len(self.problem.names), 2.6 * k), squeeze=False)
        x = np.arange(len(self.problem.names))
        for ax, out in zip(axes[:, 0], self.outputs, strict=True):
            d = self.indices[self.indices["output"] == out].set_index("parameter").reindex(self.problem.names)
            ax.bar(x - 0.2, d["S1"], 0.4, yerr=d["S1_conf"], label="first order S1", capsize=2)
            ax.bar(x + 0.2, d["ST"], 0.4, yerr=d["ST_conf"], label="total order ST", capsize=2)
            ax.set_xticks(x, [lab.split(" [")[0] for lab in self.problem.labels], rotation=30, ha="right",
                          fontsize=8)
            ax.set_ylabel("index [-]")
            ax.set_title(figure_label(out), fontsize=9)
            ax.axhline(0, color="k", lw=0.5)
        axes[0, 0].legend(fontsize=8)
        fig.suptitle(f"Sobol indices, N = {self.n_base} ({self.n_evaluations} evaluations)", fontsize=10)
        return save_figure(fig, path, dpi=120)


def _valid_column(y: np.ndarray, name: str, notes: list[str]) -> bool:
    bad = ~np.isfinite(y)
    if bad.any():
        notes.append(f"{name}: {int(bad.sum())} of {len(y)} samples have no value (not reached or invalid "
                     "vehicle); indices not computed, narrow the ranges")
        return False
    if np.ptp(y) <= 1e-12 * max(1.0, float(np.abs(y).max())):
        notes.append(f"{name}: does not vary over these ranges; every index is 0")
        return False
    return True


def sobol_indices(model: Model, problem: Problem, n: int = 256, *, seed: int = 0, second_order: bool = False,
                  outputs: Sequence[str] | None = None, num_resamples: int = 100,
                  conf_level: float = 0.95) -> SobolResult:
    """Sobol first-, total- (and optionally second-) order indices of ``model`` over ``problem``.

    Parameters
    ----------
    model : callable
        ``model(X: (N, D)) -> Y: (N, K)`` (or shape (N,) for one output).
    problem : Problem
        Inputs and their uniform ranges.
    n : int
        Base sample size (a power of 2 keeps the Sobol' sequence balanced).
    seed : int
        Seed of the scrambled sequence and of the bootstrap (results are reproducible).
    second_order : bool
        Also estimate pairwise indices (cost ``N (2D + 2)`` instead of ``N (D + 2)``).
    outputs : sequence of str, optional
        Names of the K outputs (default ``y0, y1, ...``).

    Returns
    -------
    SobolResult
    """
    from SALib.analyze import sobol as sobol_analyze
    from SALib.sample import sobol as sobol_sample

    if n < 2:
        raise InputError([f"Sobol base sample size must be at least 2 (got {n})"])
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # SALib warns about non-powers of 2; documented above
        X = sobol_sample.sample(problem.salib, n, calc_second_order=second_order, seed=seed)
    Y = np.asarray(model(X), dtype=float)
    if Y.ndim == 1:
        Y = Y[:, None]
    names = tuple(outputs) if outputs is not None else tuple(f"y{k}" for k in range(Y.shape[1]))
    rows, rows2, notes = [], [], []
    for k, out in enumerate(names):
        y = Y[:, k]
        if not _valid_column(y, out, notes):
            zero = 0.0 if np.isfinite(y).all() else np.nan
            rows += [{"output": out, "parameter": p, "S1": zero, "S1_conf": np.nan, "ST": zero, "ST_conf": np.nan,
                      "interaction": zero} for p in problem.names]
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            si = sobol_analyze.analyze(problem.salib, y, calc_second_order=second_order,
                                       num_resamples=num_resamples, conf_level=conf_level, seed=seed)
        for i, p in enumerate(problem.names):
            rows.append({"output": out, "parameter": p, "S1": float(si["S1"][i]), "S1_conf": float(si["S1_conf"][i]),
                         "ST": float(si["ST"][i]), "ST_conf": float(si["ST_conf"][i]),
                         "interaction": float(si["ST"][i] - si["S1"][i])})
        if second_order:
            for i in range(len(problem.names)):
                for j in range(i + 1, len(problem.names)):
                    rows2.append({"output": out, "parameter_i": problem.names[i], "parameter_j": problem.names[j],
                                  "S2": float(si["S2"][i, j]), "S2_conf": float(si["S2_conf"][i, j])})
        s1sum = float(np.sum(si["S1"]))
        if s1sum < 0.9:
            notes.append(f"{out}: the first-order indices add up to {s1sum:.2f} < 1: about {1 - s1sum:.0%} of the "
                         "variance comes from interactions the univariate method cannot see")
    return SobolResult(problem, names, n, len(X), pd.DataFrame(rows),
                       pd.DataFrame(rows2, columns=["output", "parameter_i", "parameter_j", "S2", "S2_conf"]),
                       tuple(notes), time.perf_counter() - t0, seed, X, Y)


# ----------------------------------------------------------------- Morris
@dataclass(frozen=True)
class MorrisResult:
    """Morris screening per output and parameter.

    ``indices`` columns: output, parameter, mu, mu_star, mu_star_conf, sigma, mu_star_rel
    (mu_star / mean |output|: the effect of moving the parameter across its range, as a
    fraction of the output's typical size).
    """

    problem: Problem
    outputs: tuple[str, ...]
    trajectories: int
    n_evaluations: int
    indices: pd.DataFrame
    notes: tuple[str, ...] = ()
    elapsed_s: float = 0.0
    seed: int | None = None

    def to_json_dict(self) -> dict[str, Any]:
        return {
            "method": "morris", "parameters": list(self.problem.names),
            "bounds": [list(b) for b in self.problem.bounds], "outputs": list(self.outputs),
            "trajectories": self.trajectories, "n_evaluations": self.n_evaluations, "seed": self.seed,
            "indices": self.indices.to_dict(orient="records"), "notes": list(self.notes),
            "elapsed_s": self.elapsed_s,
        }

    def plot(self, path: Path) -> Path:
        """mu* against sigma per output (parameters far right matter; high sigma: non-linear/interacting)."""
        plt = _plt()
        k = len(self.outputs)
        fig, axes = plt.subplots(1, k, figsize=(4.2 * k, 3.8), squeeze=False)
        for ax, out in zip(axes[0], self.outputs, strict=True):
            d = self.indices[self.indices["output"] == out]
            ax.scatter(d["mu_star"], d["sigma"])
            for _, r in d.iterrows():
                ax.annotate(r["parameter"], (r["mu_star"], r["sigma"]), fontsize=7)
            ax.set_xlabel("μ* [figure unit]")
            ax.set_ylabel("σ [figure unit]")
            ax.set_title(figure_label(out), fontsize=9)
        fig.suptitle(f"Morris screening, {self.trajectories} trajectories", fontsize=10)
        return save_figure(fig, path, dpi=120)


def morris_screening(model: Model, problem: Problem, trajectories: int = 10, *, num_levels: int = 4, seed: int = 0,
                     outputs: Sequence[str] | None = None, num_resamples: int = 100,
                     conf_level: float = 0.95) -> MorrisResult:
    """Morris elementary effects of ``model`` over ``problem`` (cost ``trajectories x (D + 1)``)."""
    from SALib.analyze import morris as morris_analyze
    from SALib.sample import morris as morris_sample

    if trajectories < 2:
        raise InputError([f"Morris needs at least 2 trajectories (got {trajectories})"])
    t0 = time.perf_counter()
    X = morris_sample.sample(problem.salib, trajectories, num_levels=num_levels, seed=seed)
    Y = np.asarray(model(X), dtype=float)
    if Y.ndim == 1:
        Y = Y[:, None]
    names = tuple(outputs) if outputs is not None else tuple(f"y{k}" for k in range(Y.shape[1]))
    rows, notes = [], []
    for k, out in enumerate(names):
        y = Y[:, k]
        if not _valid_column(y, out, notes):
            rows += [{"output": out, "parameter": p, "mu": np.nan, "mu_star": np.nan, "mu_star_conf": np.nan,
                      "sigma": np.nan, "mu_star_rel": np.nan} for p in problem.names]
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            si = morris_analyze.analyze(problem.salib, X, y, num_resamples=num_resamples, conf_level=conf_level,
                                        num_levels=num_levels, seed=seed)
        scale = float(np.mean(np.abs(y))) or 1.0
        for i, p in enumerate(problem.names):
            rows.append({"output": out, "parameter": p, "mu": float(si["mu"][i]), "mu_star": float(si["mu_star"][i]),
                         "mu_star_conf": float(si["mu_star_conf"][i]), "sigma": float(si["sigma"][i]),
                         "mu_star_rel": float(si["mu_star"][i]) / scale})
    return MorrisResult(problem, names, trajectories, len(X), pd.DataFrame(rows), tuple(notes),
                        time.perf_counter() - t0, seed)


# ----------------------------------------------------------------- on a vehicle
def vehicle_sobol(vehicle: Vehicle | str, outputs: Sequence[str], params: Sequence[str] | None = None, *,
                  ranges_pct: Mapping[str, tuple[float, float]] | None = None, n: int = 256, seed: int = 0,
                  second_order: bool = False, coupled: bool = True, workers: int | None = None,
                  scheduler: str | None = None, progress: ProgressArg = False,
                  checkpoint: Path | None = None) -> SobolResult:
    """Sobol indices of status figures over relative parameter ranges (fractions in ``problem.bounds``).

    ``checkpoint`` (an ``.npz`` path) lets an interrupted study resume where it stopped.
    """
    prob = vehicle_problem(vehicle, params, ranges_pct)
    model = VehicleModel(vehicle, prob.names, outputs, coupled=coupled, workers=workers, scheduler=scheduler,
                         progress=progress, checkpoint=checkpoint)
    res = sobol_indices(model, prob, n, seed=seed, second_order=second_order, outputs=outputs)
    notes = _run_notes(res.notes, model)
    notes.append("coupled: cell-count changes carry their pack mass into the curb mass" if coupled
                 else "decoupled: cell-count changes keep the curb mass")
    return SobolResult(res.problem, res.outputs, res.n_base, res.n_evaluations, res.indices, res.second_order,
                       tuple(notes), res.elapsed_s, seed, res.X, res.Y)


def _run_notes(notes: Sequence[str], model: VehicleModel) -> list[str]:
    """The analysis's notes plus what the last evaluation reported: failed samples and the
    samples without a value (withheld figures, with their reasons)."""
    out = list(notes)
    last = model.last
    if last is not None and last.errors:
        out.append(f"{len(last.errors)} samples failed, e.g. {next(iter(last.errors.values()))}")
    if last is not None:
        out.extend(last.nan_report())
    return out


def vehicle_morris(vehicle: Vehicle | str, outputs: Sequence[str], params: Sequence[str] | None = None, *,
                   ranges_pct: Mapping[str, tuple[float, float]] | None = None, trajectories: int = 10,
                   num_levels: int = 4, seed: int = 0, coupled: bool = True, workers: int | None = None,
                   scheduler: str | None = None, progress: ProgressArg = False) -> MorrisResult:
    """Morris screening of status figures over relative parameter ranges."""
    prob = vehicle_problem(vehicle, params, ranges_pct)
    model = VehicleModel(vehicle, prob.names, outputs, coupled=coupled, workers=workers, scheduler=scheduler,
                         progress=progress)
    res = morris_screening(model, prob, trajectories, num_levels=num_levels, seed=seed, outputs=outputs)
    notes = _run_notes(res.notes, model)
    return MorrisResult(res.problem, res.outputs, res.trajectories, res.n_evaluations, res.indices, tuple(notes),
                        res.elapsed_s, seed)


# ----------------------------------------------------------------- analytic reference cases
def ishigami(X: np.ndarray, a: float = 7.0, b: float = 0.1) -> np.ndarray:
    """Ishigami function y = sin x1 + a sin² x2 + b x3⁴ sin x1 on [-π, π]³ (Ishigami & Homma 1990).

    Known indices for a = 7, b = 0.1: S1 = (0.3139, 0.4424, 0), ST = (0.5576, 0.4424, 0.2437).
    """
    X = np.atleast_2d(X)
    return np.sin(X[:, 0]) + a * np.sin(X[:, 1]) ** 2 + b * X[:, 2] ** 4 * np.sin(X[:, 0])


ISHIGAMI_PROBLEM = Problem(("x1", "x2", "x3"), ((-np.pi, np.pi),) * 3)
ISHIGAMI_S1 = (0.3139, 0.4424, 0.0)
ISHIGAMI_ST = (0.5576, 0.4424, 0.2437)
