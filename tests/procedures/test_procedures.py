"""Procedure-level behaviour: what limits, what is not reached and why, charging, gradeability."""

import numpy as np
import pytest

from bevtarget.loader import load_vehicle
from bevtarget.procedures import charging, elasticity, gradeability, top_speed
from bevtarget.procedures.status import as_compiled, run_status
from bevtarget.sim import layout as L
from bevtarget.sim.compile import compile_vehicle
from bevtarget.vehicle.load import with_overrides


@pytest.fixture(scope="module")
def sedan():
    return as_compiled("sedan")


def test_top_speed_limited_by_transmission_speed(sedan):
    """TRSM 1 allows 17 000 rpm: v = 17000 rpm / 9.19 x 2 pi r / 60 (r = 0.291 m) = 203 km/h."""
    r = top_speed.run(sedan)
    p = sedan.p
    v_lim = p[L.AX_F + L.A_WMAX] / p[L.AX_F + L.A_GEAR] * p[L.AX_F + L.A_R] * 3.6
    assert r.figures["top_speed_kmh"] == pytest.approx(v_lim, rel=0.01)
    assert r.info["top_speed_limiter"] == "motor or transmission speed"


def test_top_speed_power_limited_and_governor():
    v = load_vehicle("sedan")
    tall = with_overrides(v, {"front.drive.transmission.max_input_speed_rpm": 30000,
                              "rear.drive.transmission.max_input_speed_rpm": 30000,
                              "front.drive.motor.max_speed_rpm": 30000, "rear.drive.motor.max_speed_rpm": 30000,
                              "front.drive.motor.peak_power_w": 60000, "rear.drive.motor.peak_power_w": 60000})
    r = top_speed.run(compile_vehicle(tall))
    assert r.info["top_speed_limiter"] in ("motor power/torque", "battery power (BMS)")
    # closed form: P_wheels = (0.5 rho CdA v^2 + f m g) v at the top speed, P_wheels <= 2 x 60 kW x efficiencies
    cv = compile_vehicle(tall)
    vt = r.figures["top_speed_kmh"] / 3.6
    p = cv.p
    p_road = (0.5 * p[L.RHO] * p[L.CDA] * vt**2 + p[L.ROLL] * p[L.MASS_TEST] * 9.80665) * vt
    assert 0.9 * 120e3 < p_road < 120e3
    gov = with_overrides(v, {"control.speed_governor_kmh": 180})
    r = top_speed.run(compile_vehicle(gov))
    assert r.figures["top_speed_kmh"] == pytest.approx(180, rel=0.01)
    assert r.info["top_speed_limiter"] == "speed governor"


def test_elasticity_unreached_pairs_have_reasons(sedan):
    r = elasticity.run(sedan)
    assert r.figures["t_100_230kmh_s"] is None and "top speed" in r.reasons["t_100_230kmh_s"]
    assert 0 < r.figures["t_80_120kmh_s"] < r.figures["t_80_150kmh_s"]


def test_charging_audit_and_monotone_soc(sedan):
    r = charging.run(sedan)
    for tag in ("ac", "dc"):
        tr = r.info[f"{tag}_trace"]
        assert (np.diff(tr[:, 1]) > 0).all()  # SoC rises every step
        assert r.audits[f"charge_{tag}"].rel_error < 1e-9
        assert r.figures[f"charge_{tag}_grid_energy_kwh"] > 0.8 * sedan.usable_energy_wh / 1000
    # AC is limited by the 11 kW charger: time >= 80 % x UBE / (11 kW x 0.92)
    t_min = 0.8 * sedan.usable_energy_wh / (11000 * 0.92) * 60
    assert r.figures["charge_ac_5_85_min"] > t_min
    assert r.figures["charge_dc_5_85_min"] < r.figures["charge_ac_5_85_min"]


def test_dc_power_curve_limits_charging():
    v = load_vehicle("sedan")
    slow = with_overrides(v, {"charger.dc_power_curve": {"x_name": "soc", "y_name": "power_w", "x": [0, 1],
                                                         "y": [20000, 20000]}})
    r = charging.run(compile_vehicle(slow))
    tr = r.info["dc_trace"]
    assert tr[:-1, 2].max() <= 20000 * 0.985 + 1e-6


def test_gradeability(sedan):
    r = gradeability.run(sedan)
    f = r.figures
    assert 0 < f["max_hold_grade_pct"] < f["max_launch_grade_pct"]
    # launch grade cannot exceed the friction limit tan(theta) <= mu (AWD)
    assert f["max_launch_grade_pct"] / 100 < sedan.p[L.AX_F + L.A_MU]
    # the hold grade is the edge: held just below it, not held 1 % grade above
    g = f["max_hold_grade_pct"] / 100
    assert gradeability.hold_margin(sedan, g - 0.002, gradeability.Settings())[0] > 0
    m, why = gradeability.hold_margin(sedan, g + 0.01, gradeability.Settings())
    assert m < 0 and why == r.info["hold_limited_by"]


def test_status_subset_and_unknown_test():
    from bevtarget.errors import InputError

    st = run_status("sedan", ["top_speed"])
    assert "top_speed_kmh" in st.figures and "wltc_range_km" not in st.figures
    with pytest.raises(InputError, match="did you mean 'cs150'"):
        run_status("sedan", ["cs15"])


def test_status_table_batch_matches_single_runs():
    from bevtarget.procedures.batch import status_table

    v = load_vehicle("sedan")
    heavy = with_overrides(v, {"body.curb_mass_kg": 2300, "name": "heavy"})
    df = status_table([v, heavy], ["wltc", "top_speed"], workers=2)
    assert list(df["vehicle"]) == ["sedan", "heavy"]
    single = run_status(heavy, ["wltc"]).figures["wltc_consumption_battery_wh_per_km"]
    assert df.loc[1, "wltc_consumption_battery_wh_per_km"] == pytest.approx(single, rel=1e-12)
    assert df.loc[1, "wltc_consumption_battery_wh_per_km"] > df.loc[0, "wltc_consumption_battery_wh_per_km"]


def test_status_reports_progress_per_procedure():
    seen = []
    run_status("sedan", ["wltc", "top_speed"], on_progress=lambda d, t, n: seen.append((d, t, n)))
    assert seen == [(0, 2, "wltc"), (1, 2, "top_speed"), (2, 2, "done")]
