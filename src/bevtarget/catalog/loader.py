"""Load the component catalog: validate every file, check provenance, hash the content.

``load_catalog()`` reads the shipped catalog (``catalog/data``); ``load_catalog(root)``
reads another folder of the same layout, and ``extra=[folder, ...]`` adds entries on
top (a user's own motor or cell; an entry with the same file name replaces the
shipped one). Every problem is reported at once as an ``InputError`` with one line
per problem naming the file and the field.
"""

from __future__ import annotations

import difflib
import functools
import hashlib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ValidationError

from bevtarget import safe_files
from bevtarget.catalog.schema import (
    KIND_MODELS,
    KIND_PREFIX,
    AeroEntry,
    BodyEntry,
    CatalogInfo,
    CellEntry,
    InverterEntry,
    MotorEntry,
    PackEntry,
    TransmissionEntry,
    WheelEntry,
)
from bevtarget.components.battery import pack_mass_kg, usable_energy_wh
from bevtarget.errors import InputError, format_validation_error
from bevtarget.vehicle.schema import Battery

# keys that are identity/provenance, not values needing a source
_NO_SOURCE_NEEDED = {"code", "id", "name", "description", "sources"}


def data_root() -> Path:
    """Folder of the shipped catalog data."""
    return Path(str(resources.files("bevtarget.catalog").joinpath("data")))


# ----------------------------------------------------------------- pack view
@dataclass(frozen=True)
class BatteryPack:
    """An HVBS entry resolved with its cell: what the rest of bevtarget uses.

    ``mass_kg`` = cells x cell mass x (1 + overhead_mass_fraction) (the vehicle model's
    pack mass, ``bevtarget.components.battery.pack_mass_kg``); ``nominal_energy_kwh`` = cells x capacity x
    nominal voltage; ``usable_energy_kwh`` = the vehicle model's UBE of the window
    ``soc_min..soc_max``; ``cost_usd`` = nominal energy x (cell + integration $/kWh).
    """

    entry: PackEntry
    cell_entry: CellEntry
    file: str

    @property
    def code(self) -> int:
        return self.entry.code

    @property
    def name(self) -> str:
        return self.entry.name

    @property
    def battery(self) -> Battery:
        return Battery(cell=self.cell_entry.cell, pack=self.entry.pack)

    @property
    def n_cells(self) -> int:
        return self.entry.pack.cells_series * self.entry.pack.cells_parallel

    @property
    def cells_mass_kg(self) -> float:
        return self.n_cells * self.cell_entry.cell.mass_kg

    @property
    def mass_kg(self) -> float:
        return pack_mass_kg(self.n_cells, self.cell_entry.cell.mass_kg, self.entry.pack.overhead_mass_fraction)

    @property
    def nominal_energy_kwh(self) -> float:
        c = self.cell_entry.cell
        return self.n_cells * c.capacity_ah * c.nominal_voltage_v / 1000.0

    @property
    def usable_energy_kwh(self) -> float:
        # the vehicle model's own UBE definition (one implementation, components.battery)
        return usable_energy_wh(self.battery) / 1000.0

    @property
    def nominal_voltage_v(self) -> float:
        return self.entry.pack.cells_series * self.cell_entry.cell.nominal_voltage_v

    @property
    def cost_usd(self) -> float:
        rate = self.cell_entry.cost_usd_per_kwh + self.entry.integration_cost_usd_per_kwh
        return self.nominal_energy_kwh * rate

    @property
    def sources(self) -> dict[str, str]:
        """The pack entry's sources, and the cell entry's under ``cell_entry.``."""
        out = dict(self.entry.sources)
        out.update({f"cell_entry.{k}": v for k, v in self.cell_entry.sources.items()})
        return out


# ----------------------------------------------------------------- catalog
@dataclass(frozen=True)
class Catalog:
    """All entries of a catalog, by code (cells by id). ``files`` maps entry key -> file."""

    version: str
    content_hash: str
    root: str
    cells: dict[str, CellEntry]
    packs: dict[int, BatteryPack]
    bodies: dict[int, BodyEntry]
    aero: dict[int, AeroEntry]
    wheels: dict[int, WheelEntry]
    motors: dict[int, MotorEntry]
    inverters: dict[int, InverterEntry]
    transmissions: dict[int, TransmissionEntry]
    files: dict[str, str] = field(default_factory=dict)
    info: CatalogInfo | None = None

    def kinds(self) -> dict[str, dict[Any, Any]]:
        return {
            "cells": self.cells, "packs": self.packs, "bodies": self.bodies, "aero": self.aero,
            "wheels": self.wheels, "motors": self.motors, "inverters": self.inverters,
            "transmissions": self.transmissions,
        }

    def entry_ids(self) -> list[str]:
        """Every entry's id: its file stem (hvbs1, vhcl2, mtr3, molicel_p42a, ...)."""
        return list(self.files)

    def get(self, entry_id: str) -> tuple[str, Any]:
        """(kind, entry) for an id such as ``hvbs1``, ``mtr2``, ``lg_m50`` or ``packs/1``."""
        key = entry_id.strip().lower().replace(".yaml", "")
        if "/" in key:
            kind, _, rest = key.partition("/")
            if kind in KIND_PREFIX and rest.isascii() and rest.isdigit():
                key = f"{KIND_PREFIX[kind]}{rest}"
            else:
                key = rest
        if key in self.cells:
            return "cells", self.cells[key]
        for kind, prefix in KIND_PREFIX.items():
            if key.startswith(prefix) and key[len(prefix):].isascii() and key[len(prefix):].isdigit():
                table = self.kinds()[kind]
                code = int(key[len(prefix):])
                if code in table:
                    return kind, table[code]
        close = difflib.get_close_matches(key, self.entry_ids(), n=1, cutoff=0.5)
        raise InputError(
            [f"catalog entry '{entry_id}' does not exist"
             + (f"; did you mean '{close[0]}'?" if close else "")
             + f" (entries: {', '.join(self.entry_ids())})"]
        )


