"""The thermal guard of the ``efficiency`` split (control/vcu.py; docs/MODEL.md §VCU, model version 3)."""

from __future__ import annotations

import numpy as np
import pytest

from bevtarget.control import vcu
from bevtarget.data.cycles import wltc_class3b
from bevtarget.procedures import gradeability
from bevtarget.procedures.base import as_compiled
from bevtarget.sim import layout as L
from bevtarget.sim.run import run_cycle


@pytest.fixture(scope="module")
def three_motor():
    """2333333033021: two front PMSMs, one rear, the database's efficiency split (the case that was not
    monotone: the rear alone overheated at 59-64 % while a steeper 67 % grade, shared, held)."""
    return as_compiled("2333333033021")


def test_guard_band(three_motor):
    p = three_motor.p
    ds_f, ds_r = p[L.AX_F + L.A_DSTART], p[L.AX_R + L.A_DSTART]
    g = vcu.THERMAL_GUARD_K
    assert not vcu.thermally_guarded(p, ds_f - g - 0.1, ds_r - g - 0.1)
    assert vcu.thermally_guarded(p, ds_f - g, 20.0)
    assert vcu.thermally_guarded(p, 20.0, ds_r - g + 1.0)


def test_thermal_split_shares_by_capability_and_headroom(three_motor):
    p = three_motor.p
    cap_f = p[L.AX_F + L.A_NMOT] * p[L.AX_F + L.A_TPK] * p[L.AX_F + L.A_GEAR] * p[L.AX_F + L.A_ETA] / p[L.AX_F + L.A_R]
    cap_r = p[L.AX_R + L.A_NMOT] * p[L.AX_R + L.A_TPK] * p[L.AX_R + L.A_GEAR] * p[L.AX_R + L.A_ETA] / p[L.AX_R + L.A_R]
    ds = p[L.AX_R + L.A_DSTART]
    # equal windings: the motors' capability share (two front motors: about two thirds front)
    ff, fr = vcu.thermal_split(p, 3000.0, 1e5, 1e5, ds - 15.0, ds - 15.0)
    assert ff + fr == pytest.approx(3000.0)
    assert ff / 3000.0 == pytest.approx(cap_f / (cap_f + cap_r), rel=1e-12)
    # a hotter rear gets less, one at its derating start nothing (the front takes all it can)
    ff2, fr2 = vcu.thermal_split(p, 3000.0, 1e5, 1e5, ds - 15.0, ds - 5.0)
    assert fr2 < fr and ff2 + fr2 == pytest.approx(3000.0)
    ff3, fr3 = vcu.thermal_split(p, 3000.0, 1e5, 1e5, ds - 15.0, ds)
    assert fr3 == 0.0 and ff3 == pytest.approx(3000.0)
    # the share never breaks an axle's limit: the overflow goes to the other
    ff4, fr4 = vcu.thermal_split(p, 3000.0, 1000.0, 1e5, ds - 15.0, ds - 15.0)
    assert ff4 == pytest.approx(1000.0) and fr4 == pytest.approx(2000.0)


def test_hold_margin_is_monotone_in_the_grade(three_motor):
    s = gradeability.Settings()
    grades = np.linspace(0.0, 1.0, 21)
    held = [gradeability.hold_margin(three_motor, g, s)[0] > 0 for g in grades]
    first_fail = held.index(False)
    assert not any(held[first_fail:])  # once lost, never held again at a steeper grade
    hold = gradeability.run(three_motor).figures["max_hold_grade_pct"]
    assert grades[first_fail - 1] * 100 <= hold < grades[first_fail] * 100


def test_cycles_never_reach_the_guard():
    """The WLTC of the 4-motor architecture stays far below the guard band: the guard changes no cycle."""
    cv = as_compiled("8333333022022")
    tr = run_cycle(cv, wltc_class3b()).trace
    for base, ch in ((L.AX_F, "motor_temp_front_c"), (L.AX_R, "motor_temp_rear_c")):
        assert tr[ch].max() < cv.p[base + L.A_DSTART] - vcu.THERMAL_GUARD_K - 20.0


def test_an_axle_the_guard_leaves_out_idles_with_its_drag(three_motor):
    """A rear winding at its derating start gets no share: the rear idles (its drag on the wheels) and
    the front makes that drag up, as an idle axle of any split."""
    from bevtarget.sim import kernel as K

    p = three_motor.p
    ds = p[L.AX_R + L.A_DSTART]
    ff, fr, want_f, want_r = K.settle_drive(p, three_motor.maps, 3000.0, 1e5, 1e5, 20.0, 8000.0, 8000.0,
                                            np.zeros(1, np.int64), True, True, ds - 30.0, ds)
    drag = K.idle_force(p, L.AX_R, 20.0)
    assert drag < 0.0
    assert fr == drag and ff == pytest.approx(3000.0 - drag)
    assert want_f and not want_r
