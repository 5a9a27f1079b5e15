"""The status: every procedure (or a chosen subset) of one vehicle, as one table.

Procedures are registered explicitly in ``PROCEDURES`` (name -> module with ``run`` and
``Settings``). ``run_status`` takes a Vehicle, a CompiledVehicle or any reference
``load_vehicle`` understands.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from types import ModuleType
from typing import Any

import pandas as pd

from bevtarget import units
from bevtarget.errors import InputError
from bevtarget.procedures import (
    acceleration,
    charging,
    constant_speed,
    elasticity,
    gradeability,
    power_limits,
    top_speed,
    wltc,
)
from bevtarget.procedures.base import Result
from bevtarget.sim.compile import CompiledVehicle, compile_vehicle
from bevtarget.vehicle.load import load_vehicle
from bevtarget.vehicle.schema import Vehicle

PROCEDURES: dict[str, ModuleType] = {
    "wltc": wltc,
    "cs150": constant_speed,
    "acceleration": acceleration,
    "elasticity": elasticity,
    "top_speed": top_speed,
    "gradeability": gradeability,
    "charging": charging,
    "power_limits": power_limits,
}

# every figure with its display label and unit (for tables, workbooks and the app): the registry's
FIGURE_LABELS: dict[str, str] = units.FIGURE_LABELS


def figure_unit(key: str) -> str:
    """Display unit of a figure ("-" dimensionless; the registry ``bevtarget.units``)."""
    return units.unit(key)


@dataclass(frozen=True)
class Status:
    vehicle_name: str
    figures: dict[str, float | None]
    reasons: dict[str, str] = field(default_factory=dict)
    results: dict[str, Result] = field(default_factory=dict)
    info: dict[str, Any] = field(default_factory=dict)

    def to_frame(self) -> pd.DataFrame:
        rows = [
            {"figure": k, "label": FIGURE_LABELS.get(k, k), "unit": figure_unit(k), "value": v,
             "note": self.reasons.get(k, "")}
            for k, v in self.figures.items()
        ]
        return pd.DataFrame(rows)

    def to_json_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"vehicle": self.vehicle_name}
        out.update({k: (None if v is None else float(v)) for k, v in self.figures.items()})
        out["reasons"] = dict(self.reasons)
        out["info"] = {k: v for k, v in self.info.items() if isinstance(v, str | int | float | dict | list)}
        return out


def as_compiled(vehicle: Vehicle | CompiledVehicle | str) -> CompiledVehicle:
    if isinstance(vehicle, CompiledVehicle):
        return vehicle
    return compile_vehicle(load_vehicle(vehicle))


def static_figures(cv: CompiledVehicle) -> dict[str, float]:
    b = cv.vehicle.body
    return {
        "curb_mass_kg": b.curb_mass_kg,
        "test_mass_kg": b.curb_mass_kg + b.driver_mass_kg + b.payload_kg,
        "usable_energy_kwh": cv.usable_energy_wh / 1000.0,
        "nominal_energy_kwh": cv.nominal_energy_wh / 1000.0,
        "pack_mass_kg": cv.pack_mass_kg,
    }


def run_status(vehicle: Vehicle | CompiledVehicle | str, tests: list[str] | None = None,
               settings: dict[str, Any] | None = None,
               on_progress: Callable[[int, int, str], None] | None = None) -> Status:
    """Run the chosen procedures (default: all) and merge their figures.

    ``on_progress(done, total, name)`` is called before each procedure and once at the end
    (``done == total``), for progress bars.
    """
    cv = as_compiled(vehicle)
    names = list(PROCEDURES) if tests is None else list(tests)
    unknown = [n for n in names if n not in PROCEDURES]
    if unknown:
        import difflib

        hints = [f"'{u}'" + (f" (did you mean '{c[0]}'?)" if (c := difflib.get_close_matches(u, PROCEDURES, 1)) else "")
                 for u in unknown]
        raise InputError(f"unknown test(s) {', '.join(hints)}; available: {', '.join(PROCEDURES)}")
    settings = settings or {}
    figures: dict[str, float | None] = static_figures(cv)
    reasons: dict[str, str] = {}
    results: dict[str, Result] = {}
    info: dict[str, Any] = {}
    for i, n in enumerate(names):
        if on_progress is not None:
            on_progress(i, len(names), n)
        mod = PROCEDURES[n]
        res = mod.run(cv, settings=settings.get(n, mod.Settings()))
        results[n] = res
        figures.update(res.figures)
        reasons.update(res.reasons)
        for k, v in res.info.items():
            if isinstance(v, str | int | float | dict):
                info[f"{n}.{k}"] = v
    figures["energy_audit_max_rel_error"] = max((r.max_audit_error for r in results.values()), default=0.0)
    if on_progress is not None:
        on_progress(len(names), len(names), "done")
    return Status(cv.name, figures, reasons, results, info)
