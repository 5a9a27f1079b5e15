"""The motor envelope at the motor's own speed (issue 11, model version 3; docs/MODEL.md
"Envelope at the motor's own speed").

A driving tire turns at v (1 + s), and the motor with it, so the constant-power limit P / omega
applies at that speed: at full throttle no motor gives more than its peak power, and the
steady-state largest force F* solves F* = E(s(F*)).
"""

from __future__ import annotations

import numpy as np
import pytest

from bevtarget.sim import kernel as K
from bevtarget.sim import layout as L
from bevtarget.sim.compile import compile_vehicle
from bevtarget.sim.run import initial_soc, run_wot
from bevtarget.validation import realcars


@pytest.fixture(scope="module")
def id4():
    """VW ID.4 Pro Performance: one 150 kW rear motor, battery limit 167 kW (the envelope binds)."""
    spec = {c.key: c for c in realcars.load_validation_cars()}["vw_id4_pro_performance_77"]
    return compile_vehicle(realcars.car_to_vehicle(spec))


def test_wot_motor_holds_its_peak_power(id4):
    """0-100 km/h at full throttle: the rear motor's shaft power reaches its 150 kW rating and never
    exceeds it by more than the one-step lag of the slip (0.2 %); before version 3 it gave 154 kW
    (P (1 + s) at 2.7 % slip)."""
    p_peak = id4.p[L.AX_R + L.A_PPK] * id4.p[L.AX_R + L.A_NMOT]
    tr = run_wot(id4, stop_speed_mps=100 / 3.6, dt_s=0.01).trace
    pm = tr.steps("mech_power_rear_w")
    slip = tr.steps("slip_rear")
    assert pm.max() <= p_peak * 1.002
    assert pm.max() >= p_peak * 0.99
    hard = pm > 0.99 * p_peak
    assert slip[hard].min() > 0.01  # the power-limited stretch is at a real slip: the effect is not nil


def _fixed_point(cv, v):
    """F* with max_drive_force(v, F*) = F* (bisection on the sign, which the kernel makes exact)."""
    soc, tc, tm = initial_soc(cv, None), cv.p[L.T_AMB], cv.p[L.EDU_T]
    lo, hi = 0.0, K.max_drive_force(cv.p, cv.maps, v, 0.0, soc, tc, tm, 0.0)[0]
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if K.max_drive_force(cv.p, cv.maps, v, 0.0, soc, tc, tm, mid)[0] > mid:
            lo = mid
        else:
            hi = mid
    return lo, hi


@pytest.mark.parametrize("v_kmh", [100.0, 120.0, 145.0])  # envelope-limited (70 km/h: the battery; 160: the governor)
def test_steady_state_force_is_self_consistent(id4, v_kmh: float):
    """Above base speed: the largest force falls with the slip it causes, and its fixed point is the
    no-slip force over (1 + s(F*)) (E = (P / omega - T_drag) n G eta / r, omega proportional to 1 + s)."""
    cv, v = id4, v_kmh / 3.6
    soc, tc, tm = initial_soc(cv, None), cv.p[L.T_AMB], cv.p[L.EDU_T]
    f0 = K.max_drive_force(cv.p, cv.maps, v, 0.0, soc, tc, tm, 0.0)[0]
    needs = np.linspace(0.0, f0, 7)
    forces = [K.max_drive_force(cv.p, cv.maps, v, 0.0, soc, tc, tm, f)[0] for f in needs]
    # more force, more slip, less envelope (to the 1e-7 of the battery-limit bisection)
    assert all(a >= b - 1e-6 * f0 for a, b in zip(forces, forces[1:], strict=False))
    assert forces[-1] < forces[0] * (1.0 - 1e-3)
    lo, hi = _fixed_point(cv, v)
    assert hi - lo < 1e-6 * f0
    f_star = 0.5 * (lo + hi)
    drag_force = cv.p[L.AX_R + L.A_TDRAG] * cv.p[L.AX_R + L.A_GEAR] * cv.p[L.AX_R + L.A_ETA] / cv.p[L.AX_R + L.A_R]
    fz_r = K.capability(cv.p, cv.maps, v, 0.0, 0.0, soc, tc, 0.0, tm, tm, 0.0, 0.0,
                        np.zeros(1, np.int64)).normal_load_rear_n
    s = K.axle_slip(f_star, cv.p[L.AX_R + L.A_MU] * fz_r, cv.maps.slip_ratio_r, cv.maps.slip_r)
    assert s > 0.0
    assert (f0 + drag_force) / (f_star + drag_force) == pytest.approx(1.0 + s, rel=2e-3)


def test_zero_need_is_the_no_slip_envelope(id4):
    """f_need = 0 (nothing to deliver) keeps the envelope at the vehicle's speed."""
    cv, v = id4, 120 / 3.6
    soc, tc, tm = initial_soc(cv, None), cv.p[L.T_AMB], cv.p[L.EDU_T]
    f0 = K.max_drive_force(cv.p, cv.maps, v, 0.0, soc, tc, tm, 0.0)[0]
    cap = K.capability(cv.p, cv.maps, v, 0.0, 0.0, soc, tc, 0.0, tm, tm, 0.0, 0.0, np.zeros(1, np.int64))
    assert f0 <= cap.force_max_rear_n + 1e-9
    assert f0 > 0.999 * cap.force_max_rear_n + K.idle_force(cv.p, L.AX_F, v)  # only the battery may cut it
