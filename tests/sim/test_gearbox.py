"""Multi-speed transmissions (issue 11 item 3): schema, shift schedule, interruption, procedures.

The test car is the example sedan with its front drive removed and the catalog's two-speed
rear unit TRSM4 (published Porsche Taycan rear ratios 15.563 / 8.05) behind its rear motor
(360 N·m, 280 kW). Its two one-gear siblings ("only 1st", "only 2nd") keep that gear's
ratio, efficiency and drag, so every difference is the gearbox's.
"""

from __future__ import annotations

import numpy as np
import pytest

from bevtarget.catalog import load_catalog
from bevtarget.data.cycles import wltc_class3b
from bevtarget.errors import InputError
from bevtarget.io.vehicle_folder import write_vehicle_folder
from bevtarget.loader import load_vehicle
from bevtarget.procedures import acceleration, top_speed
from bevtarget.procedures.status import PROCEDURES, run_status
from bevtarget.sim import kernel as K
from bevtarget.sim import layout as L
from bevtarget.sim.compile import compile_vehicle
from bevtarget.sim.run import run_cycle, run_wot
from bevtarget.vehicle.schema import Vehicle

TRSM = "rear.drive.transmission"


@pytest.fixture(scope="module")
def two_speed() -> Vehicle:
    t4 = load_catalog().transmissions[4].transmission
    assert t4.ratios == (15.563, 8.05)
    return load_vehicle("sedan").with_overrides({"front.drive": None, "control.front_torque_share": 0.0, TRSM: t4.model_dump()})


def _only(v: Vehicle, gear: int) -> Vehicle:
    t = v.rear.drive.transmission
    i = gear - 1
    return v.with_overrides({f"{TRSM}.ratio": t.ratios[i], f"{TRSM}.efficiency": t.efficiencies[i],
                             f"{TRSM}.drag_torque_nm": t.drag_torques_nm[i]})


@pytest.fixture(scope="module")
def cv2(two_speed):
    return compile_vehicle(two_speed)


