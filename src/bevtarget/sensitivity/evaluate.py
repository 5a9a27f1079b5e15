"""The simulator as a batch function ``evaluate(X: (N, D)) -> Y: (N, K)``.

Row ``X[i]`` holds relative changes (fractions, 0.03 = +3 %) of the D design
parameters; column ``Y[:, k]`` the status figure ``outputs[k]`` in its own unit (the
figure key's suffix). A figure that is not reached or withheld by the result gate
(``None`` in the status) or a row that gives an invalid vehicle is ``NaN``;
:func:`evaluate_detailed` also returns the changes actually applied (integer parameters
are rounded), the errors and the reason of every NaN (``Evaluation.nan_report()``).

Only the procedures whose figures are asked run (``run_status(v, tests=...)``), and the
rows go through :func:`bevtarget.parallel.map_unordered`, the executor of the database
build: local processes, or the Dask cluster named by ``scheduler``. A long batch can
write a checkpoint (``checkpoint=path``, ``.npz``, atomic) and resumes from it.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from bevtarget.errors import InputError
from bevtarget.loader import load_vehicle
from bevtarget.parallel import map_unordered
from bevtarget.procedures.gate import INVALID_PREFIX
from bevtarget.procedures.status import FIGURE_LABELS, PROCEDURES, Status, run_status
from bevtarget.sensitivity.parameters import Parameter, apply_changes, resolve_parameters
from bevtarget.vehicle.schema import Vehicle

ProgressArg = bool | Callable[[int, int], None] | None

#: Figures produced without any procedure (from the compiled vehicle itself).
STATIC_FIGURES = ("curb_mass_kg", "test_mass_kg", "usable_energy_kwh", "nominal_energy_kwh", "pack_mass_kg")
#: Diagnostics of the model, not design figures: left out of default output lists.
DIAGNOSTIC_FIGURES = ("energy_audit_max_rel_error", "wltc_max_speed_error_kmh", "wltc_distance_km",
                      "test_mass_kg", "nominal_energy_kwh")


# ----------------------------------------------------------------- figure -> procedure
def figure_procedures(status: Status) -> dict[str, str]:
    """Which procedure produces each figure, read from a status that ran them."""
    out = {k: "" for k in STATIC_FIGURES}
    for name, res in status.results.items():
        for k in res.figures:
            out[k] = name
    return out


@functools.lru_cache(maxsize=1)
def _reference_figure_map() -> dict[str, str]:
    return figure_procedures(run_status("sedan"))


def procedures_for(outputs: Sequence[str], figure_map: dict[str, str] | None = None) -> list[str]:
    """The procedures needed for ``outputs`` (in the status's order); InputError for an unknown figure."""
    fmap = figure_map or _reference_figure_map()
    unknown = [o for o in outputs if o not in fmap]
    if unknown:
        import difflib

        hints = []
        for u in unknown:
            c = difflib.get_close_matches(u, list(fmap), n=1)
            hints.append(f"'{u}'" + (f" (did you mean '{c[0]}'?)" if c else ""))
        raise InputError([f"unknown status figure(s) {', '.join(hints)}; see `bevtarget status --json` for the keys"])
    needed = {fmap[o] for o in outputs if fmap[o]}
    return [n for n in PROCEDURES if n in needed]


def default_outputs(status: Status) -> list[str]:
    """Every figure of ``status`` with a finite value, diagnostics left out."""
    return [k for k, v in status.figures.items()
            if v is not None and np.isfinite(v) and k not in DIAGNOSTIC_FIGURES]


def figure_label(key: str) -> str:
    return FIGURE_LABELS.get(key, key)


# ----------------------------------------------------------------- progress
class Progress:
    """Progress of a batch: a rich bar on stderr (``True``), a callback ``fn(done, total)``, or nothing."""

    def __init__(self, progress: ProgressArg, total: int, description: str):
        self.total = total
        self.done = 0
        self._fn = progress if callable(progress) else None
        self._bar: Any = None
        if progress is True and total > 0:
            from rich.console import Console
            from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeRemainingColumn
            from rich.progress import Progress as RichProgress

            self._bar = RichProgress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                                     TimeRemainingColumn(), console=Console(stderr=True), transient=True)
            self._bar.start()
            self._task = self._bar.add_task(description, total=total)

    def advance(self, n: int = 1) -> None:
        self.done += n
        if self._bar is not None:
            self._bar.update(self._task, completed=self.done)
        if self._fn is not None:
            self._fn(self.done, self.total)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.stop()
            self._bar = None


