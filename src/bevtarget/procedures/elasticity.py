"""Elasticity: wide-open throttle from a steady speed v1 to v2.

Each pair is its own run starting at v1 (thermal state at ambient, battery full), so
the time does not include a standing start. Pairs above the top speed (the steady-state
force balance of ``top_speed``) are None with the reason, without a run.
"""

from __future__ import annotations

from dataclasses import dataclass

from bevtarget.procedures.base import Result, VehicleLike, as_compiled, not_reached, procedure_doc
from bevtarget.procedures.top_speed import reachable
from bevtarget.sim.run import crossing_time, run_wot

DEFAULT_PAIRS_KMH = ((80, 120), (100, 140), (100, 200), (40, 70), (60, 130), (80, 150), (100, 230))


@dataclass(frozen=True)
class Settings:
    """Settings of the elasticity runs.

    Attributes
    ----------
    pairs_kmh : tuple of (float, float)
        (v1, v2) pairs [km/h]: one wide-open-throttle run from a steady v1 to v2 each.
    dt_s : float
        Time step [s].
    max_time_s : float
        Longest run [s].
    """
    pairs_kmh: tuple[tuple[float, float], ...] = DEFAULT_PAIRS_KMH
    dt_s: float = 0.02
    max_time_s: float = 40.0


@procedure_doc(settings="Speed pairs [km/h], time step [s], longest run [s].")
def run(vehicle: VehicleLike, *, settings: Settings = Settings()) -> Result:
    """Wide-open throttle from a steady v1 to v2, for each pair of ``settings.pairs_kmh``.

    Returns the ``Result``:
    Figures ``t_<v1>_<v2>kmh_s`` [s] (e.g. ``t_80_120kmh_s``); None with the reason where
    v2 is above the top speed or not reached. One trace per pair, named like its figure.
    """
    cv = as_compiled(vehicle)
    figures: dict = {}
    reasons: dict = {}
    traces = {}
    audits = {}
    for v1, v2 in settings.pairs_kmh:
        key = f"t_{int(v1)}_{int(v2)}kmh_s"
        if not reachable(cv, v2 / 3.6):
            not_reached(figures, reasons, key, f"not reached: {v2:g} km/h is above the top speed")
            continue
        r = run_wot(cv, v0_mps=v1 / 3.6, stop_speed_mps=v2 / 3.6, dt_s=settings.dt_s, max_time_s=settings.max_time_s,
                    name=f"WOT {v1:g}-{v2:g} km/h")
        t = crossing_time(r.trace["time_s"], r.trace["speed_mps"], v2 / 3.6)
        if t is None:
            not_reached(figures, reasons, key, f"not reached: the car tops out at {r.trace['speed_mps'].max() * 3.6:.1f} km/h")
        else:
            figures[key] = t
        traces[key] = r.trace
        audits[key] = r.audit()
    return Result("elasticity", figures, reasons, traces=traces, audits=audits)
