"""Read and write vehicle definition files (YAML or TOML) with clear errors.

``load_vehicle`` accepts a path to a ``.yaml``/``.yml``/``.toml`` file, the name of a
shipped example (``sedan``), and, through registered resolvers, other references
(an architecture code, a vehicle definition folder). A user mistake raises
``InputError`` whose message lists one line per problem: file, field, what is wrong,
the allowed range or type, and for unknown keys the closest valid key.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable
from importlib import resources
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ValidationError

from bevtarget import safe_files
from bevtarget.components.map_types import Map1D, Map2D
from bevtarget.errors import InputError
from bevtarget.vehicle.schema import Vehicle

EXAMPLES_PACKAGE = "bevtarget.examples"

# Resolvers registered by other layers (catalog codes, Excel folders); each returns a
# Vehicle or None when the reference is not theirs. Explicit registration, no magic.
_RESOLVERS: list[Callable[[str], Vehicle | None]] = []


def register_resolver(fn: Callable[[str], Vehicle | None]) -> None:
    if fn not in _RESOLVERS:
        _RESOLVERS.append(fn)


def example_names() -> list[str]:
    root = resources.files(EXAMPLES_PACKAGE)
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".yaml"))


def example_path(name: str) -> Path:
    return Path(str(resources.files(EXAMPLES_PACKAGE).joinpath(f"{name}.yaml")))


def _field_model(model: type[BaseModel], loc: tuple[Any, ...]) -> type[BaseModel] | None:
    """The pydantic model that owns the last element of ``loc``."""
    cur: Any = model
    for part in loc[:-1]:
        if isinstance(part, int):
            continue
        if not (isinstance(cur, type) and issubclass(cur, BaseModel)) or part not in cur.model_fields:
            return None
        ann = cur.model_fields[part].annotation
        nxt = None
        for cand in getattr(ann, "__args__", (ann,)):
            if isinstance(cand, type) and issubclass(cand, BaseModel):
                nxt = cand
        cur = nxt
    return cur if isinstance(cur, type) and issubclass(cur, BaseModel) else None


def _range_text(model: type[BaseModel] | None, name: str) -> str:
    if model is None or name not in model.model_fields:
        return ""
    f = model.model_fields[name]
    parts = []
    for m in f.metadata:
        for attr, sym in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")):
            v = getattr(m, attr, None)
            if v is not None:
                parts.append(f"{sym} {v}")
    ann = getattr(f.annotation, "__name__", str(f.annotation))
    txt = f"type {ann}"
    if parts:
        txt += ", allowed " + " and ".join(parts)
    if f.description:
        txt += f" ({f.description})"
    return txt


def format_validation_error(err: ValidationError, source: str, model: type[BaseModel] = Vehicle) -> list[str]:
    lines = []
    for e in err.errors():
        loc = tuple(e["loc"])
        path = ".".join(str(p) for p in loc) or "(top level)"
        owner = _field_model(model, loc) if loc else model
        name = str(loc[-1]) if loc else ""
        if e["type"] == "extra_forbidden":
            valid = list(owner.model_fields) if owner else []
            close = difflib.get_close_matches(name, valid, n=1, cutoff=0.5)
            hint = f"; did you mean '{close[0]}'?" if close else (f"; valid keys: {', '.join(valid)}" if valid else "")
            lines.append(f"{source}: {path}: unknown key{hint}")
        elif e["type"] == "missing":
            lines.append(f"{source}: {path}: required field is missing ({_range_text(owner, name)})")
        else:
            got = e.get("input")
            got_txt = f" (got {got!r})" if not isinstance(got, dict | list) else ""
            rng = _range_text(owner, name)
            lines.append(f"{source}: {path}: {e['msg']}{got_txt}" + (f"; {rng}" if rng else ""))
    return lines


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
    if not isinstance(data, dict):
        raise InputError([f"{source}: the file must hold a mapping of fields (got {type(data).__name__})"])
    try:
        return Vehicle.model_validate(data)
    except ValidationError as err:
        raise InputError(format_validation_error(err, source)) from None


def read_mapping(path: Path) -> Any:
    """The data of a vehicle file (size, UTF-8, duplicate-key, depth and alias limits: ``bevtarget.safe_files``)."""
    if path.suffix.lower() not in (".yaml", ".yml", ".toml"):
        raise InputError([f"{path}: unsupported file type '{path.suffix.lower()}' (use .yaml, .yml or .toml)"])
    return safe_files.read_mapping_file(path)


def load_vehicle(ref: str | Path | Vehicle) -> Vehicle:
    """Load a vehicle from a file, an example name, or a registered reference."""
    if isinstance(ref, Vehicle):
        return ref
    s = str(ref)
    p = Path(s)
    if p.is_file():
        return parse_vehicle(resolve_map_files(read_mapping(p), Vehicle, p.parent), str(p))
    if p.is_dir():  # a vehicle definition folder (one Excel workbook per component)
        from bevtarget.io.vehicle_folder import load_vehicle_folder

        return load_vehicle_folder(p)
    if s in example_names():
        ep = example_path(s)
        return parse_vehicle(read_mapping(ep), f"example '{s}' ({ep.name})")
    import bevtarget.architecture  # noqa: F401  (registers the architecture-code resolver)

    for fn in _RESOLVERS:
        v = fn(s)
        if v is not None:
            return v
    hint = difflib.get_close_matches(s, example_names(), n=1)
    raise InputError(
        [
            f"'{s}' is not a vehicle file, a shipped example ({', '.join(example_names())})"
            + ", an architecture code or a vehicle definition folder"
            + (f"; did you mean '{hint[0]}'?" if hint else "")
        ]
    )


def dump_vehicle(vehicle: Vehicle, path: Path) -> None:
    """Write a vehicle as YAML; ``load_vehicle`` reads it back identically."""
    data = vehicle.model_dump(mode="json", exclude_none=True)
    path.write_text(yaml.safe_dump(data, sort_keys=False, allow_unicode=True), encoding="utf-8")


def with_overrides(vehicle: Vehicle, overrides: dict[str, Any]) -> Vehicle:
    """A copy of ``vehicle`` with dotted-path overrides, e.g. ``{"body.drag_coefficient": 0.25}``."""
    data = vehicle.model_dump(mode="python")
    for key, value in overrides.items():
        cur = data
        parts = key.split(".")
        for part in parts[:-1]:
            if not isinstance(cur, dict) or part not in cur or cur[part] is None:
                raise InputError([f"override '{key}': '{part}' does not exist on this vehicle"])
            cur = cur[part]
        if not isinstance(cur, dict) or parts[-1] not in cur:
            valid = list(cur) if isinstance(cur, dict) else []
            close = difflib.get_close_matches(parts[-1], valid, n=1)
            raise InputError(
                [f"override '{key}': unknown field '{parts[-1]}'" + (f"; did you mean '{close[0]}'?" if close else "")]
            )
        cur[parts[-1]] = value
    return parse_vehicle(data, f"{vehicle.name} with overrides")
