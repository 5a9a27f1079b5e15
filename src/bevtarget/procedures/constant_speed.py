"""Constant-speed range at 150 km/h (thesis §3.1.1 "CS range @150kph").

The car starts at 150 km/h with a full battery and holds it for ``duration_s``;
consumption = chemical energy / distance, range = UBE / consumption.
"""

from __future__ import annotations

from dataclasses import dataclass

from bevtarget.data.cycles import constant_speed
from bevtarget.procedures.base import Result, VehicleLike, as_compiled, not_reached, procedure_doc
from bevtarget.sim.run import run_cycle


@dataclass(frozen=True)
class Settings:
    """Settings of the constant-speed run.

    Attributes
    ----------
    speed_kmh : float
        Speed held [km/h]; names the figures (``cs150_...`` at 150 km/h).
    duration_s : float
        Length of the run [s].
    dt_s : float
        Time step [s].
    """
    speed_kmh: float = 150.0
    duration_s: float = 600.0
    dt_s: float = 1.0


@procedure_doc(settings="Speed [km/h], duration [s], time step [s].")
def run(vehicle: VehicleLike, *, settings: Settings = Settings()) -> Result:
    """Hold ``speed_kmh`` on the flat for ``duration_s`` from a full battery.

    Returns the ``Result``:
    Figures ``cs150_consumption_wh_per_km`` [Wh/km] (chemical energy at the battery per
    km) and ``cs150_range_km`` [km] (usable energy / consumption), the prefix following
    ``speed_kmh``; None with the reason if the speed cannot be held within 2 km/h. Trace
    ``"cs150"``.
    """
    cv = as_compiled(vehicle)
    tag = f"cs{int(settings.speed_kmh)}"
    v = settings.speed_kmh / 3.6
    r = run_cycle(cv, constant_speed(v, settings.duration_s), dt_s=settings.dt_s, name=f"constant {settings.speed_kmh:g} km/h")
    figures: dict = {}
    reasons: dict = {}
    err = abs(r.trace.steps("speed_mps") - v).max() * 3.6
    if err > 2.0:
        not_reached(figures, reasons, f"{tag}_consumption_wh_per_km", f"cannot hold {settings.speed_kmh:g} km/h (short by {err:.1f} km/h)")
        not_reached(figures, reasons, f"{tag}_range_km", figures and reasons[f"{tag}_consumption_wh_per_km"])
    else:
        cons = r.energy_wh("battery_chemical") / (r.distance_m / 1000.0)
        figures[f"{tag}_consumption_wh_per_km"] = cons
        figures[f"{tag}_range_km"] = cv.usable_energy_wh / cons
    return Result(tag, figures, reasons, traces={tag: r.trace}, audits={tag: r.audit()})
