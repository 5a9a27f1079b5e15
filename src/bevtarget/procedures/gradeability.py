"""Gradeability: the steepest grade the car starts on, and the steepest grade it holds
at a set speed for a set time without thermal derating.

Launch: the largest grade (tan theta, reported in %) where the largest tractive force
at walking pace (0.1 m/s, load transfer from the slope included, traction-limited per
axle) exceeds m g (sin theta + f cos theta).
Hold: the steepest grade of a constant-speed run (``hold_speed_kmh`` for ``hold_duration_s``
starting at speed) on which the speed is held within 1 km/h, no motor winding reaches its
derating temperature and no cell reaches its current-derating temperature: a bracketed
root (Illinois false position) of the smallest of those margins, reported at the held side.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bevtarget.data.cycles import constant_speed
from bevtarget.procedures.base import Result, VehicleLike, as_compiled, procedure_doc
from bevtarget.sim import kernel as K
from bevtarget.sim import layout as L
from bevtarget.sim.compile import CompiledVehicle, G
from bevtarget.sim.run import initial_soc, run_cycle


@dataclass(frozen=True)
class Settings:
    """Settings of the gradeability search.

    Attributes
    ----------
    hold_speed_kmh : float
        Speed of the hold run [km/h].
    hold_duration_s : float
        Length of the hold run [s].
    dt_s : float
        Time step of the hold runs [s] (constant speed: thermal time constants are minutes).
    iterations : int
        Most runs of the root finder [-].
    grade_tolerance : float
        Bracket width at which the root finder stops [-] (tan of the slope angle; 0.002 = 0.2 % grade).
    """
    hold_speed_kmh: float = 50.0
    hold_duration_s: float = 600.0
    dt_s: float = 2.0  # constant speed: thermal time constants are minutes
    iterations: int = 16  # at most this many runs of the root finder
    grade_tolerance: float = 0.002  # bracket width at which it stops (0.2 % grade)


def launch_margin(cv: CompiledVehicle, grade: float) -> float:
    soc = initial_soc(cv, None)
    th = math.atan(grade)
    need = cv.p[L.MASS_TEST] * G * (math.sin(th) + cv.p[L.ROLL] * math.cos(th))
    f, _ = K.max_drive_force(cv.p, cv.maps, 0.1, grade, soc, cv.p[L.T_AMB], cv.p[L.EDU_T], need)
    return f - need


def hold_margin(cv: CompiledVehicle, grade: float, s: Settings) -> tuple[float, str]:
    """Smallest margin [K] of a constant-speed hold: motor windings to their derating temperature,
    cells to theirs, and the speed error to 1 km/h (10 K per km/h); negative = not held. Continuous
    and decreasing in the grade, so a root finder can use it."""
    v = s.hold_speed_kmh / 3.6
    r = run_cycle(cv, constant_speed(v, s.hold_duration_s, grade), dt_s=s.dt_s, compact=True)  # [speed] trace not kept
    tr = r.trace
    p = cv.p
    margins = [(10.0 * (1.0 - np.abs(tr["speed_mps"] - v).max() * 3.6), "speed not held"),
               (p[L.T_DERATE] - tr["cell_temp_c"].max(), "battery derates")]
    for ax, base, ch in (("front", L.AX_F, "motor_temp_front_c"), ("rear", L.AX_R, "motor_temp_rear_c")):
        if p[base + L.A_DRIVE] > 0.5:
            margins.append((p[base + L.A_DSTART] - tr[ch].max(), f"{ax} motor derates"))
    m, why = min(margins)
    return float(np.clip(m, -20.0, 20.0)), why  # clipped: a far-off run must not stall the root finder


@procedure_doc(settings="Hold speed [km/h] and duration [s], time step [s], root-finder iterations [-] and tolerance [-].")
def run(vehicle: VehicleLike, *, settings: Settings = Settings()) -> Result:
    """Steepest grade the car starts on, and steepest it holds at speed without derating.

    Returns the ``Result``:
    Figures ``max_launch_grade_pct`` and ``max_hold_grade_pct`` [%] (100 tan of the slope
    angle); ``info["hold_limited_by"]`` says what ends the hold. No traces.
    """
    cv = as_compiled(vehicle)
    lo, hi = 0.0, 2.0
    if launch_margin(cv, 0.0) <= 0:
        return Result("gradeability", {"max_launch_grade_pct": 0.0, "max_hold_grade_pct": 0.0},
                      {"max_launch_grade_pct": "cannot start on the flat"})
    launch = K.launch_grade_search(cv.p, cv.maps, initial_soc(cv, None), cv.p[L.T_AMB], cv.p[L.EDU_T], lo, hi, 40)
    f_lo, why0 = hold_margin(cv, 0.0, settings)
    if f_lo <= 0:
        return Result("gradeability", {"max_launch_grade_pct": launch * 100, "max_hold_grade_pct": 0.0},
                      {"max_hold_grade_pct": why0})
    f_hi, why = hold_margin(cv, launch, settings)
    if f_hi > 0:
        hold = launch
        why = "launch grade"
    else:
        # Illinois false position on the margin: keeps a bracket, converges in a few runs
        lo, hi = 0.0, launch
        side = 0
        for _ in range(settings.iterations):
            g = hi - f_hi * (hi - lo) / (f_hi - f_lo)
            if not (lo + 0.05 * (hi - lo) < g < hi - 0.05 * (hi - lo)):
                g = 0.5 * (lo + hi)  # keep every step a real reduction of the bracket
            fg, w = hold_margin(cv, g, settings)
            if fg > 0:
                lo, f_lo = g, fg
                if side == -1:
                    f_hi *= 0.5
                side = -1
            else:
                hi, f_hi, why = g, fg, w
                if side == 1:
                    f_lo *= 0.5
                side = 1
            if hi - lo < settings.grade_tolerance:
                break
        hold = lo
    figures = {"max_launch_grade_pct": launch * 100.0, "max_hold_grade_pct": hold * 100.0}
    return Result("gradeability", figures, info={"hold_limited_by": why,
                                                 "hold_speed_kmh": settings.hold_speed_kmh,
                                                 "hold_duration_s": settings.hold_duration_s})
