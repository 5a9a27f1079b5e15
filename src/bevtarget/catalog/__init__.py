"""Component catalog: battery cells and packs, bodies, aero, wheels, motors, inverters,
transmissions — one validated YAML file per entry, each value with its source.

>>> from bevtarget.catalog import load_catalog
>>> cat = load_catalog()
>>> round(cat.packs[1].mass_kg)    # 162s20p of the 4.2 Ah cell, with pack overhead
329

See ``docs/CATALOG.md`` for the entries, their sources and the decisions taken.
"""

from __future__ import annotations

from bevtarget.catalog.loader import (
    BatteryPack,
    Catalog,
    data_root,
    load_catalog,
    parse_entry,
    provenance_problems,
)
from bevtarget.catalog.schema import (
    AeroEntry,
    BodyEntry,
    CellEntry,
    InverterEntry,
    MotorEntry,
    PackEntry,
    TransmissionEntry,
    WheelEntry,
)

__all__ = [
    "AeroEntry",
    "BatteryPack",
    "BodyEntry",
    "Catalog",
    "CellEntry",
    "InverterEntry",
    "MotorEntry",
    "PackEntry",
    "TransmissionEntry",
    "WheelEntry",
    "data_root",
    "load_catalog",
    "parse_entry",
    "provenance_problems",
]
