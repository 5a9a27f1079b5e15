"""Read and write vehicle definition files (YAML or TOML) with clear errors.

File level only: ``read_mapping`` (YAML/TOML), ``resolve_map_files`` (maps given as CSV
files beside the vehicle file), ``parse_vehicle`` (validation), ``load_vehicle_file``,
the shipped examples, ``with_overrides`` and ``dump_vehicle``. This module sits just
above the schema and imports only the schema, the components and the errors; the one
loader that dispatches any reference (a file, an example name, an architecture code, a
vehicle definition folder) is ``bevtarget.loader.load_vehicle``. A user mistake raises
``InputError`` whose message lists one line per problem: file, field, what is wrong,
the allowed range or type, and for unknown keys the closest valid key.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ValidationError

from bevtarget import safe_files
from bevtarget.components.map_types import Map1D, Map2D
from bevtarget.errors import InputError, format_validation_error
from bevtarget.vehicle.schema import Vehicle

EXAMPLES_PACKAGE = "bevtarget.examples"


def example_names() -> list[str]:
    """Names of the shipped example vehicles (``sedan``, ...)."""
    root = resources.files(EXAMPLES_PACKAGE)
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".yaml"))


def example_path(name: str) -> Path:
    """The YAML file of a shipped example."""
    return Path(str(resources.files(EXAMPLES_PACKAGE).joinpath(f"{name}.yaml")))


def _model_of(annotation: Any) -> list[type]:
    return [c for c in getattr(annotation, "__args__", (annotation,)) if isinstance(c, type)]


def read_map_csv(path: Path, kind: type, where: str) -> dict[str, Any]:
    """A map from a CSV file beside the vehicle file.

    Map1D: two columns, header ``x_name,y_name``. Map2D: long format, three columns
    ``x_name,y_name,z_name``, one row per grid point (any order; the grid must be complete).
    """
    import csv

    text = safe_files.read_text(path, max_bytes=safe_files.MAX_CSV_BYTES, what=f"CSV map file ({where})")
    try:
        rows = list(csv.reader(text.splitlines()))
    except csv.Error as exc:
        raise InputError([f"{path}: not a valid CSV file ({exc})"]) from None
    rows = [r for r in rows if r and any(c.strip() for c in r)]
    want = 2 if kind is Map1D else 3
    if not rows or len(rows[0]) != want:
        raise InputError([f"{path}: expected a header with {want} column names (unit-suffixed), e.g. "
                          + ("soc,ocv_v" if want == 2 else "speed_rpm,torque_nm,loss_w")])
    header = [h.strip() for h in rows[0]]
    vals = []
    for i, r in enumerate(rows[1:], start=2):
        if len(r) != want:
            raise InputError([f"{path}, line {i}: expected {want} values, got {len(r)}"
                              + (" (a comma inside a number? write 1200, not 1,200)" if len(r) > want else "")])
        for j, c in enumerate(r, 1):
            problem = safe_files.number_problem(c)
            if problem:
                raise InputError([f"{path}, line {i}: every value must be a number (column {j}: {problem})"])
        vals.append([float(c) for c in r])
    if kind is Map1D:
        return {"x_name": header[0], "y_name": header[1], "x": [v[0] for v in vals], "y": [v[1] for v in vals]}
    xs = sorted({v[0] for v in vals})
    ys = sorted({v[1] for v in vals})
    grid = {(v[0], v[1]): v[2] for v in vals}
    if len(grid) != len(vals):
        raise InputError([f"{path}: {len(vals) - len(grid)} grid point(s) are given twice; give each point once"])
    if len(grid) != len(xs) * len(ys):
        raise InputError([f"{path}: the grid is incomplete: {len(grid)} points for {len(xs)} x {len(ys)} axis values"])
    return {"x_name": header[0], "y_name": header[1], "z_name": header[2], "x": xs, "y": ys,
            "z": [[grid[(x, y)] for y in ys] for x in xs]}


def resolve_map_files(data: Any, model: type[BaseModel], base_dir: Path, path: str = "") -> Any:
    """Replace map fields given as ``"file.csv"`` by the map read from that file (relative to the vehicle file)."""
    if not isinstance(data, dict):
        return data
    out = dict(data)
    for name, f in model.model_fields.items():
        if name not in out:
            continue
        kinds = _model_of(f.annotation)
        val = out[name]
        where = f"{path}{name}"
        map_kinds = [k for k in kinds if k in (Map1D, Map2D)]
        if map_kinds and isinstance(val, str):
            p = safe_files.confined_path(base_dir, val, where, "map file")
            if p.suffix.lower() != ".csv":
                raise InputError([f"{where}: a map file must be a .csv (got '{val}')"])
            out[name] = read_map_csv(p, map_kinds[0], where)
            continue
        sub = [k for k in kinds if issubclass(k, BaseModel) and k not in (Map1D, Map2D)]
        if sub and isinstance(val, dict):
            out[name] = resolve_map_files(val, sub[0], base_dir, where + ".")
    return out


def parse_vehicle(data: Any, source: str) -> Vehicle:
    """Validate a mapping as a ``Vehicle``; ``InputError`` with one line per problem, naming ``source``."""
    if not isinstance(data, dict):
        raise InputError([f"{source}: the file must hold a mapping of fields (got {type(data).__name__})"])
    try:
        return Vehicle.model_validate(data)
    except ValidationError as err:
        raise InputError(format_validation_error(err, source, Vehicle)) from None


def load_vehicle_file(path: Path) -> Vehicle:
    """A vehicle from a ``.yaml``/``.yml``/``.toml`` file (maps may be CSV files beside it)."""
    return parse_vehicle(resolve_map_files(read_mapping(path), Vehicle, path.parent), str(path))


def load_example(name: str) -> Vehicle:
    """A shipped example vehicle by name (see ``example_names``)."""
    ep = example_path(name)
    return parse_vehicle(read_mapping(ep), f"example '{name}' ({ep.name})")


def read_mapping(path: Path) -> Any:
    """The data of a vehicle file (size, UTF-8, duplicate-key, depth and alias limits: ``bevtarget.safe_files``)."""
    if path.suffix.lower() not in (".yaml", ".yml", ".toml"):
        raise InputError([f"{path}: unsupported file type '{path.suffix.lower()}' (use .yaml, .yml or .toml)"])
    return safe_files.read_mapping_file(path)


def dump_vehicle(vehicle: Vehicle, path: Path) -> None:
    """Write a vehicle as YAML; ``load_vehicle_file`` (and ``bevtarget.loader.load_vehicle``) read it back identically."""
    data = vehicle.model_dump(mode="json", exclude_none=True)
    path.write_text(yaml.safe_dump(data, sort_keys=False, allow_unicode=True), encoding="utf-8")


def with_overrides(vehicle: Vehicle, overrides: dict[str, Any]) -> Vehicle:
    """A copy of ``vehicle`` with dotted-path overrides; the same as ``vehicle.with_overrides(overrides)``.

    See ``bevtarget.vehicle.schema.Vehicle.with_overrides``.
    """
    return vehicle.with_overrides(overrides)
