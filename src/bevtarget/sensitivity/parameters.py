"""The design parameters of sensitivity analysis and optimization (spec 3.4).

Each design parameter is a :class:`Parameter` record: a name, a display label with its
unit, the ``Vehicle`` fields it scales, the default relative variations of the
univariate analysis (from the issue / spec 3.4), the relative range used by global
sensitivity and optimization, and its coupled effects.

A change is always **relative**: ``0.03`` means +3 % on every field the parameter
maps onto (``with_overrides`` on the ``Vehicle``, then a normal compile). This is the
single path of truth for every parameter: no parameter writes into the compiled
vector directly (``docs/SENSITIVITY.md`` explains why: the override and compile cost
below 1 ms against 8-60 ms for the procedures, so a second, faster path would buy
nothing and could disagree with the first).

Coupled effects (``coupled=True``, the default):

* ``cells_series`` and ``cells_parallel`` change the number of cells, so the pack mass
  ``n_cells x cell mass x (1 + overhead)`` and the curb mass change by the same
  amount. With ``coupled=False`` the curb mass is held (the thesis's Table 24 matrix
  neglected this effect, spec 3.4).
* ``cell_capacity_ah`` scales the cell capacity at equal cell mass (a denser cell);
  to add energy *with* its mass use ``cells_parallel``.
* ``gear_ratio_front``/``gear_ratio_rear`` change the equivalent (rotating) mass through
  the rotor inertia x ratio²: this is physics of the compile, always on.

Integer parameters (cells) are rounded to the nearest whole cell; the change actually
applied is reported (:func:`apply_changes` returns it) and used in every table.
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from bevtarget import units
from bevtarget.components.battery import pack_mass_kg as _pack_mass_kg
from bevtarget.errors import InputError
from bevtarget.vehicle.load import with_overrides
from bevtarget.vehicle.schema import Vehicle


@dataclass(frozen=True)
class Parameter:
    """One design parameter.

    Attributes
    ----------
    name : str
        Key used everywhere (API, CLI, tables), e.g. ``drag_coefficient``.
    label : str
        Display label with unit, e.g. ``"Drag coefficient Cx [-]"``.
    fields : tuple of str
        Dotted ``Vehicle`` paths scaled together by ``1 + change``; a path under an
        absent drive unit is skipped (the parameter must still touch one field).
    variations_pct : tuple of float
        Default univariate variations [%].
    range_pct : (float, float)
        Default relative range [%] for global sensitivity, inverse solve and optimization.
    integer : bool
        The fields are integers (cells): the new value is rounded.
    couples_mass : bool
        With ``coupled=True`` the change of pack mass is added to the curb mass.
    total : bool
        The parameter's value is the sum of its fields, not the first one (``aux_load_w`` =
        12 V + HV loads, the database column of that name); all are scaled together.
    aliases : tuple of str
        Other names accepted on input (short forms used in the thesis).
    description : str
        What the change means physically.
    source : str
        Where the default variations come from.
    """

    name: str
    label: str
    fields: tuple[str, ...]
    variations_pct: tuple[float, ...]
    range_pct: tuple[float, float]
    integer: bool = False
    couples_mass: bool = False
    total: bool = False
    aliases: tuple[str, ...] = ()
    description: str = ""
    source: str = ""

    @property
    def unit(self) -> str:
        return units.unit_of_label(self.label)


_ISSUE = "bevtarget issue 'sensitivity' (defaults of the univariate analysis)"
_EST = "engineering estimate: range of a design iteration, keeps every value inside the schema bounds"

PARAMETERS: dict[str, Parameter] = {
    p.name: p
    for p in (
        Parameter("frontal_area_m2", units.label("frontal_area_m2"), ("body.frontal_area_m2",), (-5, -3, -2, 2, 3, 5), (-5, 5),
                  aliases=("s", "area", "frontal_area", "front_surface"), source=_ISSUE),
        Parameter("drag_coefficient", units.label("drag_coefficient"), ("body.drag_coefficient",), (-5, -3, -2, 2, 3, 5),
                  (-5, 5), aliases=("cx", "cd"), source=_ISSUE),
        Parameter("curb_mass_kg", units.label("curb_mass_kg"), ("body.curb_mass_kg",), (-5, -3, -2, 2, 3, 5), (-5, 5),
                  aliases=("mass", "vehicle_mass", "curb_mass"), source=_ISSUE),
        Parameter("rolling_resistance_kg_per_t", units.label("rolling_resistance_kg_per_t"),
                  ("front.tire.rolling_resistance_kg_per_t", "rear.tire.rolling_resistance_kg_per_t"),
                  (-10, -7, -3, 3, 7, 10), (-10, 10), aliases=("rolling", "rolling_resistance", "rr", "f0"),
                  source=_ISSUE),
        Parameter("front_torque_share", units.label("front_torque_share"), ("control.front_torque_share",),
                  (-10, -7, -3, 3, 7, 10), (-10, 10), aliases=("torque_distribution", "torque_split", "split"),
                  description="share of the wheel-force demand sent to the front axle (fixed split, AWD only)",
                  source=_ISSUE),
        Parameter("gear_ratio_front", units.label("gear_ratio_front"), ("front.drive.transmission.ratio",),
                  (-5, -2.5, 2.5, 5, 7.5, 10), (-5, 10), aliases=("gear_front", "front_gear"), source=_ISSUE),
        Parameter("gear_ratio_rear", units.label("gear_ratio_rear"), ("rear.drive.transmission.ratio",),
                  (-5, -2.5, 2.5, 5, 7.5, 10), (-5, 10), aliases=("gear_rear", "rear_gear"), source=_ISSUE),
        Parameter("cells_series", units.label("cells_series"), ("battery.pack.cells_series",), (-2, -1, 1, 2), (-2, 2),
                  integer=True, couples_mass=True, aliases=("series", "n_series"),
                  description="more cells in series: higher voltage and energy, heavier pack", source=_ISSUE),
        Parameter("cells_parallel", units.label("cells_parallel"), ("battery.pack.cells_parallel",),
                  (-15, -10, -5, 5, 10, 15), (-15, 15), integer=True, couples_mass=True,
                  aliases=("parallel", "n_parallel"),
                  description="more cells in parallel: more capacity and current, heavier pack", source=_ISSUE),
        Parameter("friction_coefficient", units.label("friction_coefficient"),
                  ("front.tire.friction_coefficient", "rear.tire.friction_coefficient"), (-5, -3, -2, 2, 3, 5),
                  (-5, 5), aliases=("mu", "friction", "tire_friction"), source=_EST),
        Parameter("inverter_efficiency", units.label("inverter_efficiency"),
                  ("front.drive.inverter.peak_efficiency", "rear.drive.inverter.peak_efficiency"),
                  (-1.5, -1, -0.5, 0.5, 1, 1.5), (-1.5, 1.5), aliases=("inverter", "eta_inverter"),
                  description="rated-point efficiency the loss map is generated from (an explicit efficiency_map "
                              "is scaled instead, capped at 0.998)", source=_EST),
        Parameter("cell_capacity_ah", units.label("cell_capacity_ah"), ("battery.cell.capacity_ah",), (-5, -3, -2, 2, 3, 5),
                  (-5, 5), aliases=("capacity", "battery_capacity"),
                  description="cell capacity at equal cell mass (denser cell); pack energy follows", source=_EST),
        Parameter("aux_load_w", units.label("aux_load_w"), ("auxiliaries.lv_load_w", "auxiliaries.hv_load_w"),
                  (-30, -20, -10, 10, 20, 30), (-30, 30), total=True,
                  aliases=("aux", "auxiliary", "auxiliary_load", "aux_consumption"),
                  description="12 V and HV auxiliary loads scaled together (aux_load_w = lv + hv, as the "
                              "database column and the targets)", source=_EST),
    )
}

DEFAULT_PARAMETERS: tuple[str, ...] = tuple(PARAMETERS)
#: The ten parameters of the thesis's optimization example (spec Table 26), used by the Sobol benchmark.
THESIS_TABLE26_PARAMETERS: tuple[str, ...] = (
    "drag_coefficient", "frontal_area_m2", "curb_mass_kg", "friction_coefficient", "rolling_resistance_kg_per_t",
    "front_torque_share", "gear_ratio_front", "gear_ratio_rear", "cells_series", "cells_parallel",
)

_ALIASES: dict[str, str] = {}
for _p in PARAMETERS.values():
    _ALIASES[_p.name] = _p.name
    for _a in _p.aliases:
        _ALIASES[_a] = _p.name


def get_parameter(name: str) -> Parameter:
    """The parameter for ``name`` or one of its aliases (case-insensitive); InputError otherwise."""
    key = name.strip().lower().replace("-", "_").replace(" ", "_")
    if key in _ALIASES:
        return PARAMETERS[_ALIASES[key]]
    close = difflib.get_close_matches(key, list(_ALIASES), n=1, cutoff=0.5)
    hint = f"; did you mean '{_ALIASES[close[0]]}'?" if close else ""
    raise InputError([f"unknown design parameter '{name}'{hint}; available: {', '.join(PARAMETERS)}"])


def resolve_parameters(names: Any | None) -> list[Parameter]:
    """Parameters for a list of names (None: every registered parameter), duplicates removed."""
    if names is None:
        return list(PARAMETERS.values())
    if isinstance(names, str):
        names = [n for n in names.split(",") if n.strip()]
    out: list[Parameter] = []
    for n in names:
        p = n if isinstance(n, Parameter) else get_parameter(str(n))
        if p.name not in {q.name for q in out}:
            out.append(p)
    return out


def get_field(vehicle: Vehicle, path: str) -> Any:
    """Value at a dotted path, or ``None`` when a section on the way is absent (no drive unit)."""
    cur: Any = vehicle
    for part in path.split("."):
        if cur is None:
            return None
        cur = getattr(cur, part)
    return cur


def present_fields(p: Parameter, vehicle: Vehicle) -> list[str]:
    return [f for f in p.fields if get_field(vehicle, f) is not None]


def not_applicable(p: Parameter, vehicle: Vehicle) -> str | None:
    """Why ``p`` has no meaning on ``vehicle`` (None when it applies)."""
    fields = present_fields(p, vehicle)
    if not fields:
        return f"{p.name} does not apply to '{vehicle.name}': it has no {p.fields[0].split('.')[0]} drive unit"
    if p.name == "front_torque_share":
        if vehicle.front.drive is None or vehicle.rear.drive is None:
            return f"{p.name} does not apply to '{vehicle.name}': only one axle is driven"
        if vehicle.control.torque_split != "fixed":
            return (f"{p.name} does not apply to '{vehicle.name}': control.torque_split is "
                    f"'{vehicle.control.torque_split}', the share is only used by the 'fixed' split")
    if all(float(get_field(vehicle, f)) == 0.0 for f in (fields if p.total else fields[:1])):
        return (f"{p.name} does not apply to '{vehicle.name}': {' + '.join(fields) if p.total else fields[0]} "
                "is 0, a relative change has no effect")
    return None


def base_value(p: Parameter, vehicle: Vehicle) -> float:
    """The parameter's value on ``vehicle`` (its first present field, or their sum for a ``total``)."""
    fields = present_fields(p, vehicle)
    if not fields:
        raise InputError([not_applicable(p, vehicle) or p.name])
    if p.total:
        return float(sum(float(get_field(vehicle, f)) for f in fields))
    return float(get_field(vehicle, fields[0]))