def _leaf_paths(data: Any, prefix: str = "") -> Iterable[str]:
    if isinstance(data, dict):
        for k, v in data.items():
            if not prefix and k in _NO_SOURCE_NEEDED:
                continue
            if prefix and k == "name":
                continue  # component display names need no source
            yield from _leaf_paths(v, f"{prefix}.{k}" if prefix else str(k))
    else:
        yield prefix


def _all_paths(data: Any, prefix: str = "") -> Iterable[str]:
    if isinstance(data, dict):
        for k, v in data.items():
            p = f"{prefix}.{k}" if prefix else str(k)
            yield p
            yield from _all_paths(v, p)


def provenance_problems(data: dict[str, Any], fname: str) -> list[str]:
    """Values without a source, and sources that name no field of the file."""
    sources = data.get("sources") or {}
    if not isinstance(sources, dict):
        return [f"{fname}: sources: must be a mapping field path -> source text"]
    problems = []
    paths = {p for p in _all_paths(data) if not p.startswith("sources")}
    for key, text in sources.items():
        if key not in paths:
            close = difflib.get_close_matches(str(key), sorted(paths), n=1, cutoff=0.6)
            problems.append(
                f"{fname}: sources.{key}: names no field of this file"
                + (f"; did you mean '{close[0]}'?" if close else "")
            )
        if not isinstance(text, str) or not text.strip():
            problems.append(f"{fname}: sources.{key}: must be a non-empty text naming the source")
    for leaf in _leaf_paths(data):
        parts = leaf.split(".")
        if not any(".".join(parts[:i]) in sources for i in range(1, len(parts) + 1)):
            problems.append(
                f"{fname}: {leaf}: value has no source; add 'sources: {{{leaf}: \"datasheet ... / "
                "engineering estimate: why\"}'"
            )
    return problems


def _validation_lines(err: ValidationError, fname: str, model: type[BaseModel]) -> list[str]:
    return format_validation_error(err, fname, model)


def _read_yaml_bytes(path: Path) -> tuple[bytes, Any]:
    """(bytes, data) of a catalog YAML file (regular file, size, UTF-8, duplicate keys, depth, aliases)."""
    raw = safe_files.read_bytes(path, max_bytes=safe_files.MAX_TEXT_BYTES, what="catalog YAML file")
    return raw, safe_files.load_yaml(safe_files.decode_text(raw, str(path)), str(path))


def _read_yaml(path: Path) -> Any:
    return _read_yaml_bytes(path)[1]


def _collect_files(roots: Sequence[Path]) -> dict[tuple[str, str], Path]:
    """(kind, stem) -> file; later roots replace earlier ones."""
    files: dict[tuple[str, str], Path] = {}
    for root in roots:
        for kind in KIND_MODELS:
            d = root / kind
            if not d.is_dir():
                continue
            for p in sorted(d.iterdir()):
                if p.suffix.lower() in (".yaml", ".yml"):
                    files[(kind, p.stem.lower())] = p
    return files


def parse_entry(kind: str, data: Any, fname: str, stem: str | None = None) -> Any:
    """Validate one entry's mapping; InputError naming the file and the fields."""
    model = KIND_MODELS[kind]
    if not isinstance(data, dict):
        raise InputError([f"{fname}: the file must hold a mapping of fields (got {type(data).__name__})"])
    try:
        entry = model.model_validate(data)
    except ValidationError as err:
        raise InputError(_validation_lines(err, fname, model) + provenance_problems(data, fname)) from None
    problems = provenance_problems(data, fname)
    if stem is not None:
        if kind == "cells" and entry.id != stem:
            problems.append(f"{fname}: id: '{entry.id}' must equal the file name '{stem}'")
        elif kind in KIND_PREFIX and stem != f"{KIND_PREFIX[kind]}{entry.code}":
            problems.append(
                f"{fname}: code: {entry.code} does not match the file name; "
                f"an entry with code {entry.code} lives in '{KIND_PREFIX[kind]}{entry.code}.yaml'"
            )
    if problems:
        raise InputError(problems)
    return entry


