"""Physics checks against closed forms and conservation (docs/VALIDATION.md §4).

Complements tests/sim/test_sim.py (sedan energy audit per procedure, wheel force at steady
speed, constant-OCV resistor battery) and tests/data/test_cycles.py (WLTC checksum):

* energy audit closure on catalog architectures (deterministic sample; all of them:
  ``python bench/energy_audit_catalog.py``) and on every real car of the validation
  dataset, for every procedure that audits;
* coast-down from 120 km/h with zero wheel force against the closed form of
  m_eq dv/dt = -(a + b v²);
* battery power at steady speed against P = F v (1 + s) / (eta_tr eta_inv) + P_aux with
  constant efficiencies, and the steady-state battery loss (R0 + R1) I²;
* WLTC class 3b phase distances and maximum speeds (UN GTR No. 15 Annex 1);
* charging: chemical energy stored = N C ∫ OCV(s) ds over the SoC actually charged,
  charger loss = (1 - eta) x grid energy.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from bevtarget import architecture as arch
from bevtarget.components.maps import cell_ocv_map
from bevtarget.data.cycles import WLTC_PHASES_S, constant_speed, wltc_class3b
from bevtarget.loader import load_vehicle
from bevtarget.procedures import charging
from bevtarget.procedures.status import run_status
from bevtarget.sim import layout as L
from bevtarget.sim.compile import G, compile_vehicle
from bevtarget.sim.run import run_cycle, run_wot
from bevtarget.validation.realcars import car_to_vehicle, load_real_cars
from bevtarget.vehicle.load import with_overrides

AUDIT_TOL = 1e-3  # relative residual of the energy audit (brief: < 1e-3)
AUDITED = ["wltc", "cs150", "acceleration", "elasticity", "charging", "power_limits"]


# ------------------------------------------------------------------ energy audit closure
def _audit_errors(vehicle, tests) -> dict[str, float]:
    s = run_status(vehicle, tests=tests)
    return {f"{n}/{k}": a.rel_error for n, r in s.results.items() for k, a in r.audits.items()}


def test_energy_audit_closes_on_every_real_car_and_procedure():
    """13 real cars (FWD/RWD, NMC/LFP, 400/800 V, governed or not): every audited run closes."""
    cars = load_real_cars()
    n = 0
    for c in cars:
        for run, err in _audit_errors(car_to_vehicle(c), AUDITED).items():
            assert err < AUDIT_TOL, f"{c.key} {run}: audit residual {err:.2e}"
            n += 1
    assert n >= 13 * 10  # wltc, cs150, wot, 6 elasticity runs, 2 charges, peak power per car


def test_energy_audit_closes_on_catalog_architectures_sample():
    """A deterministic sample of 30 catalog architectures (every k-th of the enumeration), WLTC,
    acceleration and charging. All 864 with every procedure: bench/energy_audit_catalog.py."""
    archs = arch.enumerate_architectures()
    assert len(archs) >= 30
    step = len(archs) / 30.0
    sample = [archs[int(i * step)] for i in range(30)]
    for a in sample:
        code = arch.format_code(a)
        errs = _audit_errors(arch.compose_vehicle(a), ["wltc", "acceleration", "charging"])
        assert len(errs) == 4, code
        for run, err in errs.items():
            assert err < AUDIT_TOL, f"{code} {run}: audit residual {err:.2e}"


# ------------------------------------------------------------------ coast-down
def _coast_down_closed_form(m_eq: float, a: float, b: float, v0: float):
    """m_eq dv/dt = -(a + b v²): v(t) = sqrt(a/b) tan(th0 - k t), th0 = atan(v0 sqrt(b/a)), k = sqrt(ab)/m_eq;
    stops at T = th0/k after X = m_eq/(2b) ln(1 + b v0²/a)."""
    th0 = math.atan(v0 * math.sqrt(b / a))
    k = math.sqrt(a * b) / m_eq

    def v(t):
        return np.sqrt(a / b) * np.tan(np.maximum(th0 - k * np.asarray(t), 0.0))

    return v, th0 / k, m_eq / (2.0 * b) * math.log(1.0 + b * v0 * v0 / a)


@pytest.mark.parametrize("which", ["sedan", "renault_zoe_r135_ze50"])
def test_coast_down_from_120_kmh_matches_closed_form(which):
    """Zero wheel force from 120 km/h: WOT with an empty battery (BMS discharge limit 0, so the VCU
    settles no drive force and no regen is asked for). The drive units' spin losses are powered
    electrically in the model and do not act on the wheels, so the road load is a + b v² exactly:
    a = f m_test g, b = 0.5 rho CdA, inertia m_eq = m_test + wheels + rotors.
    Tolerance 1e-4 relative on stop time and distance, 0.01 m/s on v(t): explicit 10 ms steps."""
    v = load_vehicle("sedan") if which == "sedan" else car_to_vehicle(
        next(c for c in load_real_cars() if c.key == which))
    cv = compile_vehicle(v)
    v0 = 120 / 3.6
    run = run_wot(cv, v0_mps=v0, stop_distance_m=1e9, dt_s=0.01, max_time_s=400.0, soc_start=0.0)
    tr = run.trace
    assert np.abs(tr["wheel_force_front_n"]).max() == 0.0 and np.abs(tr["wheel_force_rear_n"]).max() == 0.0
    p = cv.p
    a = p[L.ROLL] * p[L.MASS_TEST] * G
    b = 0.5 * p[L.RHO] * p[L.CDA]
    v_of_t, t_stop, x_stop = _coast_down_closed_form(p[L.MASS_EQ], a, b, v0)
    t, speed, x = tr["time_s"], tr["speed_mps"], tr["distance_m"]
    i = int(np.nonzero(speed <= 0.0)[0][0])
    assert t[i] == pytest.approx(t_stop, rel=1e-4)
    assert x[i] == pytest.approx(x_stop, rel=1e-4)
    sel = t < 0.95 * t_stop
    assert np.abs(speed[sel] - v_of_t(t[sel])).max() < 0.01
    assert run.audit().rel_error < AUDIT_TOL
    # the kinetic energy lost went into drag and rolling resistance (friction brake only holds the stop)
    terms = run.audit().terms_wh
    assert terms["aero_drag"] + terms["rolling_resistance"] == pytest.approx(-terms["kinetic_change"], rel=1e-3)


# ------------------------------------------------------------------ constant speed, battery side
ETA_TR = 0.97
ETA_INV = 0.95


def _constant_efficiency_vehicle():
    """Sedan with a lossless motor (explicit zero loss map), a constant-efficiency inverter
    (0.95), a 0.97 gear mesh without drag torque, and a stiff tire (small slip)."""
    v = load_vehicle("sedan")
    m = v.front.drive.motor
    speeds = [0.0, m.max_speed_rpm]
    torques = [0.0, m.peak_torque_nm]
    ov = {"body.cg_height_m": 0.5}
    for ax in ("front", "rear"):
        ov[f"{ax}.drive.motor.loss_map"] = {"x_name": "speed_rpm", "y_name": "torque_nm", "z_name": "loss_w",
                                            "x": speeds, "y": torques, "z": [[0.0, 0.0], [0.0, 0.0]]}
        ov[f"{ax}.drive.inverter.efficiency_map"] = {"x_name": "speed_rpm", "y_name": "torque_nm",
                                                     "z_name": "efficiency", "x": speeds, "y": torques,
                                                     "z": [[ETA_INV] * 2] * 2}
        ov[f"{ax}.drive.transmission.efficiency"] = ETA_TR
        ov[f"{ax}.drive.transmission.drag_torque_nm"] = 0.0
        ov[f"{ax}.tire.slip_curve"] = {"b": 49.0, "c": 2.4, "e": 0.0}
    return with_overrides(v, ov)


@pytest.mark.parametrize("speed_kmh,grade", [(50.0, 0.0), (100.0, 0.0), (150.0, 0.0), (80.0, 0.03)])
def test_constant_speed_battery_power_matches_closed_form(speed_kmh, grade):
    """P_term = (0.5 rho CdA v² + f m g cos th + m g sin th) v (1 + s) / (eta_tr eta_inv) + P_aux,
    s the tire slip (from the trace, < 0.1 %), P_aux = (lv + pump) / eta_dcdc (no chiller at 23 °C).
    Steady state over the last 100 s of a 400 s hold; tolerance 1e-6 relative (measured ~1e-16).
    Battery: chemical - terminal power = (R0 + R1) I² at steady current (RC branch settled)."""
    cv = compile_vehicle(_constant_efficiency_vehicle())
    p = cv.p
    v = speed_kmh / 3.6
    run = run_cycle(cv, constant_speed(v, 400.0, grade=grade))
    tr = run.trace
    sel = slice(-101, -1)
    th = math.atan(grade)
    m = p[L.MASS_TEST]
    f_road = 0.5 * p[L.RHO] * p[L.CDA] * v * v + p[L.ROLL] * m * G * math.cos(th) + m * G * math.sin(th)
    ff, fr = tr["wheel_force_front_n"][sel], tr["wheel_force_rear_n"][sel]
    sf, sr = tr["slip_front"][sel], tr["slip_rear"][sel]
    assert max(sf.max(), sr.max()) < 1e-3
    wheel_power = ff * v * (1 + sf) + fr * v * (1 + sr)
    assert (ff + fr) == pytest.approx(np.full_like(ff, f_road), rel=1e-6)
    aux = (p[L.LV_LOAD] + p[L.PUMP_W]) / p[L.DCDC_EFF] + p[L.HV_LOAD]
    p_expected = wheel_power / (ETA_TR * ETA_INV) + aux
    assert tr["battery_power_w"][sel] == pytest.approx(p_expected, rel=1e-6)
    assert f_road * v / (ETA_TR * ETA_INV) + aux == pytest.approx(p_expected.mean(), rel=2e-3)
    # battery loss at steady current: (R0 + R1) I² per cell x N cells (the cell maps at this SoC/T)
    from bevtarget.components.maps import cell_resistance_maps

    cell = cv.vehicle.battery.cell
    rm = cell_resistance_maps(cell)
    soc, tc = float(tr["soc"][sel].mean()), float(tr["cell_temp_c"][sel].mean())

    def r_of(name: str) -> float:  # bilinear, z[i][j] at (soc x[i], temp y[j])
        mp = rm[name]
        return float(np.interp(soc, mp.x, [np.interp(tc, mp.y, row) for row in mp.z]))

    i_cell = tr["battery_current_a"][sel] / p[L.NP]
    n_cells = p[L.NS] * p[L.NP]
    assert tr["battery_loss_w"][sel] == pytest.approx((r_of("r0") + r_of("r1")) * i_cell**2 * n_cells, rel=5e-3)


# ------------------------------------------------------------------ WLTC phases
# UN GTR No. 15 Annex 1 (Reg. (EU) 2017/1151 Sub-Annex 1), class 3b: phase durations [s],
# distances [m] and maximum speeds [km/h].
WLTC_PHASE_FACTS = {
    "low": (589, 3095, 56.5),
    "medium": (433, 4756, 76.6),
    "high": (455, 7162, 97.4),
    "extra_high": (323, 8254, 131.3),
}


def test_wltc_phase_distances_and_maxima():
    """Per phase: duration exact, distance within 1 m, max speed within 0.05 km/h; total 23 266 m
    (0.5 m); and the driver of a real car follows it: distance driven within 0.1 % of the trace."""
    c = wltc_class3b()
    total = 0.0
    for phase, (dur, dist, vmax) in WLTC_PHASE_FACTS.items():
        a, b = WLTC_PHASES_S[phase]
        assert b - a == dur
        m = (c.time_s >= a) & (c.time_s <= b)
        d = float(np.trapezoid(c.speed_mps[m], c.time_s[m]))
        assert d == pytest.approx(dist, abs=1.0), phase
        assert c.speed_mps[m].max() * 3.6 == pytest.approx(vmax, abs=0.05), phase
        total += d
    assert total == pytest.approx(23266.0, abs=0.5)
    assert c.distance_m == pytest.approx(total, abs=1e-6)
    car = next(x for x in load_real_cars() if x.key == "vw_id3_pro_performance_58")
    run = run_cycle(compile_vehicle(car_to_vehicle(car)), c)
    assert run.distance_m == pytest.approx(c.distance_m, rel=1e-3)


# ------------------------------------------------------------------ charging balance
@pytest.mark.parametrize("which", ["sedan", "tesla_model3_rwd_2022"])
def test_charging_energy_in_equals_stored_plus_losses(which):
    """grid = stored + charger loss + battery loss + auxiliaries (to 1e-9), and independently:
    stored chemical energy = N_cells C ∫_{s0}^{s1} OCV(s) ds over the SoC actually charged (0.1 %,
    step 5 s), charger loss = (1 - eta) x grid energy for AC (1e-9). LFP case: Tesla (flat OCV)."""
    v = load_vehicle("sedan") if which == "sedan" else car_to_vehicle(
        next(c for c in load_real_cars() if c.key == which))
    cv = compile_vehicle(v)
    res = charging.run(cv)
    cell, pack = v.battery.cell, v.battery.pack
    ocv = cell_ocv_map(cell)
    n_cells = pack.cells_series * pack.cells_parallel
    for tag, eff in (("ac", v.charger.ac_efficiency), ("dc", v.charger.dc_efficiency)):
        audit = res.audits[f"charge_{tag}"]
        assert audit.rel_error < 1e-9
        tr = res.info[f"{tag}_trace"]
        s = np.linspace(tr[0, 1], tr[-1, 1], 2001)
        stored_closed_wh = n_cells * cell.capacity_ah * float(np.trapezoid(np.interp(s, ocv.x, ocv.y), s))
        assert audit.terms_wh["stored"] == pytest.approx(stored_closed_wh, rel=1e-3)
        assert audit.terms_wh["charger_loss"] == pytest.approx((1 - eff) * audit.source_wh, rel=1e-9)
        assert audit.terms_wh["battery_loss"] > 0