# ----------------------------------------------------------------- jobs
@dataclass(frozen=True)
class _Context:
    vehicles: tuple[Vehicle, ...]
    params: tuple[str, ...]
    outputs: tuple[str, ...]
    tests: tuple[str, ...]
    coupled: bool


def _run_job(ctx: _Context, job: tuple[int, np.ndarray]) -> tuple[np.ndarray, np.ndarray, str | None, dict[str, str]]:
    """One row: apply the changes to vehicle ``job[0]``, run the needed procedures.

    Returns Y row, applied changes, the error (or None) and, for every output that is NaN,
    why (the status's reason: not reached, or withheld by the result gate)."""
    vi, x = job
    y = np.full(len(ctx.outputs), np.nan)
    applied = np.full(len(ctx.params), np.nan)
    try:
        ch = apply_changes(ctx.vehicles[vi], dict(zip(ctx.params, (float(v) for v in x), strict=True)),
                           coupled=ctx.coupled)
        applied[:] = [ch.applied.get(p, 0.0) for p in ctx.params]
        st = run_status(ch.vehicle, tests=list(ctx.tests))
    except InputError as exc:
        return y, applied, " ".join(exc.problems), {}
    except Exception as exc:  # a simulation failure is reported per row, not fatal for the batch
        return y, applied, f"{type(exc).__name__}: {exc}", {}
    why: dict[str, str] = {}
    for k, o in enumerate(ctx.outputs):
        v = st.figures.get(o)
        if v is not None:
            y[k] = float(v)
        else:
            why[o] = st.reasons.get(o, "no value")
    return y, applied, None, why


@dataclass(frozen=True)
class Evaluation:
    """Result of :func:`evaluate_detailed`: ``Y`` (N, K), ``applied`` (N, D) fractions, per-row errors."""

    Y: np.ndarray
    applied: np.ndarray
    errors: dict[int, str]
    outputs: tuple[str, ...]
    params: tuple[str, ...]
    tests: tuple[str, ...]
    elapsed_s: float
    reasons: dict[int, dict[str, str]] = field(default_factory=dict)  # row -> output -> why it is NaN

    def nan_report(self) -> list[str]:
        """One line per output with NaN rows: how many, how many withheld as not valid, an example reason.

        Every consumer of ``Y`` adds these lines to its notes: a NaN is never averaged away silently.
        """
        lines = []
        for k, o in enumerate(self.outputs):
            bad = np.flatnonzero(~np.isfinite(self.Y[:, k]))
            if bad.size == 0:
                continue
            why = [self.reasons.get(int(i), {}).get(o) or self.errors.get(int(i), "no value") for i in bad]
            invalid = sum(1 for w in why if w.startswith(INVALID_PREFIX))
            lines.append(f"{o}: {bad.size} of {len(self.Y)} samples have no value ({invalid} withheld as not "
                         f"valid), e.g. row {int(bad[0])}: {why[0]}")
        return lines


def _key(ctx: _Context, vis: np.ndarray, X: np.ndarray) -> str:
    h = hashlib.sha256()
    h.update(json.dumps([v.model_dump(mode="json") for v in ctx.vehicles], sort_keys=True).encode())
    h.update(json.dumps([ctx.params, ctx.outputs, ctx.tests, ctx.coupled]).encode())
    h.update(np.ascontiguousarray(vis, dtype=np.int64).tobytes())
    h.update(np.ascontiguousarray(X, dtype=np.float64).tobytes())
    return h.hexdigest()


