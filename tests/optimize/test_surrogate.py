"""Surrogate model on the architecture database: fit, held-out accuracy, what-if, validate, save/load, CLI."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from bevtarget.cli import app
from bevtarget.errors import InputError
from bevtarget.optimize.surrogate import (
    CODE_FEATURES,
    NUMERIC_FEATURES,
    fit_surrogate,
    load_surrogate,
    vehicle_features,
)

runner = CliRunner()
pytestmark = pytest.mark.filterwarnings("ignore::bevtarget.database.DatabaseWarning")
FIGS = ["wltc_range_km", "wltc_consumption_battery_wh_per_km", "t_0_100kmh_s"]


@pytest.fixture(scope="module")
def small_db(tmp_path_factory):
    """48 architectures spread over the thesis space (every 18th), WLTC and acceleration only."""
    from bevtarget.architecture import enumerate_architectures
    from bevtarget.database import build_database

    codes = [a.code for a in enumerate_architectures()][::18]
    path = tmp_path_factory.mktemp("db") / "small.duckdb"
    build_database(path, codes=codes, tests=["wltc", "acceleration"], workers=2, progress=False)
    return path


@pytest.fixture(scope="module")
def surrogate(small_db):
    return fit_surrogate(small_db, FIGS, seed=0, max_iter=60, folds=3, workers=1)


def test_features_of_a_vehicle_equal_the_database_columns():
    from bevtarget.architecture import architecture_parameters, compose_vehicle

    for code in ("1111111011011", "5222211011021", "8333333022012"):
        f = vehicle_features(compose_vehicle(code))
        p = architecture_parameters(code)
        for k in NUMERIC_FEATURES:
            want = np.nan if p[k] is None else float(p[k])
            assert f[k] == pytest.approx(want, rel=1e-12, nan_ok=True), (code, k)


def test_synthetic_known_function_is_learned():
    """y = 3 x0 + x1² + 2 [code == 2] + noise(1 %): held-out R² > 0.9, interval covers most rows."""
    rng = np.random.default_rng(0)
    n = 400
    df = pd.DataFrame({k: rng.integers(1, 4, n) for k in CODE_FEATURES})
    for k in NUMERIC_FEATURES:
        df[k] = rng.uniform(1.0, 2.0, n)
    y = 3 * df["usable_energy_kwh"] + df["drag_coefficient"] ** 2 + 2.0 * (df["hvbs"] == 2)
    df["t_0_100kmh_s"] = y * (1 + 0.01 * rng.standard_normal(n))
    df["status"] = "ok"
    s = fit_surrogate(df, ["t_0_100kmh_s"], seed=1, max_iter=150, workers=1)
    acc = s.accuracy.set_index("figure").loc["t_0_100kmh_s"]
    assert acc["r2"] > 0.9 and acc["mape_pct"] < 5
    assert 0.75 <= acc["coverage_90"] <= 1.0
    pred = s.predict_frame(df.iloc[:5])["t_0_100kmh_s"]
    assert np.all(pred[:, 1] <= pred[:, 0]) and np.all(pred[:, 0] <= pred[:, 2])


def test_accuracy_is_reported_per_figure(surrogate):
    acc = surrogate.accuracy.set_index("figure")
    assert list(acc.index) == FIGS
    assert (acc["n_test"] > 0).all() and acc["r2"].notna().all() and acc["mape_pct"].notna().all()
    assert acc.loc["wltc_range_km", "note"].startswith("usable energy / predicted")


def test_range_is_energy_over_predicted_consumption(surrogate):
    p = surrogate.predict("5222211011021")
    t = p.table.set_index("figure")
    e = p.features["usable_energy_kwh"] * 1000
    assert t.loc["wltc_range_km", "mean"] == pytest.approx(e / t.loc["wltc_consumption_battery_wh_per_km", "mean"])
    assert (t["low"] <= t["mean"]).all() and (t["mean"] <= t["high"]).all()


def test_what_if_flags_values_between_database_levels(surrogate):
    p = surrogate.predict("5222211011021", {"drag_coefficient": 0.26})
    assert p.features["drag_coefficient"] == pytest.approx(0.26)
    assert any("drag_coefficient = 0.26" in w for w in p.warnings)


def test_validate_simulates_the_same_vehicle(surrogate, small_db):
    from bevtarget.database import open_database

    df = open_database(small_db).set_index("code")
    code = df.index[3]
    v = surrogate.validate(code).set_index("figure")
    for f in FIGS:
        assert v.loc[f, "simulated"] == pytest.approx(float(df.loc[code, f]), rel=1e-9)
    assert v["error_pct"].notna().all()


def test_save_and_load_give_identical_predictions(surrogate, tmp_path):
    path = surrogate.save(tmp_path / "s.joblib")
    s2 = load_surrogate(path)
    a = surrogate.predict("1111111011011").table
    b = s2.predict("1111111011011").table
    pd.testing.assert_frame_equal(a, b)


def test_missing_model_file_is_a_clean_error(tmp_path):
    with pytest.raises(InputError, match="fit one"):
        load_surrogate(tmp_path / "none.joblib")


@pytest.mark.slow
def test_cli_fit_and_predict(small_db, tmp_path):
    model = tmp_path / "m.joblib"
    r = runner.invoke(app, ["surrogate", "fit", "--db", str(small_db), "--figures", ",".join(FIGS), "--save",
                            str(model), "--json"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert {a["figure"] for a in d["accuracy"]} == set(FIGS)
    r = runner.invoke(app, ["surrogate", "predict", "5222211011021", "--model", str(model), "--set", "cx=0.26",
                            "--json"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert {f["figure"] for f in d["figures"]} == set(FIGS) and d["warnings"]
    r = runner.invoke(app, ["surrogate", "predict", "5222211011021", "--model", str(model), "--validate"])
    assert r.exit_code == 0, r.output
    assert "Simulated" in r.stdout
