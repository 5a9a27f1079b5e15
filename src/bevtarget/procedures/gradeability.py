"""Gradeability: the steepest grade the car starts on, and the steepest grade it holds
at a set speed for a set time without thermal derating.

Launch: the largest grade (tan theta, reported in %) where the largest tractive force
at walking pace (0.1 m/s, load transfer from the slope included, traction-limited per
axle) exceeds m g (sin theta + f cos theta).
Hold: bisection on the grade of a constant-speed run (``speed_kmh`` for ``duration_s``
starting at speed) such that the speed is held within 1 km/h and no motor winding
reaches its derating temperature and no cell reaches its current-derating temperature.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bevtarget.data.cycles import constant_speed
from bevtarget.procedures.base import Result
from bevtarget.sim import kernel as K
from bevtarget.sim import layout as L
from bevtarget.sim.compile import CompiledVehicle, G
from bevtarget.sim.run import initial_soc, run_cycle


@dataclass(frozen=True)
class Settings:
    hold_speed_kmh: float = 50.0
    hold_duration_s: float = 600.0
    dt_s: float = 2.0  # constant speed: thermal time constants are minutes
    iterations: int = 8  # bisection: grade resolution = launch grade / 2^8


def launch_margin(cv: CompiledVehicle, grade: float) -> float:
    soc = initial_soc(cv, None)
    f, _ = K.max_drive_force(cv.p, cv.maps, 0.1, grade, soc, cv.p[L.T_AMB], cv.p[L.EDU_T])
    th = math.atan(grade)
    m = cv.p[L.MASS_TEST]
    return f - m * G * (math.sin(th) + cv.p[L.ROLL] * math.cos(th))


def hold_ok(cv: CompiledVehicle, grade: float, s: Settings) -> tuple[bool, str]:
    v = s.hold_speed_kmh / 3.6
    r = run_cycle(cv, constant_speed(v, s.hold_duration_s, grade), dt_s=s.dt_s)
    tr = r.trace
    p = cv.p
    if np.abs(tr["speed_mps"] - v).max() * 3.6 > 1.0:
        return False, "speed not held"
    for ax, base, ch in (("front", L.AX_F, "motor_temp_front_c"), ("rear", L.AX_R, "motor_temp_rear_c")):
        if p[base + L.A_DRIVE] > 0.5 and tr[ch].max() >= p[base + L.A_DSTART]:
            return False, f"{ax} motor derates"
    if tr["cell_temp_c"].max() >= p[L.T_DERATE]:
        return False, "battery derates"
    return True, ""


def run(cv: CompiledVehicle, *, settings: Settings = Settings()) -> Result:
    lo, hi = 0.0, 2.0
    if launch_margin(cv, 0.0) <= 0:
        return Result("gradeability", {"max_launch_grade_pct": 0.0, "max_hold_grade_pct": 0.0},
                      {"max_launch_grade_pct": "cannot start on the flat"})
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if launch_margin(cv, mid) > 0:
            lo = mid
        else:
            hi = mid
    launch = lo
    lo, hi = 0.0, launch
    why = ""
    ok0, why0 = hold_ok(cv, 0.0, settings)
    if not ok0:
        return Result("gradeability", {"max_launch_grade_pct": launch * 100, "max_hold_grade_pct": 0.0},
                      {"max_hold_grade_pct": why0})
    for _ in range(settings.iterations):
        mid = 0.5 * (lo + hi)
        ok, w = hold_ok(cv, mid, settings)
        if ok:
            lo = mid
        else:
            hi = mid
            why = w
    figures = {"max_launch_grade_pct": launch * 100.0, "max_hold_grade_pct": lo * 100.0}
    return Result("gradeability", figures, info={"hold_limited_by": why or "launch grade",
                                                 "hold_speed_kmh": settings.hold_speed_kmh,
                                                 "hold_duration_s": settings.hold_duration_s})