@dataclass(frozen=True)
class AppliedChange:
    """Outcome of :func:`apply_changes`.

    ``applied`` holds the relative change actually applied per parameter (fraction,
    0.03 = +3 %), which differs from the request for integer parameters.
    """

    vehicle: Vehicle
    applied: dict[str, float]
    overrides: dict[str, Any]
    coupled: bool
    notes: list[str] = field(default_factory=list)


def _scaled_map(m: Any, factor: float, cap: float) -> dict[str, Any]:
    d = m.model_dump(mode="python")
    d["z"] = [[min(z * factor, cap) for z in row] for row in d["z"]]
    return d


def pack_mass_kg(vehicle: Vehicle, cells_series: int | None = None, cells_parallel: int | None = None) -> float:
    """Pack mass = n_s n_p m_cell (1 + overhead) [kg] (same rule as the compile)."""
    pk, cell = vehicle.battery.pack, vehicle.battery.cell
    ns = pk.cells_series if cells_series is None else cells_series
    n_p = pk.cells_parallel if cells_parallel is None else cells_parallel
    return _pack_mass_kg(ns * n_p, cell.mass_kg, pk.overhead_mass_fraction)


def apply_changes(vehicle: Vehicle, changes: Mapping[str, float], *, coupled: bool = True) -> AppliedChange:
    """A copy of ``vehicle`` with relative parameter changes.

    Parameters
    ----------
    vehicle : Vehicle
        Baseline.
    changes : mapping of str to float
        Parameter name (or alias) -> relative change (fraction: 0.03 = +3 %).
    coupled : bool
        Add the pack-mass change of ``cells_series``/``cells_parallel`` to the curb mass.

    Returns
    -------
    AppliedChange
        The changed vehicle, the changes actually applied (rounded for integer
        parameters), the overrides written, and notes.

    Raises
    ------
    InputError
        Unknown parameter, parameter not applicable to this vehicle, or a new value
        outside the schema's range (the message names the parameter and the field).
    """
    overrides: dict[str, Any] = {}
    applied: dict[str, float] = {}
    notes: list[str] = []
    new_cells: dict[str, int] = {}
    for name, rel in changes.items():
        p = get_parameter(name)
        rel = float(rel)
        if rel == 0.0:
            applied[p.name] = 0.0
            continue
        why = not_applicable(p, vehicle)
        if why:
            raise InputError([why])
        if rel <= -1.0:
            raise InputError([f"{p.name}: a change of {rel * 100:+.1f} % would make the value zero or negative"])
        fields = present_fields(p, vehicle)
        if p.name == "inverter_efficiency":
            for f in fields:
                inv_path = f.rsplit(".", 1)[0]
                inv = get_field(vehicle, inv_path)
                if inv.efficiency_map is not None:
                    overrides[f"{inv_path}.efficiency_map"] = _scaled_map(inv.efficiency_map, 1.0 + rel, 0.998)
                    notes.append(f"{inv_path}.efficiency_map scaled by {1 + rel:.4f} (capped at 0.998)")
                else:
                    overrides[f] = float(get_field(vehicle, f)) * (1.0 + rel)
            applied[p.name] = rel
            continue
        first_base = float(get_field(vehicle, fields[0]))
        for f in fields:
            b = get_field(vehicle, f)
            if p.integer:
                nv = int(round(b * (1.0 + rel)))
                overrides[f] = nv
                new_cells[f.rsplit(".", 1)[1]] = nv
            else:
                overrides[f] = float(b) * (1.0 + rel)
        first_new = float(overrides[fields[0]])
        if p.total:
            applied[p.name] = sum(float(overrides[f]) for f in fields) / base_value(p, vehicle) - 1.0
        else:
            applied[p.name] = first_new / first_base - 1.0
        if p.integer and abs(applied[p.name] - rel) > 1e-12:
            notes.append(f"{p.name}: {rel * 100:+.2f} % requested, {applied[p.name] * 100:+.2f} % applied "
                         f"({int(first_base)} -> {int(first_new)}, whole cells)")
    if new_cells:
        dm = pack_mass_kg(vehicle, new_cells.get("cells_series"), new_cells.get("cells_parallel")) - pack_mass_kg(vehicle)
        if coupled and dm != 0.0:
            m0 = float(overrides.get("body.curb_mass_kg", vehicle.body.curb_mass_kg))
            overrides["body.curb_mass_kg"] = m0 + dm
            notes.append(f"coupled: pack mass {dm:+.1f} kg added to the curb mass")
        elif dm != 0.0:
            notes.append(f"decoupled: pack mass changes by {dm:+.1f} kg, curb mass held")
    if not overrides:
        return AppliedChange(vehicle, applied, overrides, coupled, notes)
    try:
        nv = with_overrides(vehicle, overrides)
    except InputError as exc:
        txt = ", ".join(f"{k} {v * 100:+.2f} %" for k, v in applied.items() if v)
        raise InputError([f"parameter change ({txt}) on '{vehicle.name}' gives an invalid vehicle:"]
                         + exc.problems) from None
    return AppliedChange(nv, applied, overrides, coupled, notes)


def describe_parameters(vehicle: Vehicle | None = None) -> list[dict[str, Any]]:
    """One row per parameter (for ``bevtarget sensitivity params`` and the docs)."""
    rows = []
    for p in PARAMETERS.values():
        row: dict[str, Any] = {
            "name": p.name, "label": p.label, "fields": list(p.fields), "variations_pct": list(p.variations_pct),
            "range_pct": list(p.range_pct), "integer": p.integer, "couples_mass": p.couples_mass,
            "aliases": list(p.aliases), "description": p.description, "source": p.source,
        }
        if vehicle is not None:
            why = not_applicable(p, vehicle)
            row["value"] = None if why else base_value(p, vehicle)
            row["not_applicable"] = why
        rows.append(row)
    return rows