def load_catalog(root: str | Path | None = None, extra: Sequence[str | Path] = ()) -> Catalog:
    """Load and validate a catalog.

    Parameters
    ----------
    root : path, optional
        Catalog folder (``catalog.yaml`` plus ``cells/ packs/ bodies/ aero/ wheels/
        motors/ inverters/ transmissions/``); default the shipped one.
    extra : paths
        Folders of the same layout whose entries are added, replacing shipped
        entries with the same file name.

    Returns
    -------
    Catalog
        ``content_hash`` is the sha256 of every file's relative path and bytes.
    """
    if root is None and not extra:
        return _default_catalog()
    return _load(Path(root) if root is not None else data_root(), tuple(Path(e) for e in extra))


@functools.lru_cache(maxsize=1)
def _default_catalog() -> Catalog:
    return _load(data_root(), ())


def _load(root: Path, extra: tuple[Path, ...]) -> Catalog:
    if not root.is_dir():
        raise InputError([f"{root}: catalog folder does not exist"])
    for e in extra:
        if not e.is_dir():
            raise InputError([f"{e}: catalog folder does not exist"])
    problems: list[str] = []
    info_path = root / "catalog.yaml"
    info = None
    digest = hashlib.sha256()
    if info_path.is_file():
        data, raw = _read_yaml_bytes(info_path)
        digest.update(b"catalog.yaml\0" + data)
        try:
            info = CatalogInfo.model_validate(raw or {})
        except ValidationError as err:
            problems += _validation_lines(err, str(info_path), CatalogInfo)
    else:
        problems.append(f"{info_path}: missing (needs at least 'version: ...')")
    files = _collect_files((root, *extra))
    entries: dict[str, dict[Any, Any]] = {k: {} for k in KIND_MODELS}
    where: dict[str, str] = {}
    for (kind, stem), path in sorted(files.items()):
        try:
            data, raw = _read_yaml_bytes(path)
            digest.update(f"{kind}/{path.name}\0".encode() + data)
            entry = parse_entry(kind, raw, str(path), stem)
        except InputError as exc:
            problems += exc.problems
            continue
        key = entry.id if kind == "cells" else entry.code
        entries[kind][key] = (entry, str(path))
        where[stem] = str(path)
    packs: dict[int, BatteryPack] = {}
    for code, (pe, path) in entries["packs"].items():
        if pe.cell not in entries["cells"]:
            close = difflib.get_close_matches(pe.cell, list(entries["cells"]), n=1)
            problems.append(
                f"{path}: cell: '{pe.cell}' is no cell entry"
                + (f"; did you mean '{close[0]}'?" if close else f" (cells: {', '.join(entries['cells'])})")
            )
            continue
        packs[code] = BatteryPack(pe, entries["cells"][pe.cell][0], path)
    for ie, path in entries["inverters"].values():
        if ie.matched_motor not in entries["motors"]:
            problems.append(f"{path}: matched_motor: MTR code {ie.matched_motor} has no motor entry")
    for code in entries["motors"]:
        if not any(ie.matched_motor == code for ie, _ in entries["inverters"].values()):
            problems.append(
                f"{entries['motors'][code][1]}: motor {code} has no inverter entry with matched_motor: {code} "
                "(INV code 0 means 'the inverter matched to the motor')"
            )
    for kind in ("packs", "bodies", "aero", "wheels", "motors", "transmissions"):
        if not entries[kind]:
            problems.append(f"{root / kind}: no entries (the catalog needs at least one)")
    if problems:
        raise InputError(problems)

    def plain(kind: str) -> dict[Any, Any]:
        return {k: e for k, (e, _) in sorted(entries[kind].items())}

    return Catalog(
        version=info.version if info else "",
        content_hash=digest.hexdigest(),
        root=str(root),
        cells=plain("cells"),
        packs=dict(sorted(packs.items())),
        bodies=plain("bodies"),
        aero=plain("aero"),
        wheels=plain("wheels"),
        motors=plain("motors"),
        inverters=plain("inverters"),
        transmissions=plain("transmissions"),
        files=dict(sorted(where.items(), key=lambda kv: (_kind_order(kv[0]), kv[0]))),
        info=info,
    )


def _kind_order(stem: str) -> int:
    for i, prefix in enumerate(("hvbs", "vhcl", "aero", "whl", "trsm", "mtr", "inv")):
        if stem.startswith(prefix) and stem[len(prefix):].isdigit():
            return i
    return 99


__all__ = [
    "AeroEntry", "BatteryPack", "BodyEntry", "Catalog", "CellEntry", "InverterEntry", "MotorEntry",
    "PackEntry", "TransmissionEntry", "WheelEntry", "data_root", "load_catalog", "parse_entry",
    "provenance_problems",
]
