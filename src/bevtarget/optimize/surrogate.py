"""A surrogate model of the status, fitted on the architecture database (scikit-learn).

The thesis's conclusion lists "vehicle optimization using machine learning techniques"
as future work (spec 4). This module fits, per status figure, gradient-boosted trees
(``sklearn.ensemble.HistGradientBoostingRegressor``) on the database rows:

* features: the 13 architecture code fields (native categorical splits, the
  equivalent of a one-hot encoding for trees) and the architecture's main parameters
  (usable energy, cells, masses, Cx, frontal area, radii, rolling resistance, μ,
  auxiliary load, gear ratios, peak torque/power per axle, torque share);
* per figure one model of the mean, and a 90 % interval from the out-of-fold residuals
  of that model (split-conformal style: 5-fold cross-validation on the training rows, the
  5 % and 95 % quantiles of the relative residual ``(y - ŷ) / ŷ``), so every prediction
  comes with an interval whose coverage is checked on the held-out rows;
* ranges are not fitted directly: ``wltc_range_km`` and ``cs150_range_km`` are the usable
  energy divided by the predicted consumption, exactly as the status computes them, so a
  what-if on the battery scales the range as the physics does (trees cannot extrapolate
  a product);
* held-out accuracy per figure (one seeded split of the rows, default 20 % held out):
  R², mean absolute percentage error, mean absolute error and the share of held-out
  rows inside the interval. The models used afterwards are refitted on every row.

What-if answers take an architecture code and parameter values (``drag_coefficient=0.25``,
``cells_parallel=22``): the values are applied to the composed vehicle through the
sensitivity parameter registry (so a cell-count change carries its pack mass, as in
the database), the features are read off the changed vehicle, and the prediction
takes milliseconds. A feature outside the range seen in the database is flagged: the
trees then extrapolate flat. :meth:`Surrogate.validate` always offers the check by
simulation.
"""

from __future__ import annotations

import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from bevtarget import safe_files
from bevtarget.errors import InputError
from bevtarget.procedures.gate import withheld_counts
from bevtarget.sensitivity.evaluate import figure_label
from bevtarget.vehicle.schema import Vehicle

#: Architecture code fields (categorical features), in code order.
CODE_FEATURES: tuple[str, ...] = (
    "hvbs", "vhcl", "aero", "whl_front", "whl_rear", "trsm_front", "mtr_front", "inv_front", "mtr_rear",
    "trsm_rear", "inv_rear", "n_mtr_front", "n_mtr_rear",
)
#: Numeric features (architecture parameters; same meaning as the database columns).
NUMERIC_FEATURES: tuple[str, ...] = (
    "usable_energy_kwh", "nominal_energy_kwh", "cells_series", "cells_parallel", "pack_nominal_voltage_v",
    "pack_mass_kg", "curb_mass_kg", "frontal_area_m2", "drag_coefficient", "rolling_radius_front_m",
    "rolling_radius_rear_m", "rolling_resistance_kg_per_t", "friction_coefficient", "aux_load_w",
    "gear_ratio_front", "gear_ratio_rear", "peak_torque_front_nm", "peak_torque_rear_nm", "peak_power_front_w",
    "peak_power_rear_w", "peak_power_total_w", "front_torque_share",
)
#: Figures fitted by default (the thesis's main status rows).
DEFAULT_FIGURES: tuple[str, ...] = (
    "wltc_range_km", "wltc_consumption_battery_wh_per_km", "wltc_powertrain_efficiency", "cs150_range_km",
    "t_0_100kmh_s", "t_0_100kmh_excl_rollout_s", "t_0_200kmh_s", "quarter_mile_s", "quarter_mile_exit_speed_kmh",
    "t_80_120kmh_s", "top_speed_kmh", "max_hold_grade_pct", "charge_dc_5_85_min", "peak_battery_power_3s_kw",
)
QUANTILES = (0.05, 0.95)
#: Figures computed from others exactly as the status does: range = usable energy / consumption.
DERIVED: dict[str, str] = {"wltc_range_km": "wltc_consumption_battery_wh_per_km",
                           "cs150_range_km": "cs150_consumption_wh_per_km"}


