"""What every procedure takes and returns.

Every procedure's ``run`` (and ``run_status``, ``run_cycle``) accepts a ``Vehicle``, a
``CompiledVehicle`` or a reference string through the one coercion ``as_compiled``,
called on the first line of each ``run``.
"""

from __future__ import annotations

import inspect
import textwrap
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeAlias

import pandas as pd

from bevtarget.data.cycles import Cycle
from bevtarget.errors import InputError
from bevtarget.loader import load_vehicle
from bevtarget.sim import run as _sim_run
from bevtarget.sim.compile import CompiledVehicle, compile_vehicle
from bevtarget.sim.run import DriveRun, EnergyAudit, Trace
from bevtarget.vehicle.schema import Vehicle

Figure = float | None

#: What a procedure accepts: a vehicle, a compiled vehicle, or a reference ``load_vehicle``
#: understands (an example name such as ``"sedan"``, a ``.yaml``/``.toml`` file, an
#: architecture code such as ``"5222211011021"``, a vehicle definition folder).
VehicleLike: TypeAlias = Vehicle | CompiledVehicle | str | Path


def as_compiled(vehicle: VehicleLike) -> CompiledVehicle:
    """The compiled form of anything that names or holds a vehicle.

    Parameters
    ----------
    vehicle : Vehicle, CompiledVehicle, str or pathlib.Path
        A ``CompiledVehicle`` is returned as it is; a ``Vehicle`` is compiled; a string or
        path is first loaded with ``load_vehicle`` (example name, vehicle file, architecture
        code or vehicle definition folder).

    Returns
    -------
    CompiledVehicle
        The numeric form the kernels take (parameter vector, maps, usable energy in Wh).

    Raises
    ------
    InputError
        An unknown reference, an invalid file, or an argument of another type.
    """
    if isinstance(vehicle, CompiledVehicle):
        return vehicle
    if isinstance(vehicle, Vehicle):
        return compile_vehicle(vehicle)
    if isinstance(vehicle, str | Path):
        return compile_vehicle(load_vehicle(vehicle))
    raise InputError([f"expected a Vehicle, a CompiledVehicle or a reference (example name, vehicle file, "
                      f"architecture code, vehicle definition folder); got {type(vehicle).__name__}"])


def run_cycle(vehicle: VehicleLike, cycle: Cycle, *, dt_s: float = 1.0, soc_start: float | None = None,
              name: str | None = None) -> DriveRun:
    """Drive a speed trace with the PI driver, from a full battery unless told otherwise.

    Parameters
    ----------
    vehicle : Vehicle, CompiledVehicle, str or pathlib.Path
        The vehicle, or a reference to it (see ``as_compiled``).
    cycle : Cycle
        Time [s], speed [m/s] and grade [-] to follow, e.g. ``bevtarget.wltc_class3b()``,
        ``bevtarget.constant_speed(150 / 3.6, 600.0)`` or ``bevtarget.cycles.from_arrays(...)``.
    dt_s : float, default 1.0
        Time step [s].
    soc_start : float, optional
        Displayed state of charge at the start [-] (0 = ``soc_min``, 1 = ``soc_max`` of the
        pack's usable window); None starts full.
    name : str, optional
        Name of the trace; default the cycle's name.

    Returns
    -------
    DriveRun
        ``.trace`` (a ``Trace``: ``.to_frame()`` has ``time_s``, ``speed_mps``, ... one column
        per channel), ``.energy_wh(name)`` [Wh], ``.distance_m`` [m] and ``.audit()`` (the
        energy audit).
    """
    return _sim_run.run_cycle(as_compiled(vehicle), cycle, dt_s=dt_s, soc_start=soc_start, name=name)


@dataclass(frozen=True)
class Result:
    """What a procedure returns.

    Attributes
    ----------
    procedure : str
        Name of the procedure (``"wltc"``, ``"acceleration"``, ...).
    figures : dict[str, float or None]
        Results, each key with its unit suffix (``wltc_range_km``, ``t_0_100kmh_s``); None = not
        reached, with the reason in ``reasons``.
    reasons : dict[str, str]
        Why a figure is None.
    traces : dict[str, Trace]
        The recorded runs by name (e.g. ``"wltc"``, ``"wot"``).
    audits : dict[str, EnergyAudit]
        The energy audit of each run [Wh].
    info : dict[str, Any]
        Further facts (what limits the top speed, charging limits, ...).
    """

    procedure: str
    figures: dict[str, Figure]
    reasons: dict[str, str] = field(default_factory=dict)
    traces: dict[str, Trace] = field(default_factory=dict)
    audits: dict[str, EnergyAudit] = field(default_factory=dict)
    info: dict[str, Any] = field(default_factory=dict)

    def to_frame(self) -> pd.DataFrame:
        rows = [{"figure": k, "value": v, "reason": self.reasons.get(k, "")} for k, v in self.figures.items()]
        return pd.DataFrame(rows)

    @property
    def max_audit_error(self) -> float:
        return max((a.rel_error for a in self.audits.values()), default=0.0)


def not_reached(figures: dict[str, Figure], reasons: dict[str, str], key: str, why: str) -> None:
    figures[key] = None
    reasons[key] = why


def procedure_doc(*, settings: str) -> Callable[[Callable[..., Result]], Callable[..., Result]]:
    """Complete a procedure's ``run`` docstring with the numpydoc sections every procedure shares.

    The source docstring holds the summary (first paragraph) and, after "Returns the
    ``Result``:", what the result holds; this adds the ``Parameters`` section (the vehicle,
    with the one coercion ``as_compiled``, and ``settings`` described by ``settings``) and the
    ``Returns`` header, so the common text has one home.
    """

    def deco(fn: Callable[..., Result]) -> Callable[..., Result]:
        doc = inspect.cleandoc(fn.__doc__ or "")
        summary, _, returns = doc.partition("\n\nReturns the ``Result``:\n")
        body = textwrap.indent(returns.strip(), "    ")
        fn.__doc__ = (f"{summary}\n\nParameters\n----------\n"
                      "vehicle : Vehicle, CompiledVehicle, str or pathlib.Path\n"
                      "    The vehicle or a reference to it (example name, file, architecture code, folder;\n"
                      "    ``as_compiled``).\n"
                      f"settings : Settings, optional\n    {settings}\n\nReturns\n-------\nResult\n{body}\n")
        return fn

    return deco
