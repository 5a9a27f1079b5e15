"""Top speed: the highest speed at which the largest available tractive force still
balances the road load on the flat, and what limits it.

Computed from the same capability functions the time-stepping kernel uses (motor
envelopes, speed limits with the governor, BMS power limit at a full battery and
ambient temperature): a 5 km/h scan from 1 to 500 km/h, then bisection on the last
crossing. This avoids the slow asymptotic approach of a WOT run (the thesis used a
0-400 km/h WOT "as an initial approximation").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bevtarget.procedures.base import Result, VehicleLike, as_compiled, procedure_doc
from bevtarget.sim import kernel as K
from bevtarget.sim import layout as L
from bevtarget.sim.compile import CompiledVehicle
from bevtarget.sim.run import initial_soc

LIMIT_TEXT = {1: "traction", 2: "motor power/torque", 3: "battery power (BMS)", 4: "motor or transmission speed"}


@dataclass(frozen=True)
class Settings:
    """Settings of the top-speed search.

    Attributes
    ----------
    max_kmh : float
        Upper end of the speed scan [km/h].
    """
    max_kmh: float = 500.0


def reachable(cv: CompiledVehicle, v_mps: float) -> bool:
    """True when the largest tractive force at v still exceeds the flat road load (full battery)."""
    return net_force(cv, v_mps, initial_soc(cv, None), cv.p[L.T_AMB])[0] > 0


def net_force(cv: CompiledVehicle, v: float, soc: float, tc: float) -> tuple[float, int]:
    """(largest tractive force - flat road load [N], what limits the force) at v [m/s], SoC and cell temperature."""
    drag, roll, _ = K.road_loads(cv.p, v, 0.0)
    f, lim = K.max_drive_force(cv.p, cv.maps, v, 0.0, soc, tc, cv.p[L.EDU_T], drag + roll)
    return f - drag - roll, lim


def speed_limits_kmh(cv: CompiledVehicle) -> dict[str, float]:
    out = {}
    p = cv.p
    for ax, base in (("front", L.AX_F), ("rear", L.AX_R)):
        if p[base + L.A_DRIVE] > 0.5:
            # a multi-speed axle reaches its limit in its top (last, smallest) gear
            top_gear = p[base + L.A_GEAR_1 + int(p[base + L.A_NGEARS]) - 1] if p[base + L.A_NGEARS] > 1.5 else \
                p[base + L.A_GEAR]
            out[ax] = p[base + L.A_WMAX] / top_gear * p[base + L.A_R] * 3.6
    if p[L.GOV_V] < 1e8:
        out["governor"] = p[L.GOV_V] * 3.6
    return out


@procedure_doc(settings="Upper end of the scan [km/h].")
def run(vehicle: VehicleLike, *, settings: Settings = Settings()) -> Result:
    """Highest speed where the largest tractive force balances the flat road load.

    Returns the ``Result``:
    Figure ``top_speed_kmh`` [km/h] (None if the car cannot move on the flat);
    ``info["top_speed_limiter"]`` (traction, motor, battery, speed limit or governor) and
    ``info["speed_limits_kmh"]`` [km/h]. No traces.
    """
    cv = as_compiled(vehicle)
    soc = initial_soc(cv, None)
    tc = cv.p[L.T_AMB]
    limits = speed_limits_kmh(cv)
    driven_limit = max((v for k, v in limits.items() if k != "governor"), default=0.0)
    gov = limits.get("governor", 1e9)
    # scan at 5 km/h for the last speed with a positive net force, then 40 bisections (compiled). At and
    # above the lowest of the speed limits no motor gives torque, so the scan ends at the first 5 km/h
    # point past it: the same points below it, the same last positive one and bracket [speed]
    stop_kmh = min(settings.max_kmh + 5.0, min(driven_limit, gov) + 10.0)
    vs = np.arange(1.0, stop_kmh, 5.0) / 3.6
    last, v_top = K.top_speed_search(cv.p, cv.maps, vs, soc, tc, cv.p[L.EDU_T], 40)
    if last < 0:
        return Result("top_speed", {"top_speed_kmh": None}, {"top_speed_kmh": "cannot move on the flat"})
    if v_top * 3.6 >= 0.985 * min(driven_limit, gov):
        # a speed-limited car holds its limit; the kernel's torque fade over the last 1 % below
        # it is a numerical smoothing, so the limit itself is the top speed
        limiter = "speed governor" if gov <= driven_limit else "motor or transmission speed"
        v_top = min(driven_limit, gov) / 3.6
    else:
        _, lim = net_force(cv, v_top * 0.999, soc, tc)
        limiter = LIMIT_TEXT.get(lim, "motor power/torque")
    figures = {"top_speed_kmh": v_top * 3.6}
    info = {"top_speed_limiter": limiter, "speed_limits_kmh": limits}
    if cv.p[L.AX_F + L.A_NGEARS] > 1.5 or cv.p[L.AX_R + L.A_NGEARS] > 1.5:
        # multi-speed: the gears (1 = 1st) of the largest tractive force just below the top speed
        # (the no-slip envelope, f_need = 0: at 0.999 of a speed limit the road load's tire slip would put
        # the motor of every gear past its limit, and the report would lose the gear that holds it)
        gf, gr = K.best_gears(cv.p, cv.maps, v_top * 0.999, 0.0, soc, tc, cv.p[L.EDU_T], 0.0)
        info["top_speed_gears"] = {ax: g for ax, g, base in (("front", gf, L.AX_F), ("rear", gr, L.AX_R))
                                   if cv.p[base + L.A_DRIVE] > 0.5}
    return Result("top_speed", figures, info=info)