def _shifts(gears: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(time of each shift [s], gear engaged by it)."""
    i = np.nonzero(np.diff(gears) != 0)[0] + 1
    return t[i], gears[i]


# ------------------------------------------------------------------ schema and compiled table
def test_list_form_is_accepted_and_compiled_into_the_gear_table(two_speed, cv2):
    t = two_speed.rear.drive.transmission
    assert t.n_gears == 2 and t.efficiencies == (0.96, 0.975) and t.drag_torques_nm == (0.6, 0.6)
    p, a = cv2.p, L.AX_R
    assert p[a + L.A_NGEARS] == 2
    assert [p[a + L.A_GEAR_1 + i] for i in range(L.MAX_GEARS)] == [15.563, 8.05, 8.05, 8.05]
    assert [p[a + L.A_ETA_1 + i] for i in range(2)] == [0.96, 0.975]
    # the compiled vector starts in 1st gear
    assert (p[a + L.A_GEAR], p[a + L.A_ETA], p[a + L.A_TDRAG]) == (15.563, 0.96, 0.6)
    assert p[a + L.A_SHIFT_T] == t.shift_time_s == 0.5
    # a vehicle dict with "ratio": [15.5, 8.05] (what a real-car converter writes) validates as is
    d = two_speed.model_dump(mode="python")
    d["rear"]["drive"]["transmission"].update(ratio=[15.5, 8.05], efficiency=0.97)
    assert Vehicle.model_validate(d).rear.drive.transmission.efficiencies == (0.97, 0.97)
    # ... and so does the text form of a spreadsheet cell or a CSV field, "15.5;8.05"
    d["rear"]["drive"]["transmission"]["ratio"] = "15.5;8.05"
    assert Vehicle.model_validate(d).rear.drive.transmission.ratios == (15.5, 8.05)


def test_vehicle_folder_round_trips_a_two_speed_car(two_speed, tmp_path):
    back = load_vehicle(write_vehicle_folder(two_speed, tmp_path / "car"))
    assert back.rear.drive.transmission == two_speed.rear.drive.transmission


def test_single_speed_is_unchanged_by_the_list_form():
    """A one-element list is the single-speed unit: the same compiled vector."""
    v = load_vehicle("sedan")
    v1 = v.with_overrides({f"{TRSM}.ratio": [v.rear.drive.transmission.ratio]})
    assert np.array_equal(compile_vehicle(v).p, compile_vehicle(v1).p)
    assert compile_vehicle(v).p[L.AX_R + L.A_NGEARS] == 1


@pytest.mark.parametrize(("override", "field", "words"), [
    ({f"{TRSM}.ratio": [8.05, 15.563]}, f"{TRSM}.ratio", "does not decrease strictly"),
    ({f"{TRSM}.ratio": [15.563, 15.563]}, f"{TRSM}.ratio", "does not decrease strictly"),
    ({f"{TRSM}.ratio": []}, f"{TRSM}.ratio", "zero gears"),
    ({f"{TRSM}.ratio": [9.0, 8.0, 7.0, 6.0, 5.0]}, f"{TRSM}.ratio", "5 gears given; allowed: 1 to 4"),
    ({f"{TRSM}.ratio": [40.0, 8.05]}, f"{TRSM}.ratio", "40 (gear 1) is outside the allowed (1, 30)"),
    ({f"{TRSM}.ratio": [15.5, 0.9]}, f"{TRSM}.ratio", "0.9 (gear 2) is outside the allowed (1, 30)"),
    ({f"{TRSM}.ratio": "15,5"}, f"{TRSM}.ratio", "'15,5' is not a number"),  # a decimal comma is no gear list
    ({f"{TRSM}.ratio": "15.5; x"}, f"{TRSM}.ratio", "is not a number"),
    ({f"{TRSM}.ratio": float("nan")}, f"{TRSM}.ratio", "is not a finite number"),
    ({f"{TRSM}.ratio": "15.5; nan"}, f"{TRSM}.ratio", "is not a finite number"),
    ({f"{TRSM}.ratio": [15.5, True]}, f"{TRSM}.ratio", "True in the list is not a number"),
    ({f"{TRSM}.ratio": [15.5, 8.05], f"{TRSM}.efficiency": [0.96, 0.97, 0.98]}, f"{TRSM}:",
     "efficiency: 3 values for 2 gear(s)"),
    ({f"{TRSM}.drag_torque_nm": [0.3, 0.3]}, f"{TRSM}:", "drag_torque_nm: 2 values for 1 gear(s)"),
    ({f"{TRSM}.ratio": [15.5, 8.05], f"{TRSM}.efficiency": [0.96, 1.2]}, f"{TRSM}.efficiency",
     "1.2 (gear 2) is outside the allowed (0.8, 1]"),
    ({f"{TRSM}.shift_time_s": -0.1}, f"{TRSM}.shift_time_s", "greater than or equal to 0"),
])
def test_bad_gear_input_is_one_line_naming_the_field(override, field, words):
    with pytest.raises(InputError) as e:
        load_vehicle("sedan").with_overrides(override)
    text = str(e.value)
    assert len(text.splitlines()) == 1, text
    assert field in text and words in text, text


# ------------------------------------------------------------------ full throttle
def test_wot_upshift_where_2nd_gear_gives_more_force(cv2):
    """Closed form: in 1st gear above base speed F1 = P eta1 / v - d g1 eta1 / r; in 2nd gear below
    its base speed F2 = (T - d) g2 eta2 / r. The upshift falls at F1 = F2, within one step's speed gain."""
    p = cv2.p
    a = L.AX_R
    r, d = p[a + L.A_R], p[a + L.A_TDRAG_1]
    torque, power = p[a + L.A_TPK], p[a + L.A_PPK]
    g1, g2, e1, e2 = p[a + L.A_GEAR_1], p[a + L.A_GEAR_2], p[a + L.A_ETA_1], p[a + L.A_ETA_2]
    f2 = (torque - d) * g2 * e2 / r
    v_star = power * e1 / (f2 + d * g1 * e1 / r)
    assert v_star * g2 / r < power / torque < v_star * g1 / r  # 1st above, 2nd below base speed there
    res = acceleration.run(cv2)
    tr = res.traces["wot"]
    t_s, g_s = _shifts(tr.steps("gear_rear"), tr.steps("time_s"))
    assert list(g_s) == [2.0], "exactly one upshift in a full-throttle run"
    v_shift = np.interp(t_s[0], tr["time_s"], tr["speed_mps"])
    a_max = float(tr.steps("accel_mps2").max())
    assert v_star <= v_shift <= v_star + a_max * 0.01 + 1e-9, (v_shift * 3.6, v_star * 3.6)
    # torque interruption: the rear axle delivers nothing for shift_time_s after the shift
    steps = (tr.steps("time_s") >= t_s[0]) & (tr.steps("time_s") < t_s[0] + p[a + L.A_SHIFT_T] - 1e-9)
    assert steps.sum() == round(p[a + L.A_SHIFT_T] / 0.01)
    assert np.all(tr.steps("wheel_force_rear_n")[steps] == 0.0)
    assert tr.steps("wheel_force_rear_n")[np.argmax(steps) + steps.sum()] > 0.5 * f2


def test_wot_upshift_at_the_speed_limit_of_1st_gear(two_speed):
    """With a 10 000 rpm input limit, 1st gear ends at 10 000 rpm before 2nd gear gives more force:
    the upshift falls inside the last 1 % below that limit, where the envelope fades to zero."""
    cv = compile_vehicle(two_speed.with_overrides({f"{TRSM}.max_input_speed_rpm": 10000.0}))
    p = cv.p
    v_limit = 10000.0 * 2 * np.pi / 60 / p[L.AX_R + L.A_GEAR_1] * p[L.AX_R + L.A_R]
    r = run_wot(cv, stop_speed_mps=40.0, dt_s=0.01)
    t_s, g_s = _shifts(r.trace.steps("gear_rear"), r.trace.steps("time_s"))
    assert list(g_s) == [2.0]
    v_shift = float(np.interp(t_s[0], r.trace["time_s"], r.trace["speed_mps"]))
    assert 0.99 * v_limit <= v_shift <= v_limit, (v_shift, v_limit)


def test_two_speed_accelerates_faster_than_2nd_only_and_tops_out_above_1st_only(two_speed):
    s2 = run_status(two_speed).figures
    s_2nd = run_status(_only(two_speed, 2)).figures
    s_1st = run_status(_only(two_speed, 1)).figures
    assert s2["t_0_100kmh_s"] < s_2nd["t_0_100kmh_s"]
    assert s2["top_speed_kmh"] > s_1st["top_speed_kmh"] + 50.0
    # launch in 1st: the same launch grade as the 1st-gear car
    assert s2["max_launch_grade_pct"] == pytest.approx(s_1st["max_launch_grade_pct"], rel=1e-9)


def test_top_speed_in_the_best_gear(two_speed, cv2):
    """The top speed is the 2nd-gear car's (its speed limit in 2nd), reported in 2nd gear."""
    res = top_speed.run(cv2)
    ref = top_speed.run(_only(two_speed, 2))
    assert res.figures["top_speed_kmh"] == pytest.approx(ref.figures["top_speed_kmh"], rel=1e-9)
    assert res.info["top_speed_gears"] == {"rear": 2}
    limit = 16000 * 2 * np.pi / 60 / 8.05 * cv2.p[L.AX_R + L.A_R] * 3.6
    assert res.info["speed_limits_kmh"]["rear"] == pytest.approx(limit)
    # max_drive_force takes the better gear at every speed
    for v in (5.0, 20.0, 40.0, 55.0):
        for need in (0.0, 1500.0):  # without and with the tire slip of a needed force
            f, _ = K.max_drive_force(cv2.p, cv2.maps, v, 0.0, 0.9, 25.0, 50.0, need)
            f1, _ = K.max_drive_force(compile_vehicle(_only(two_speed, 1)).p, cv2.maps, v, 0.0, 0.9, 25.0, 50.0,
                                      need)
            f2, _ = K.max_drive_force(compile_vehicle(_only(two_speed, 2)).p, cv2.maps, v, 0.0, 0.9, 25.0, 50.0,
                                      need)
            assert f == pytest.approx(max(f1, f2), rel=1e-12)


# ------------------------------------------------------------------ cycles
def test_wltc_shifts_do_not_hunt(cv2, two_speed):
    """Bounded shift count and a minimum time in gear between shifts. Without hysteresis and
    minimum time the same car shifts about 150 times: the bound of 80 (one per 22 s) can fail."""
    r = run_cycle(cv2, wltc_class3b())
    t_s, g_s = _shifts(r.trace.steps("gear_rear"), r.trace.steps("time_s"))
    assert 4 <= t_s.size <= 80
    dwell = two_speed.rear.drive.transmission.min_time_in_gear_s
    assert np.diff(t_s).min() >= dwell - 1e-9
    assert set(np.unique(g_s)) == {1.0, 2.0}
    busy = compile_vehicle(two_speed.with_overrides({f"{TRSM}.shift_hysteresis_w": 0.0,
                                                     f"{TRSM}.min_time_in_gear_s": 0.0}))
    assert _shifts(run_cycle(busy, wltc_class3b()).trace.steps("gear_rear"), r.trace.steps("time_s"))[0].size > 80
    # the efficiency schedule uses less battery energy than either fixed gear that can drive the cycle
    e2 = r.energy_wh("battery_chemical")
    r_2nd = run_cycle(compile_vehicle(_only(two_speed, 2)), wltc_class3b())
    assert e2 < r_2nd.energy_wh("battery_chemical")


def test_single_speed_trace_has_gear_1_and_no_shift():
    r = run_cycle(compile_vehicle(load_vehicle("sedan")), wltc_class3b())
    assert np.all(r.trace["gear_front"] == 1.0) and np.all(r.trace["gear_rear"] == 1.0)
    rwd = compile_vehicle(load_vehicle("sedan").with_overrides({"front.drive": None, "control.front_torque_share": 0.0}))
    assert np.all(run_wot(rwd, stop_speed_mps=30.0).trace["gear_front"] == 0.0)


def test_energy_audit_closes_on_every_procedure_with_two_speeds(two_speed):
    s = run_status(two_speed, tests=list(PROCEDURES))
    n = 0
    for name, res in s.results.items():
        for run, audit in res.audits.items():
            assert audit.rel_error < 1e-3, f"{name}/{run}: audit error {audit.rel_error:.2e}"
            n += 1
    assert n >= 10 and set(s.results) == set(PROCEDURES)
