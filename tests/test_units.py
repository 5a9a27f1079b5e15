"""The one units/labels registry (bevtarget.units): doc table, labels, and no table elsewhere."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from bevtarget import units
from bevtarget.architecture import architecture_parameters
from bevtarget.procedures.status import FIGURE_LABELS
from bevtarget.sim import layout as L

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "bevtarget"


def _doc_table() -> dict[str, str]:
    """The "Unit suffixes" table of docs/MODEL.md: suffix -> label unit."""
    text = (ROOT / "docs" / "MODEL.md").read_text(encoding="utf-8")
    section = text.split("## Unit suffixes", 1)[1].split("\n## ", 1)[0]
    out: dict[str, str] = {}
    for line in section.splitlines():
        m = re.match(r"\|\s*`(_[a-z0-9_]+)`\s*\|[^|]*\|\s*\[([^\]]+)\]\s*\|", line)
        if m:
            out[m.group(1)] = m.group(2)
    return out


def test_doc_table_and_registry_are_the_same():
    doc = _doc_table()
    assert len(doc) >= 29, doc  # the table is parsed, not silently empty
    assert doc == units.SUFFIXES


@pytest.mark.parametrize("suffix", sorted(units.SUFFIXES))
def test_each_suffix_gives_its_unit(suffix):
    expected = _doc_table()[suffix]
    key = f"some_quantity{suffix}"
    assert units.suffix_of(key) == suffix
    assert units.unit(key) == expected
    assert units.label(key) == f"Some quantity [{expected}]"


def test_longest_suffix_wins_and_the_drifted_labels_are_fixed():
    assert units.label("pack_r_th_k_per_w") == "Pack r th [K/W]"
    assert units.label("air_density_kg_per_m3") == "Air density [kg/m³]"
    assert units.unit("wltc_consumption_battery_wh_per_km") == "Wh/km"
    assert units.unit("usable_energy_kwh") == "kWh"
    assert units.label("drag_coefficient") == "Drag coefficient Cx [-]"
    assert units.label("some_ratio") == "Some ratio [-]"
    assert units.unit("battery.pack.soc_min") == "-"  # "_min" there is not minutes
    assert units.label("battery.cell.capacity_ah") == "Capacity [Ah]"


def test_the_three_old_tables_now_agree():
    from bevtarget.cli.catalog_cmd import unit_of as catalog_unit
    from bevtarget.database.export import label_for
    from bevtarget.io.vehicle_folder import unit_of as folder_unit

    for key in ("usable_energy_kwh", "pack_r_th_k_per_w", "air_density_kg_per_m3", "heat_capacity_j_per_k",
                "specific_heat_j_per_kgk", "rotor_inertia_kgm2", "max_speed_rpm", "cost_usd"):
        u = units.unit(key)
        assert u not in ("", "-"), key
        assert catalog_unit(key) == folder_unit(key) == u == units.unit_of_label(label_for(key)), key


def _has_unit(lab: str) -> bool:
    return bool(re.search(r"\[[^\]]+\]$", lab))


def test_every_status_figure_has_a_label_with_a_unit():
    import json

    keys = set(FIGURE_LABELS)
    for golden in sorted((ROOT / "tests" / "golden").glob("*.json")):  # every figure the status gives
        keys |= set(json.loads(golden.read_text(encoding="utf-8"))["figures"])
    assert len(keys) > 50
    assert FIGURE_LABELS is units.FIGURE_LABELS
    for k in keys:
        assert k in units.FIGURE_LABELS, k
        assert _has_unit(units.label(k)), k


def test_every_trace_channel_has_a_label_with_a_unit():
    for name, lab in L.CHANNELS:
        assert lab == units.label(name)
        assert _has_unit(lab), name
        u = units.suffix_of(name)
        if u:
            assert units.unit(name) == units.SUFFIXES[u], name


def test_every_architecture_parameter_has_a_label_with_a_unit():
    params = architecture_parameters("5222211011021")
    assert set(params) == set(units.PARAMETER_LABELS)
    for k in params:
        assert _has_unit(units.label(k)), k
        assert _has_unit(units.label(k, thesis=True)), k


def test_every_design_parameter_is_labelled_by_the_registry():
    from bevtarget.optimize.multiobjective import _label as objective_label
    from bevtarget.sensitivity.parameters import PARAMETERS

    for name, p in PARAMETERS.items():
        assert p.label == units.label(name), name
        assert _has_unit(p.label) and p.unit == units.unit(name), name
    assert objective_label("cost_usd") == units.label("cost_usd") == "Cost of the main components [USD]"


def _schema_leaves() -> list[tuple[str, str]]:
    from bevtarget.components.map_types import Map1D, Map2D
    from bevtarget.schema_info import leaf_kind, model_of
    from bevtarget.vehicle.schema import Vehicle

    out: list[tuple[str, str]] = []

    def walk(model, path):
        for n, f in model.model_fields.items():
            p = f"{path}.{n}" if path else n
            sub = model_of(f.annotation)
            if sub is not None and not issubclass(sub, Map1D | Map2D):
                walk(sub, p)
            elif sub is None:
                out.append((p, leaf_kind(f.annotation)[0]))

    walk(Vehicle, "")
    return out


def test_every_vehicle_schema_field_has_a_label_with_a_unit():
    leaves = _schema_leaves()
    assert len(leaves) > 100
    for path, kind in leaves:
        lab = units.label(path)
        assert _has_unit(lab), path
        if kind in ("float", "int"):
            assert units.unit(path), path


def test_one_label_per_key_across_the_tables():
    tables = {"figures": units.FIGURE_LABELS, "parameters": units.PARAMETER_LABELS, "codes": units.CODE_LABELS,
              "notes": units.NOTE_LABELS, "channels": units.CHANNEL_LABELS, "fields": units.FIELD_LABELS,
              "design": units.DESIGN_LABELS}
    seen: dict[str, tuple[str, str]] = {}
    for tname, t in tables.items():
        for k, v in t.items():
            if k in seen:
                assert seen[k][1] == v, f"{k}: {seen[k][0]} says {seen[k][1]!r}, {tname} says {v!r}"
            seen[k] = (tname, v)
    # an explicit channel label is there only where the derived one would not do
    for k, v in units.CHANNEL_LABELS.items():
        assert units.derived_label(k) != v, k
    # the thesis wording keeps the unit of the registry's label
    for k, v in units.THESIS_LABELS.items():
        assert units.unit_of_label(v) == units.unit(k), k


# --------------------------------------------------------------------------- the grep
_LABEL = re.compile(r"\S.*\[[^\]\s]{1,12}\]$")


def _str(node: ast.AST | None) -> str | None:
    return node.value if isinstance(node, ast.Constant) and isinstance(node.value, str) else None


def _entries(node: ast.AST) -> list[str]:
    """The key -> unit/label entries of a literal: dict items, or (key, label) pairs in a list/tuple.

    An entry is a unit suffix, an architecture code field or any key mapped to a "Name [unit]" label.
    """
    pairs: list[tuple[str | None, str | None]] = []
    if isinstance(node, ast.Dict):
        pairs = [(_str(k), _str(v)) for k, v in zip(node.keys, node.values, strict=True)]
    elif isinstance(node, ast.Tuple | ast.List | ast.Set):
        pairs = [(_str(e.elts[0]), _str(e.elts[1])) for e in node.elts
                 if isinstance(e, ast.Tuple | ast.List) and len(e.elts) == 2]
    return [f"{k}: {v}" for k, v in pairs
            if k is not None and v is not None and (k in units.SUFFIXES or k in units.CODE_LABELS or _LABEL.match(v))]


def unit_or_label_tables(path: Path) -> list[str]:
    """Literal dicts, or lists/tuples of pairs, in a module that map 3 or more keys to a unit or a label."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    found = []
    for node in ast.walk(tree):
        hits = _entries(node)
        if len(hits) >= 3:
            found.append(f"{path.relative_to(SRC)}:{node.lineno}: {hits[:3]}")
    return found


def test_the_grep_finds_a_table():
    import textwrap

    probe = textwrap.dedent('''
        _UNITS = (("_kwh", "kWh"), ("_kg", "kg"), ("_w", "W"))
        LABELS = {"a_kg": "A [kg]", "b_w": "B [W]", "c": "C [-]"}
        CHANNELS = [("x_s", "X [s]"), ("y_m", "Y [m]"), ("z", "Z [-]")]
    ''')
    tree = ast.parse(probe)
    assert sum(1 for node in ast.walk(tree) if len(_entries(node)) >= 3) == 3
    # titles that map nothing are not a table
    assert not _entries(ast.parse('T = ("Speed [km/h]", "Torque [N·m]", "Current [A]")').body[0].value)


def test_no_unit_or_label_table_outside_the_registry():
    found: list[str] = []
    for path in sorted(SRC.rglob("*.py")):
        if path == SRC / "units.py":
            continue
        found += unit_or_label_tables(path)
    assert not found, "unit or label tables outside bevtarget.units:\n" + "\n".join(found)