def vehicle_features(vehicle: Vehicle) -> dict[str, float]:
    """The numeric features of a vehicle: ``bevtarget.architecture.vehicle_parameters`` as floats
    (NaN for the gear ratio of an axle without a drive), the definitions of the database columns."""
    from bevtarget.architecture import vehicle_parameters

    vp = vehicle_parameters(vehicle)
    return {k: np.nan if vp[k] is None else float(vp[k]) for k in NUMERIC_FEATURES}  # type: ignore[arg-type]


def _metrics(y: np.ndarray, p: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> dict[str, float]:
    from sklearn.metrics import mean_absolute_error, r2_score

    nz = np.abs(y) > 1e-12
    return {
        "r2": float(r2_score(y, p)) if len(y) > 1 else float("nan"),
        "mape_pct": float(100 * np.mean(np.abs((p[nz] - y[nz]) / y[nz]))) if nz.any() else float("nan"),
        "mae": float(mean_absolute_error(y, p)),
        "coverage_90": float(np.mean((y >= lo) & (y <= hi))),
    }


def _hgb(max_iter: int, seed: int, cat_mask: list[bool] | None) -> Any:
    from sklearn.ensemble import HistGradientBoostingRegressor

    return HistGradientBoostingRegressor(loss="squared_error", max_iter=max_iter, learning_rate=0.1,
                                         max_leaf_nodes=15, min_samples_leaf=5, l2_regularization=1e-3,
                                         categorical_features=cat_mask, random_state=seed, early_stopping=False)


@dataclass
class FigureModel:
    """Mean model of one figure and its interval: ``ŷ (1 + q)`` (relative) or ``ŷ + q`` (absolute)."""

    model: Any
    q_low: float
    q_high: float
    relative: bool

    def predict(self, A: np.ndarray) -> np.ndarray:
        m = self.model.predict(A)
        if self.relative:
            lo, hi = m * (1 + self.q_low), m * (1 + self.q_high)
        else:
            lo, hi = m + self.q_low, m + self.q_high
        return np.column_stack([m, np.minimum(lo, m), np.maximum(hi, m)])


def _standardise(A: np.ndarray, mean: np.ndarray, std: np.ndarray) -> np.ndarray:
    Z = (A - mean) / std
    return np.where(np.isfinite(Z), Z, -5.0)  # an absent drive (NaN gear ratio) sits far from every ratio


def _novelty_reference(A: np.ndarray) -> dict[str, Any]:
    from sklearn.neighbors import NearestNeighbors

    mean = np.nanmean(A, axis=0)
    std = np.nanstd(A, axis=0)
    std = np.where(std > 0, std, 1.0)
    Z = _standardise(A, mean, std)
    d, _ = NearestNeighbors(n_neighbors=2).fit(Z).kneighbors(Z)
    return {"mean": mean, "std": std, "points": Z, "nn95": float(np.quantile(d[:, 1], 0.95))}


def _fit_figure(job: tuple[Any, ...]) -> tuple[str, FigureModel | None, np.ndarray, str]:
    """Worker: fit one figure. Returns (figure, final model, held-out predictions (n_test, 3), note)."""
    from sklearn.model_selection import KFold
    from threadpoolctl import threadpool_limits

    fig, X, y, train, cat_mask, seed, max_iter, folds, refit = job
    ok = np.isfinite(y)
    tr = train & ok
    if tr.sum() < max(10, folds):
        return fig, None, np.full((int((~train).sum()), 3), np.nan), "fewer than 10 training rows with a value"
    with threadpool_limits(1):
        Xtr, ytr = X[tr], y[tr]
        rel = bool(np.all(ytr > 0))
        oof = np.empty_like(ytr)
        for a, b in KFold(folds, shuffle=True, random_state=seed).split(Xtr):
            oof[b] = _hgb(max_iter, seed, cat_mask).fit(Xtr[a], ytr[a]).predict(Xtr[b])
        r = (ytr - oof) / np.abs(oof) if rel else ytr - oof
        q_lo, q_hi = (float(np.quantile(r, q)) for q in QUANTILES)
        m = _hgb(max_iter, seed, cat_mask).fit(Xtr, ytr)
        test_pred = FigureModel(m, q_lo, q_hi, rel).predict(X[~train])
        if refit:
            m = _hgb(max_iter, seed, cat_mask).fit(X[ok], y[ok])
    return fig, FigureModel(m, q_lo, q_hi, rel), test_pred, ""


@dataclass
class SurrogatePrediction:
    """Mean and 90 % interval per figure, the features used and extrapolation warnings."""

    code: str
    table: pd.DataFrame  # figure, label, mean, low, high
    features: dict[str, float]
    warnings: list[str]
    predict_ms: float
    vehicle: Vehicle | None = field(default=None, repr=False)
    novelty_ratio: float = float("nan")

    def to_json_dict(self) -> dict[str, Any]:
        return {"code": self.code, "figures": self.table.to_dict(orient="records"), "features": self.features,
                "warnings": self.warnings, "predict_ms": self.predict_ms, "novelty_ratio": self.novelty_ratio}


@dataclass
class Surrogate:
    """Fitted surrogate: per figure a mean model with its 90 % interval, derived ranges, held-out accuracy."""

    figures: list[str]
    numeric_features: list[str]
    code_features: list[str]
    models: dict[str, FigureModel]
    accuracy: pd.DataFrame
    ranges: dict[str, tuple[float, float]]
    categories: dict[str, list[int]]
    meta: dict[str, Any]
    derived: dict[str, str] = field(default_factory=dict)
    novelty: dict[str, Any] | None = None

    def novelty_ratio(self, feats: Mapping[str, float]) -> float:
        """Distance to the nearest database architecture / the database's own 95th-percentile spacing.

        Standardised numeric features; above ~1.5 the point is unlike every architecture the
        surrogate saw, whatever the per-feature ranges say.
        """
        if not self.novelty:
            return float("nan")
        nv = self.novelty
        x = _standardise(np.array([[feats[k] for k in self.numeric_features]], float), nv["mean"], nv["std"])
        d = float(np.sqrt(((nv["points"] - x) ** 2).sum(axis=1)).min())
        return d / nv["nn95"] if nv["nn95"] > 0 else float("inf") if d > 0 else 0.0

    @property
    def features(self) -> list[str]:
        return list(self.code_features) + list(self.numeric_features)

    # ----------------------------------------------------------- prediction
    def predict_frame(self, X: pd.DataFrame) -> dict[str, np.ndarray]:
        """Vectorised: for rows of features, ``{figure: array (n, 3) of mean, low, high}``."""
        missing = [c for c in self.features if c not in X.columns]
        if missing:
            raise InputError([f"missing feature column(s): {', '.join(missing)}"])
        from threadpoolctl import threadpool_limits

        A = X[self.features].astype(float).to_numpy()
        with threadpool_limits(1):  # OpenMP start-up costs more than the trees on a few rows
            out = {f: m.predict(A) for f, m in self.models.items()}
        for f, cons in self.derived.items():
            if cons in out:
                e = 1000.0 * X["usable_energy_kwh"].astype(float).to_numpy()[:, None]
                c = out[cons]
                out[f] = np.column_stack([e[:, 0] / c[:, 0], e[:, 0] / c[:, 2], e[:, 0] / c[:, 1]])
        return {f: out[f] for f in self.figures if f in out}

    def what_if_vehicle(self, arch: Any, values: Mapping[str, float] | None = None) -> tuple[str, dict[str, int], Vehicle,
                                                                                                list[str]]:
        """(code, code fields, changed vehicle, notes) for an architecture and absolute parameter values."""
        from bevtarget.architecture import compose_vehicle, parse_code
        from bevtarget.sensitivity.parameters import apply_changes, base_value, get_parameter

        a = parse_code(arch) if isinstance(arch, str) else arch
        v = compose_vehicle(a)
        notes: list[str] = []
        if values:
            rel = {}
            for k, val in values.items():
                p = get_parameter(k)
                b = base_value(p, v)
                rel[p.name] = float(val) / b - 1.0
            ch = apply_changes(v, rel, coupled=True)
            v, notes = ch.vehicle, list(ch.notes)
        return a.code, a.as_dict(), v, notes

    def predict(self, arch: Any, values: Mapping[str, float] | None = None) -> SurrogatePrediction:
        """Instant what-if: architecture code (+ parameter values) -> figures with a 90 % interval.

        Parameters
        ----------
        arch : str or Architecture
            Architecture code, e.g. ``"5222211011021"``.
        values : mapping, optional
            New absolute values of design parameters (registry names or aliases), e.g.
            ``{"drag_coefficient": 0.25, "cells_parallel": 22}``.
        """
        code, fields, v, notes = self.what_if_vehicle(arch, values)
        t0 = time.perf_counter()
        feats: dict[str, float] = {k: float(fields[k]) for k in self.code_features}
        feats.update({k: float(x) for k, x in vehicle_features(v).items() if k in self.numeric_features})
        pred = self.predict_frame(pd.DataFrame([feats]))
        ms = 1000 * (time.perf_counter() - t0)
        warns = list(notes)
        for k in self.numeric_features:
            lo, hi = self.ranges[k]
            x = feats[k]
            if np.isfinite(x) and np.isfinite(lo) and (x < lo - 1e-9 * abs(lo) or x > hi + 1e-9 * abs(hi)):
                warns.append(f"{k} = {x:g} is outside the database's range [{lo:g}, {hi:g}]: the trees do not "
                             "extrapolate (flat beyond the range); validate by simulation")
        between = []
        for k, vals in (self.novelty or {}).get("levels", {}).items():
            x = feats.get(k)
            if x is not None and np.isfinite(x) and not np.any(np.isclose(vals, x, rtol=1e-6, atol=1e-9)):
                between.append(f"{k} = {x:g} (database: {len(vals)} values, {vals.min():g} … {vals.max():g})")
        if between:
            warns.append("between the few values the database holds, where the trees are flat (answered like the "
                         "nearest architecture): " + "; ".join(between) + ". For a change of these parameters use "
                         "`bevtarget optimize rule` or validate by simulation")
        ratio = self.novelty_ratio(feats)
        if np.isfinite(ratio) and ratio > 1.5:
            warns.append(f"this combination of parameters is far from every database architecture (nearest one "
                         f"{ratio:.1f} x the database's usual spacing): the interval does not cover that; "
                         "validate by simulation")
        for k in self.code_features:
            if int(feats[k]) not in self.categories.get(k, []):
                warns.append(f"{k} = {int(feats[k])} never occurs in the database: treated as unknown")
        rows = [{"figure": f, "label": figure_label(f), "mean": pred[f][0, 0], "low": pred[f][0, 1],
                 "high": pred[f][0, 2]} for f in self.figures]
        return SurrogatePrediction(code, pd.DataFrame(rows), feats, warns, ms, v, ratio)

    def validate(self, arch: Any, values: Mapping[str, float] | None = None) -> pd.DataFrame:
        """Predict, then simulate the same vehicle: figure, predicted, low, high, simulated, error_pct, inside."""
        from bevtarget.procedures.status import run_status
        from bevtarget.sensitivity.evaluate import procedures_for

        pred = self.predict(arch, values)
        st = run_status(pred.vehicle, tests=procedures_for(self.figures))
        rows = []
        for _, r in pred.table.iterrows():
            s = st.figures.get(r["figure"])
            s = np.nan if s is None else float(s)
            err = 100 * (r["mean"] - s) / s if np.isfinite(s) and s != 0 else np.nan
            rows.append({"figure": r["figure"], "label": r["label"], "predicted": r["mean"], "low": r["low"],
                         "high": r["high"], "simulated": s, "error_pct": err,
                         "inside": bool(np.isfinite(s) and r["low"] <= s <= r["high"])})
        return pd.DataFrame(rows)

    # ----------------------------------------------------------- persistence
    def save(self, path: Path | None = None) -> Path:
        """Write the fitted surrogate (joblib pickle, atomic). Load only files you made: pickles run code."""
        import joblib

        path = Path(path) if path is not None else default_surrogate_path()
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp")
        joblib.dump(self, tmp)
        os.replace(tmp, path)
        return path

    def to_json_dict(self) -> dict[str, Any]:
        return {"figures": self.figures, "features": self.features, "meta": self.meta,
                "accuracy": self.accuracy.to_dict(orient="records")}


def default_surrogate_path() -> Path:
    from bevtarget.paths import home_dir

    return home_dir() / "surrogate.joblib"


def load_surrogate(path: Path | None = None) -> Surrogate:
    """Read a surrogate written by :meth:`Surrogate.save` (checks the model version it was fitted with)."""
    import joblib

    import bevtarget

    path = Path(path) if path is not None else default_surrogate_path()
    if not path.is_file():
        raise InputError([f"{path}: no surrogate here; fit one with `bevtarget surrogate fit`"])
    safe_files.check_regular_file(path, "surrogate file (.joblib)")
    try:  # a pickle: load only surrogates this tool wrote (joblib/pickle can run code from a foreign file)
        s = joblib.load(path)
    except Exception as exc:  # any unpickling failure means a bad file: one line, no traceback
        raise InputError([f"{path}: not a bevtarget surrogate ({type(exc).__name__})"]) from None
    if not isinstance(s, Surrogate):
        raise InputError([f"{path}: not a bevtarget surrogate"])
    mv = getattr(bevtarget, "MODEL_VERSION", None)
    if mv is not None and s.meta.get("model_version") not in (None, mv):
        s.meta.setdefault("warnings", []).append(
            f"fitted with model version {s.meta.get('model_version')}, this is {mv}: refit it")
    return s


def fit_surrogate(db: pd.DataFrame | str | Path | None = None, figures: Sequence[str] | None = None, *,
                  test_fraction: float = 0.2, seed: int = 0, max_iter: int = 200, folds: int = 5,
                  use_codes: bool = True, refit: bool = True, workers: int | None = None,
                  progress: Any = False) -> Surrogate:
    """Fit the surrogate on the database.

    Parameters
    ----------
    db : DataFrame, path or None
        The architectures table (``open_database``), or a database file; default the
        default database (built first when it holds nothing, ``ensure_database``).
    figures : sequence of str, optional
        Figures to model (default :data:`DEFAULT_FIGURES`, those present).
    test_fraction : float
        Share of rows held out for the accuracy report (one seeded split for every figure).
    seed : int
        Seed of the split, the folds and the trees.
    max_iter : int
        Boosting iterations per model.
    folds : int
        Cross-validation folds of the interval calibration.
    use_codes : bool
        Use the 13 code fields as categorical features (more accurate on the database's own
        architectures); ``False`` fits on the parameters only, which follows what-if parameter
        changes more faithfully.
    refit : bool
        Refit on every row after the held-out evaluation (the models then used).
    workers : int, optional
        Figures are fitted in parallel on :func:`bevtarget.parallel.map_unordered`.
    """
    import bevtarget
    from bevtarget.parallel import map_unordered
    from bevtarget.sensitivity.evaluate import Progress

    t0 = time.perf_counter()
    db_path = None
    if db is None or isinstance(db, str | Path):
        from bevtarget.database import ensure_database, open_database

        db_path = str(db) if db is not None else None
        if db is None:  # the default database is built on first use; a named file must exist
            db = ensure_database(progress=bool(progress))
        db = open_database(db)
    df = db[db["status"] == "ok"] if "status" in db.columns else db
    df = df.reset_index(drop=True)
    code_f = [c for c in CODE_FEATURES if c in df.columns] if use_codes else []
    num_f = [c for c in NUMERIC_FEATURES if c in df.columns]
    if not num_f:
        raise InputError(["the database has no architecture parameter columns (usable_energy_kwh, ...)"])
    missing = [f for f in (figures or []) if f not in df.columns]
    if missing:
        raise InputError([f"figure(s) not in the database: {', '.join(missing)}"])
    figs = [f for f in (figures or DEFAULT_FIGURES) if f in df.columns]
    if not figs:
        raise InputError(["none of the figures is in the database"])
    if len(df) < 20:
        raise InputError([f"the database has {len(df)} usable rows; the surrogate needs at least 20"])
    derived = {f: c for f, c in DERIVED.items() if f in figs and c in df.columns and "usable_energy_kwh" in num_f}
    fitted = list(dict.fromkeys([f for f in figs if f not in derived] + list(derived.values())))
    feats = code_f + num_f
    cat_mask = ([True] * len(code_f) + [False] * len(num_f)) if code_f else None
    X = df[feats].astype(float).to_numpy()
    rng = np.random.default_rng(seed)
    n_test = max(1, int(round(test_fraction * len(df))))
    train = np.ones(len(df), dtype=bool)
    train[rng.permutation(len(df))[:n_test]] = False
    jobs = [(f, X, df[f].astype(float).to_numpy(), train, cat_mask, seed, max_iter, folds, refit) for f in fitted]
    models: dict[str, FigureModel] = {}
    test_pred: dict[str, np.ndarray] = {}
    notes: dict[str, str] = {}
    bar = Progress(progress, len(jobs), "fitting the surrogate")
    try:
        for _, (f, m, tp, note) in map_unordered(_fit_figure, jobs, workers=workers, chunk_size=1):
            if m is not None:
                models[f] = m
            test_pred[f] = tp
            notes[f] = note
            bar.advance()
    finally:
        bar.close()
    e_test = 1000.0 * df.loc[~train, "usable_energy_kwh"].astype(float).to_numpy()
    for f, c in derived.items():
        tp = test_pred[c]
        test_pred[f] = np.column_stack([e_test / tp[:, 0], e_test / tp[:, 2], e_test / tp[:, 1]])
        notes[f] = f"usable energy / predicted {c}"
    acc = []
    withheld = withheld_counts(df, figs)
    for f in figs:
        n_none = int(df[f].isna().sum())
        if n_none:  # rows without a value are left out of the fit and the test: say so
            extra = (f"{n_none} rows without a value excluded ({withheld[f]} withheld as not valid, "
                     "the rest not reached)")
            notes[f] = f"{notes[f]}; {extra}" if notes.get(f) else extra
        y = df.loc[~train, f].astype(float).to_numpy()
        tp = test_pred.get(f)
        ok = np.isfinite(y) & (np.isfinite(tp[:, 0]) if tp is not None else False)
        n_tr = int((train & df[f].notna().to_numpy()).sum())
        if tp is None or ok.sum() < 2 or (f not in models and f not in derived):
            acc.append({"figure": f, "label": figure_label(f), "n_train": n_tr, "n_test": int(ok.sum()),
                        "r2": np.nan, "mape_pct": np.nan, "mae": np.nan, "coverage_90": np.nan,
                        "note": notes.get(f) or "not modelled"})
            continue
        acc.append({"figure": f, "label": figure_label(f), "n_train": n_tr, "n_test": int(ok.sum()),
                    **_metrics(y[ok], tp[ok, 0], tp[ok, 1], tp[ok, 2]), "note": notes.get(f, "")})
    ranges = {k: (float(np.nanmin(df[k].astype(float))), float(np.nanmax(df[k].astype(float))))
              if df[k].notna().any() else (np.nan, np.nan) for k in num_f}
    cats = {k: sorted(int(c) for c in df[k].dropna().unique()) for k in code_f}
    meta: dict[str, Any] = {
        "created_utc": datetime.now(UTC).isoformat(timespec="seconds"), "rows": len(df),
        "database": db_path, "seed": seed, "test_fraction": test_fraction, "max_iter": max_iter, "folds": folds,
        "use_codes": use_codes, "model_version": getattr(bevtarget, "MODEL_VERSION", None),
        "bevtarget_version": bevtarget.__version__, "fit_s": time.perf_counter() - t0,
        "method": "HistGradientBoostingRegressor (mean) + 5-fold out-of-fold residual quantiles (90 % interval)",
    }
    if db_path is not None or db is not None:
        try:
            from bevtarget.database import database_info

            if db_path is not None:
                info = database_info(db_path)
                meta["catalog_hash"] = info.get("metadata", {}).get("catalog_hash") or info.get("catalog_hash")
        except Exception:  # informational only
            pass
    novelty = _novelty_reference(df[num_f].astype(float).to_numpy())
    novelty["levels"] = {k: np.sort(df[k].dropna().astype(float).unique()) for k in num_f
                         if 1 < df[k].dropna().nunique() <= 12}
    return Surrogate([f for f in figs if f in models or f in derived], num_f, code_f, models, pd.DataFrame(acc),
                     ranges, cats, meta, derived, novelty)
