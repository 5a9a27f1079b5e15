"""A surrogate model of the status, fitted on the architecture database (scikit-learn).

The thesis's conclusion lists "vehicle optimization using machine learning techniques"
as future work (spec 4). This module fits, per status figure, gradient-boosted trees
(``sklearn.ensemble.HistGradientBoostingRegressor``) on the database rows:

* features: the 13 architecture code fields (native categorical splits, the
  equivalent of a one-hot encoding for trees) and the architecture's main parameters
  (usable energy, cells, masses, Cx, frontal area, radii, rolling resistance, μ,
  auxiliary load, gear ratios, peak torque/power per axle, torque share);
* per figure three models: the mean (squared error) and the 5 % and 95 % quantiles
  (pinball loss), so every prediction comes with a 90 % interval;
* held-out accuracy per figure (a seeded split, default 20 % held out): R², mean
  absolute percentage error, mean absolute error and the share of held-out rows inside
  the interval. The models used afterwards are refitted on every row.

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

from bevtarget.errors import InputError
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


def vehicle_features(vehicle: Vehicle) -> dict[str, float]:
    """The numeric features of a vehicle (same definitions as ``architecture_parameters``)."""
    from bevtarget.components.tire import rolling_radius_m
    from bevtarget.sensitivity.parameters import pack_mass_kg
    from bevtarget.sim.compile import usable_energy_wh

    pk, cell = vehicle.battery.pack, vehicle.battery.cell
    out: dict[str, float] = {
        "usable_energy_kwh": usable_energy_wh(vehicle) / 1000.0,
        "nominal_energy_kwh": pk.cells_series * pk.cells_parallel * cell.capacity_ah * cell.nominal_voltage_v / 1000.0,
        "cells_series": float(pk.cells_series), "cells_parallel": float(pk.cells_parallel),
        "pack_nominal_voltage_v": pk.cells_series * cell.nominal_voltage_v,
        "pack_mass_kg": pack_mass_kg(vehicle), "curb_mass_kg": vehicle.body.curb_mass_kg,
        "frontal_area_m2": vehicle.body.frontal_area_m2, "drag_coefficient": vehicle.body.drag_coefficient,
        "rolling_radius_front_m": rolling_radius_m(vehicle.front.tire),
        "rolling_radius_rear_m": rolling_radius_m(vehicle.rear.tire),
        "rolling_resistance_kg_per_t": 0.5 * (vehicle.front.tire.rolling_resistance_kg_per_t
                                              + vehicle.rear.tire.rolling_resistance_kg_per_t),
        "friction_coefficient": 0.5 * (vehicle.front.tire.friction_coefficient
                                       + vehicle.rear.tire.friction_coefficient),
        "aux_load_w": vehicle.auxiliaries.lv_load_w + vehicle.auxiliaries.hv_load_w,
        "front_torque_share": vehicle.control.front_torque_share,
    }
    total = 0.0
    for side, ax in (("front", vehicle.front), ("rear", vehicle.rear)):
        d = ax.drive
        out[f"gear_ratio_{side}"] = d.transmission.ratio if d else np.nan
        out[f"peak_torque_{side}_nm"] = d.motor_count * d.motor.peak_torque_nm if d else 0.0
        out[f"peak_power_{side}_w"] = d.motor_count * d.motor.peak_power_w if d else 0.0
        total += out[f"peak_power_{side}_w"]
    out["peak_power_total_w"] = total
    return out


def _metrics(y: np.ndarray, p: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> dict[str, float]:
    from sklearn.metrics import mean_absolute_error, r2_score

    nz = np.abs(y) > 1e-12
    return {
        "r2": float(r2_score(y, p)) if len(y) > 1 else float("nan"),
        "mape_pct": float(100 * np.mean(np.abs((p[nz] - y[nz]) / y[nz]))) if nz.any() else float("nan"),
        "mae": float(mean_absolute_error(y, p)),
        "coverage_90": float(np.mean((y >= lo) & (y <= hi))),
    }


def _hgb(loss: str, quantile: float | None, max_iter: int, seed: int, cat_mask: list[bool]) -> Any:
    from sklearn.ensemble import HistGradientBoostingRegressor

    kw: dict[str, Any] = {"loss": loss, "max_iter": max_iter, "learning_rate": 0.06, "min_samples_leaf": 5,
                          "l2_regularization": 1e-3, "categorical_features": cat_mask, "random_state": seed,
                          "early_stopping": False}
    if quantile is not None:
        kw["quantile"] = quantile
    return HistGradientBoostingRegressor(**kw)


@dataclass
class SurrogatePrediction:
    """Mean and 90 % interval per figure, the features used and extrapolation warnings."""

    code: str
    table: pd.DataFrame  # figure, label, mean, low, high
    features: dict[str, float]
    warnings: list[str]
    predict_ms: float
    vehicle: Vehicle | None = field(default=None, repr=False)

    def to_json_dict(self) -> dict[str, Any]:
        return {"code": self.code, "figures": self.table.to_dict(orient="records"), "features": self.features,
                "warnings": self.warnings, "predict_ms": self.predict_ms}


@dataclass
class Surrogate:
    """Fitted surrogate: per figure (mean, 5 % quantile, 95 % quantile) models and held-out accuracy."""

    figures: list[str]
    numeric_features: list[str]
    code_features: list[str]
    models: dict[str, tuple[Any, Any, Any]]
    accuracy: pd.DataFrame
    ranges: dict[str, tuple[float, float]]
    categories: dict[str, list[int]]
    meta: dict[str, Any]

    @property
    def features(self) -> list[str]:
        return list(self.code_features) + list(self.numeric_features)

    # ----------------------------------------------------------- prediction
    def predict_frame(self, X: pd.DataFrame) -> dict[str, np.ndarray]:
        """Vectorised: for rows of features, ``{figure: array (n, 3) of mean, low, high}``."""
        missing = [c for c in self.features if c not in X.columns]
        if missing:
            raise InputError([f"missing feature column(s): {', '.join(missing)}"])
        A = X[self.features].astype(float).to_numpy()
        out = {}
        for f in self.figures:
            m, lo, hi = self.models[f]
            pm, pl, ph = m.predict(A), lo.predict(A), hi.predict(A)
            low = np.minimum(np.minimum(pl, ph), pm)
            high = np.maximum(np.maximum(pl, ph), pm)
            out[f] = np.column_stack([pm, low, high])
        return out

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
        for k in self.code_features:
            if int(feats[k]) not in self.categories.get(k, []):
                warns.append(f"{k} = {int(feats[k])} never occurs in the database: treated as unknown")
        rows = [{"figure": f, "label": figure_label(f), "mean": pred[f][0, 0], "low": pred[f][0, 1],
                 "high": pred[f][0, 2]} for f in self.figures]
        return SurrogatePrediction(code, pd.DataFrame(rows), feats, warns, ms, v)

    def validate(self, arch: Any, values: Mapping[str, float] | None = None) -> pd.DataFrame:
        """Predict, then simulate the same vehicle: figure, predicted, low, high, simulated, error_pct, inside."""
        from bevtarget.procedures.status import run_status
        from bevtarget.sensitivity.evaluate import tests_for

        pred = self.predict(arch, values)
        st = run_status(pred.vehicle, tests=tests_for(self.figures))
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
    s = joblib.load(path)
    if not isinstance(s, Surrogate):
        raise InputError([f"{path}: not a bevtarget surrogate"])
    mv = getattr(bevtarget, "MODEL_VERSION", None)
    if mv is not None and s.meta.get("model_version") not in (None, mv):
        s.meta.setdefault("warnings", []).append(
            f"fitted with model version {s.meta.get('model_version')}, this is {mv}: refit it")
    return s


def fit_surrogate(db: pd.DataFrame | str | Path | None = None, figures: Sequence[str] | None = None, *,
                  test_fraction: float = 0.2, seed: int = 0, max_iter: int = 300,
                  refit: bool = True, progress: Any = False) -> Surrogate:
    """Fit the surrogate on the database.

    Parameters
    ----------
    db : DataFrame, path or None
        The architectures table (``open_database``), or a database file; default the
        default database (built when missing).
    figures : sequence of str, optional
        Figures to model (default :data:`DEFAULT_FIGURES`, those present).
    test_fraction : float
        Share of rows held out for the accuracy report (seeded split).
    seed : int
        Seed of the split and of the trees.
    max_iter : int
        Boosting iterations per model.
    refit : bool
        Refit on every row after the held-out evaluation (the models then used).
    """
    from sklearn.model_selection import train_test_split

    import bevtarget
    from bevtarget.sensitivity.evaluate import Progress

    t0 = time.perf_counter()
    db_path = None
    if db is None or isinstance(db, str | Path):
        from bevtarget.database import open_database

        db_path = str(db) if db is not None else None
        db = open_database(db, progress=bool(progress))
    df = db[db["status"] == "ok"] if "status" in db.columns else db
    code_f = [c for c in CODE_FEATURES if c in df.columns]
    num_f = [c for c in NUMERIC_FEATURES if c in df.columns]
    if not num_f and not code_f:
        raise InputError(["the database has no architecture feature columns (code fields, parameters)"])
    figs = [f for f in (figures or DEFAULT_FIGURES) if f in df.columns]
    missing = [f for f in (figures or []) if f not in df.columns]
    if missing:
        raise InputError([f"figure(s) not in the database: {', '.join(missing)}"])
    if not figs:
        raise InputError(["none of the figures is in the database"])
    if len(df) < 10:
        raise InputError([f"the database has {len(df)} usable rows; the surrogate needs at least 10"])
    feats = code_f + num_f
    cat_mask = [True] * len(code_f) + [False] * len(num_f)
    X_all = df[feats].astype(float).to_numpy()
    models: dict[str, tuple[Any, Any, Any]] = {}
    acc = []
    bar = Progress(progress, len(figs), "fitting the surrogate")
    try:
        for f in figs:
            y_all = df[f].astype(float).to_numpy()
            ok = np.isfinite(y_all)
            X, y = X_all[ok], y_all[ok]
            if len(y) < 10:
                acc.append({"figure": f, "label": figure_label(f), "n_train": len(y), "n_test": 0, "r2": np.nan,
                            "mape_pct": np.nan, "mae": np.nan, "coverage_90": np.nan,
                            "note": "fewer than 10 rows with a value: not modelled"})
                continue
            Xtr, Xte, ytr, yte = train_test_split(X, y, test_size=test_fraction, random_state=seed)
            trio = tuple(_hgb(loss, q, max_iter, seed, cat_mask).fit(Xtr, ytr) for loss, q in
                         (("squared_error", None), ("quantile", QUANTILES[0]), ("quantile", QUANTILES[1])))
            pm, pl, ph = (m.predict(Xte) for m in trio)
            lo, hi = np.minimum(np.minimum(pl, ph), pm), np.maximum(np.maximum(pl, ph), pm)
            acc.append({"figure": f, "label": figure_label(f), "n_train": len(ytr), "n_test": len(yte),
                        **_metrics(yte, pm, lo, hi), "note": ""})
            if refit:
                trio = tuple(_hgb(loss, q, max_iter, seed, cat_mask).fit(X, y) for loss, q in
                             (("squared_error", None), ("quantile", QUANTILES[0]), ("quantile", QUANTILES[1])))
            models[f] = trio  # type: ignore[assignment]
            bar.advance()
    finally:
        bar.close()
    ranges = {k: (float(np.nanmin(df[k].astype(float))), float(np.nanmax(df[k].astype(float))))
              if df[k].notna().any() else (np.nan, np.nan) for k in num_f}
    cats = {k: sorted(int(c) for c in df[k].dropna().unique()) for k in code_f}
    meta = {
        "created_utc": datetime.now(UTC).isoformat(timespec="seconds"), "rows": len(df),
        "database": db_path, "seed": seed, "test_fraction": test_fraction, "max_iter": max_iter,
        "model_version": getattr(bevtarget, "MODEL_VERSION", None), "bevtarget_version": bevtarget.__version__,
        "fit_s": time.perf_counter() - t0, "method": "HistGradientBoostingRegressor: mean + 5/95 % quantiles",
    }
    return Surrogate([f for f in figs if f in models], num_f, code_f, models, pd.DataFrame(acc), ranges, cats, meta)
