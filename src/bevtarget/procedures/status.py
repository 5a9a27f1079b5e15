"""The status: every procedure (or a chosen subset) of one vehicle, as one table.

Procedures are registered explicitly in ``PROCEDURES`` (name -> module with ``run`` and
``Settings``). ``run_status`` takes a Vehicle, a CompiledVehicle or any reference
``load_vehicle`` understands.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field
from types import ModuleType
from typing import Any

import pandas as pd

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
from bevtarget.procedures.gate import gate, invalid_reasons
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

# every figure with its display label and unit (for tables, workbooks and the app)
FIGURE_LABELS: dict[str, str] = {
    "curb_mass_kg": "Curb mass [kg]",
    "test_mass_kg": "Test mass (curb + driver + payload) [kg]",
    "usable_energy_kwh": "Usable battery energy (UBE) [kWh]",
    "nominal_energy_kwh": "Nominal battery energy [kWh]",
    "pack_mass_kg": "Battery pack mass [kg]",
    "wltc_consumption_battery_wh_per_km": "WLTC consumption at the battery [Wh/km]",
    "wltc_consumption_grid_wh_per_km": "WLTC consumption from the grid [Wh/km]",
    "wltc_range_km": "WLTC (EU) range [km]",
    "wltc_powertrain_efficiency": "WLTC powertrain efficiency [-]",
    "wltc_front_torque_share": "WLTC front share of traction torque [-]",
    "wltc_max_speed_error_kmh": "WLTC largest speed-trace error [km/h]",
    "wltc_distance_km": "WLTC distance driven [km]",
    "wltc_regen_recovered_wh_per_km": "WLTC wheel energy recovered by regen [Wh/km]",
    "wltc_low_consumption_wh_per_km": "WLTC Low phase consumption [Wh/km]",
    "wltc_medium_consumption_wh_per_km": "WLTC Medium phase consumption [Wh/km]",
    "wltc_high_consumption_wh_per_km": "WLTC High phase consumption [Wh/km]",
    "wltc_extra_high_consumption_wh_per_km": "WLTC Extra High phase consumption [Wh/km]",
    "cs150_consumption_wh_per_km": "Consumption at 150 km/h [Wh/km]",
    "cs150_range_km": "Range at 150 km/h [km]",
    "rollout_1ft_s": "One-foot rollout [s]",
    "t_0_60mph_s": "0-60 mph [s]",
    "t_0_60mph_excl_rollout_s": "0-60 mph excl. 1-ft rollout [s]",
    "t_0_100kmh_s": "0-100 km/h [s]",
    "t_0_100kmh_excl_rollout_s": "0-100 km/h excl. 1-ft rollout [s]",
    "t_0_200kmh_s": "0-200 km/h [s]",
    "t_0_200kmh_excl_rollout_s": "0-200 km/h excl. 1-ft rollout [s]",
    "t_0_300kmh_s": "0-300 km/h [s]",
    "t_0_300kmh_excl_rollout_s": "0-300 km/h excl. 1-ft rollout [s]",
    "quarter_mile_s": "Quarter mile [s]",
    "quarter_mile_excl_rollout_s": "Quarter mile excl. 1-ft rollout [s]",
    "quarter_mile_exit_speed_kmh": "Quarter mile exit speed [km/h]",
    "max_acceleration_mps2": "Peak acceleration [m/s²]",
    "t_80_120kmh_s": "80-120 km/h [s]",
    "t_100_140kmh_s": "100-140 km/h [s]",
    "t_100_200kmh_s": "100-200 km/h [s]",
    "t_40_70kmh_s": "40-70 km/h [s]",
    "t_60_130kmh_s": "60-130 km/h [s]",
    "t_80_150kmh_s": "80-150 km/h [s]",
    "t_100_230kmh_s": "100-230 km/h [s]",
    "top_speed_kmh": "Top speed [km/h]",
    "max_launch_grade_pct": "Steepest start grade [%]",
    "max_hold_grade_pct": "Steepest grade held without derating [%]",
    "charge_ac_5_85_min": "AC charge 5-85 % [min]",
    "charge_ac_grid_energy_kwh": "AC charge 5-85 % energy from the grid [kWh]",
    "charge_ac_loss_kwh": "AC charge 5-85 % losses [kWh]",
    "charge_dc_5_85_min": "DC charge 5-85 % [min]",
    "charge_dc_grid_energy_kwh": "DC charge 5-85 % energy from the station [kWh]",
    "charge_dc_loss_kwh": "DC charge 5-85 % losses [kWh]",
    "charge_dc_peak_power_kw": "DC charge peak power at the battery [kW]",
    "charge_dc_mean_power_kw": "DC charge mean power at the battery [kW]",
    "peak_battery_power_3s_kw": "Max battery power, 3 s, 35 °C [kW]",
    "peak_battery_current_3s_a": "Max battery current, 3 s, 35 °C [A]",
    "min_pack_voltage_v": "Min pack voltage during high-power discharge [V]",
    "peak_mech_power_3s_kw": "Max mechanical power, 3 s, 35 °C [kW]",
    "energy_audit_max_rel_error": "Energy audit, largest relative error [-]",
}


def figure_unit(key: str) -> str:
    lab = FIGURE_LABELS.get(key, "")
    return lab[lab.rfind("[") + 1 : -1] if "[" in lab else ""


@dataclass(frozen=True)
class Status:
    vehicle_name: str
    figures: dict[str, float | None]
    reasons: dict[str, str] = field(default_factory=dict)
    results: dict[str, Result] = field(default_factory=dict)
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def invalid_reasons(self) -> dict[str, str]:
        """Figure -> reason, for every figure the result gate withheld (``procedures.gate``)."""
        return invalid_reasons(self.reasons)

    @property
    def valid(self) -> bool:
        """True when no figure was withheld for validity (a target not reached is not invalid)."""
        return not self.invalid_reasons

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
        out["valid"] = self.valid
        out["invalid_reasons"] = self.invalid_reasons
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
    (``done == total``), for progress bars. Every Result passes the result gate
    (``procedures.gate.gate``) before its figures are merged, and the merged figures once
    more: a figure of a run that is not valid, or outside its physical range, is None with
    a reason starting "not valid: " (``Status.invalid_reasons``).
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
        f, r = gate(res.figures, res.reasons, traces=res.traces, audits=res.audits)
        res = dataclasses.replace(res, figures=f, reasons=r)
        results[n] = res
        figures.update(res.figures)
        reasons.update(res.reasons)
        for k, v in res.info.items():
            if isinstance(v, str | int | float | dict):
                info[f"{n}.{k}"] = v
    figures["energy_audit_max_rel_error"] = max((r.max_audit_error for r in results.values()), default=0.0)
    figures, reasons = gate(figures, reasons)  # bounds and relations across procedures
    if on_progress is not None:
        on_progress(len(names), len(names), "done")
    return Status(cv.name, figures, reasons, results, info)