def _save_checkpoint(path: Path, key: str, Y: np.ndarray, A: np.ndarray, done: np.ndarray,
                     errors: dict[int, str], reasons: dict[int, dict[str, str]] | None = None) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez(tmp, key=np.array(key), Y=Y, A=A, done=done, errors=np.array(json.dumps(errors)),
             reasons=np.array(json.dumps(reasons or {})))
    os.replace(tmp, path)


def _load_checkpoint(path: Path, key: str, shape_y: tuple[int, int], shape_a: tuple[int, int]) -> Any:
    if not path.is_file():
        return None
    try:
        d = np.load(path, allow_pickle=False)
        if str(d["key"]) != key or d["Y"].shape != shape_y or d["A"].shape != shape_a:
            return None
        errs = {int(k): v for k, v in json.loads(str(d["errors"])).items()}
        why = {int(k): v for k, v in json.loads(str(d["reasons"])).items()} if "reasons" in d else {}
        return d["Y"].copy(), d["A"].copy(), d["done"].copy(), errs, why
    except (OSError, ValueError, KeyError):
        return None


def run_jobs(vehicles: Sequence[Vehicle], vehicle_index: np.ndarray, X: np.ndarray, params: Sequence[str],
             outputs: Sequence[str], *, tests: Sequence[str] | None = None, coupled: bool = True,
             workers: int | None = None, scheduler: str | None = None, progress: ProgressArg = False,
             chunk_size: int | None = None, checkpoint: Path | None = None,
             description: str = "simulating") -> Evaluation:
    """Rows of changes over several base vehicles (row i changes ``vehicles[vehicle_index[i]]``)."""
    t0 = time.perf_counter()
    X = np.atleast_2d(np.asarray(X, dtype=float))
    n, d = X.shape
    if d != len(params):
        raise InputError([f"X has {d} columns but {len(params)} parameters were given"])
    tests = tuple(procedures_for(outputs)) if tests is None else tuple(tests)
    ctx = _Context(tuple(vehicles), tuple(params), tuple(outputs), tests, coupled)
    vis = np.asarray(vehicle_index, dtype=int)
    Y = np.full((n, len(outputs)), np.nan)
    A = np.full((n, d), np.nan)
    done = np.zeros(n, dtype=bool)
    errors: dict[int, str] = {}
    reasons: dict[int, dict[str, str]] = {}
    key = ""
    if checkpoint is not None:
        checkpoint = Path(checkpoint)
        key = _key(ctx, vis, X)
        got = _load_checkpoint(checkpoint, key, Y.shape, A.shape)
        if got is not None:
            Y, A, done, errors, reasons = got
    todo = np.flatnonzero(~done)
    bar = Progress(progress, n, description)
    if done.any():
        bar.advance(int(done.sum()))
    if chunk_size is None:
        nw = workers or os.cpu_count() or 1
        chunk_size = int(max(1, min(32, len(todo) // (8 * nw) or 1)))
    last_save = time.perf_counter()
    try:
        fn = functools.partial(_run_job, ctx)
        items = [(int(vis[i]), X[i]) for i in todo]
        for j, (y, a, err, why) in map_unordered(fn, items, workers=workers, scheduler=scheduler,
                                                  chunk_size=chunk_size):
            i = int(todo[j])
            Y[i], A[i], done[i] = y, a, True
            if err:
                errors[i] = err
            if why:
                reasons[i] = why
            bar.advance()
            if checkpoint is not None and time.perf_counter() - last_save > 5.0:
                _save_checkpoint(checkpoint, key, Y, A, done, errors, reasons)
                last_save = time.perf_counter()
    finally:
        bar.close()
        if checkpoint is not None:
            _save_checkpoint(checkpoint, key, Y, A, done, errors, reasons)
    return Evaluation(Y, A, errors, tuple(outputs), tuple(params), tests, time.perf_counter() - t0, reasons)


def evaluate_detailed(base_vehicle: Vehicle | str, X: np.ndarray, params: Sequence[str | Parameter],
                      outputs: Sequence[str], *, coupled: bool = True, workers: int | None = None,
                      scheduler: str | None = None, progress: ProgressArg = False, chunk_size: int | None = None,
                      checkpoint: Path | None = None) -> Evaluation:
    """Like :func:`evaluate`, returning the applied changes and per-row errors too."""
    v = load_vehicle(base_vehicle)
    names = [p.name for p in resolve_parameters(list(params))]
    return run_jobs([v], np.zeros(len(np.atleast_2d(X)), dtype=int), X, names, list(outputs), coupled=coupled,
                    workers=workers, scheduler=scheduler, progress=progress, chunk_size=chunk_size,
                    checkpoint=checkpoint)


def evaluate(base_vehicle: Vehicle | str, X: np.ndarray, params: Sequence[str | Parameter], outputs: Sequence[str],
             workers: int | None = None, scheduler: str | None = None, progress: ProgressArg = False, *,
             coupled: bool = True, chunk_size: int | None = None, checkpoint: Path | None = None) -> np.ndarray:
    """Status figures for N rows of relative parameter changes.

    Parameters
    ----------
    base_vehicle : Vehicle or str
        Baseline vehicle (or any reference ``load_vehicle`` accepts).
    X : ndarray, shape (N, D)
        Relative changes (fractions: 0.03 = +3 %) of ``params``.
    params : sequence of str
        D parameter names (see :data:`bevtarget.sensitivity.parameters.PARAMETERS`).
    outputs : sequence of str
        K status figure keys (units in the keys).
    workers, scheduler
        Passed to :func:`bevtarget.parallel.map_unordered`.
    progress : bool or callable
        ``True`` for a progress bar on stderr, or ``fn(done, total)``.
    coupled : bool
        Pack-mass coupling of the cell-count parameters (see ``parameters.py``).
    checkpoint : path, optional
        ``.npz`` file to resume an interrupted batch from.

    Returns
    -------
    ndarray, shape (N, K)
        Figures; NaN where not reached or the row's vehicle is invalid.
    """
    return evaluate_detailed(base_vehicle, X, params, outputs, coupled=coupled, workers=workers,
                             scheduler=scheduler, progress=progress, chunk_size=chunk_size,
                             checkpoint=checkpoint).Y


class VehicleModel:
    """``model(X) -> Y`` for one base vehicle, the form global sensitivity and optimizers take.

    Keeps the last :class:`Evaluation` in ``last`` and counts evaluations in ``n_evaluations``.
    """

    def __init__(self, base_vehicle: Vehicle | str, params: Sequence[str | Parameter], outputs: Sequence[str], *,
                 coupled: bool = True, workers: int | None = None, scheduler: str | None = None,
                 progress: ProgressArg = False, checkpoint: Path | None = None):
        self.vehicle = load_vehicle(base_vehicle)
        self.params = [p.name for p in resolve_parameters(list(params))]
        self.outputs = list(outputs)
        self.tests = procedures_for(self.outputs)
        self.coupled = coupled
        self.workers = workers
        self.scheduler = scheduler
        self.progress = progress
        self.checkpoint = checkpoint
        self.n_evaluations = 0
        self.last: Evaluation | None = None

    def __call__(self, X: np.ndarray) -> np.ndarray:
        ev = run_jobs([self.vehicle], np.zeros(len(np.atleast_2d(X)), dtype=int), X, self.params, self.outputs,
                      tests=self.tests, coupled=self.coupled, workers=self.workers, scheduler=self.scheduler,
                      progress=self.progress, checkpoint=self.checkpoint)
        self.n_evaluations += len(ev.Y)
        self.last = ev
        return ev.Y
