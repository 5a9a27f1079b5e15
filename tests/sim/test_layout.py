"""sim/layout.py: every index constant is the position of its name in its block's one list.

The constants are read from the module's source (``NAME = _PI["mass_test_kg"]``), so a
constant bound to the wrong name, a name without a constant and a name with two constants
all fail here; inserting a name in the middle moves every constant with its own name.
"""

from __future__ import annotations

import ast
import inspect
import re
from pathlib import Path

import numpy as np
import pytest

from bevtarget.loader import load_vehicle
from bevtarget.sim import layout as L
from bevtarget.sim.compile import Maps, compile_vehicle

SOURCE = inspect.getsource(L)
# lookup dict in layout.py -> (its block's list of names, constant prefix)
BLOCKS = {
    "_PI": (L._P, ""),
    "_AI": (L._AXLE, "A_"),
    "_CI": (L.CHANNEL_NAMES, "C_"),
    "_EI": (L.ENERGY_NAMES, "E_"),
    "_KI": (L.COUNTERS, "K_"),
    "_QI": (L.CHARGE_CHANNEL_NAMES, "Q_"),
}


def _constants(source: str) -> dict[str, list[tuple[str, str]]]:
    """{lookup dict: [(constant, name), ...]} for every ``CONST = _XX["name"]`` in ``source``."""
    out: dict[str, list[tuple[str, str]]] = {k: [] for k in BLOCKS}
    for node in ast.parse(source).body:
        if (isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name)
                and isinstance(node.value, ast.Subscript) and isinstance(node.value.value, ast.Name)
                and node.value.value.id in BLOCKS):
            key = node.value.slice
            assert isinstance(key, ast.Constant) and isinstance(key.value, str), ast.unparse(node)
            out[node.value.value.id].append((node.targets[0].id, key.value))
    return out


CONSTANTS = _constants(SOURCE)


@pytest.mark.parametrize("block", list(BLOCKS))
def test_every_constant_is_the_position_of_its_name(block: str) -> None:
    names, prefix = BLOCKS[block]
    assert CONSTANTS[block], f"no constants found for {block}"
    for const, name in CONSTANTS[block]:
        assert const.startswith(prefix), f"{const}: constants of {block} start with '{prefix}'"
        value = getattr(L, const)
        assert type(value) is int, const  # numba freezes plain int globals as compile-time constants
        assert value == names.index(name), f"{const} = {value}, but '{name}' is at {names.index(name)}"


@pytest.mark.parametrize("block", list(BLOCKS))
def test_every_name_has_exactly_one_constant(block: str) -> None:
    names, _ = BLOCKS[block]
    bound = [name for _, name in CONSTANTS[block]]
    assert sorted(bound) == sorted(names), (set(names) ^ set(bound), [n for n in bound if bound.count(n) > 1])
    assert len(names) == len(set(names)), "a name is repeated in its block"


def test_no_positional_range_unpacking_left() -> None:
    # the old hand-ordered form `(MASS_TEST, MASS_EQ, ...) = range(...)` must not come back
    for node in ast.parse(SOURCE).body:
        if isinstance(node, ast.Assign) and isinstance(node.value, ast.Call):
            fn = node.value.func
            assert not (isinstance(fn, ast.Name) and fn.id == "range"), ast.unparse(node)


def _exec_edited(src: str, where: Path) -> dict:
    # run as a module in an empty folder: its cache guard finds no kernel modules there
    ns: dict = {"__name__": "edited_layout", "__file__": str(where / "sim" / "edited_layout.py")}
    exec(compile(src, "edited_layout.py", "exec"), ns)
    return ns


def test_inserting_a_name_in_the_middle_moves_every_constant_with_its_name(tmp_path: Path) -> None:
    # insert a new parameter before "n_series" (and an energy term before "auxiliaries"): execute the edited
    # module and check every constant again against the edited lists
    src = SOURCE.replace('"n_series", "n_parallel",', '"new_param_x", "n_series", "n_parallel",', 1)
    src = src.replace('"grade", "auxiliaries",', '"grade", "new_energy_y", "auxiliaries",', 1)
    assert src.count("new_param_x") == 1 and src.count("new_energy_y") == 1
    ns = _exec_edited(src, tmp_path)
    assert ns["LAYOUT_KEY"] != L.LAYOUT_KEY
    assert ns["NS"] == L.NS + 1 and ns["NP"] == L.NP + 1 and ns["MASS_TEST"] == L.MASS_TEST
    assert ns["E_AUX"] == L.E_AUX + 1 and ns["E_KE"] == L.E_KE + 1 and ns["E_GRADE"] == L.E_GRADE
    assert ns["AX_F"] == L.AX_F + 1 and ns["N_PARAMS"] == L.N_PARAMS + 1
    edited = {"_PI": ns["_P"], "_AI": ns["_AXLE"], "_CI": ns["CHANNEL_NAMES"], "_EI": ns["ENERGY_NAMES"],
              "_KI": ns["COUNTERS"], "_QI": ns["CHARGE_CHANNEL_NAMES"]}
    for block, pairs in _constants(src).items():
        for const, name in pairs:
            assert ns[const] == edited[block].index(name), const


def test_a_repeated_name_fails_at_import(tmp_path: Path) -> None:
    src = SOURCE.replace('"n_series", "n_parallel",', '"n_series", "n_series", "n_parallel",', 1)
    with pytest.raises(ValueError, match="repeated layout name"):
        _exec_edited(src, tmp_path)


def test_derived_tables_agree() -> None:
    assert L.N_PARAMS == len(L.PARAM_NAMES) == len(L._P) + 2 * len(L._AXLE)
    assert L.AXLE_BASE == (L.AX_F, L.AX_R) == (len(L._P), len(L._P) + len(L._AXLE))
    assert all(L.IDX[n] == i for i, n in enumerate(L.PARAM_NAMES))
    assert all(L.PARAM_NAMES[L.AX_F + i] == f"{n}_f" and L.PARAM_NAMES[L.AX_R + i] == f"{n}_r"
               for i, n in enumerate(L._AXLE))
    assert L.N_CH == len(L.CHANNELS) and L.N_E == len(L.ENERGY_NAMES) and L.N_K == len(L.COUNTERS)
    assert L.N_Q == len(L.CHARGE_CHANNEL_NAMES)
    assert all(L.CH[n] == i for i, (n, _) in enumerate(L.CHANNELS))


def test_compiled_vector_puts_each_value_at_its_name() -> None:
    v = load_vehicle("sedan")
    cv = compile_vehicle(v)
    p = cv.p
    assert p.shape == (L.N_PARAMS,)
    b = v.body
    assert p[L.IDX["mass_test_kg"]] == p[L.MASS_TEST] == pytest.approx(b.curb_mass_kg + b.driver_mass_kg + b.payload_kg)
    assert p[L.MASS_EQ] > p[L.MASS_TEST]
    assert p[L.CDA] == pytest.approx(b.drag_coefficient * b.frontal_area_m2)
    assert p[L.NS] == v.battery.pack.cells_series and p[L.NP] == v.battery.pack.cells_parallel
    assert p[L.SOC_MIN] == v.battery.pack.soc_min and p[L.SOC_MAX] == v.battery.pack.soc_max
    assert p[L.DC_EFF] == v.charger.dc_efficiency
    for ax, base in ((v.front, L.AX_F), (v.rear, L.AX_R)):
        assert p[base + L.A_MU] == ax.tire.friction_coefficient
        assert p[base + L.A_DRIVE] == (1.0 if ax.drive is not None else 0.0)
        if ax.drive is not None:
            assert p[base + L.A_GEAR] == ax.drive.transmission.ratio
            assert p[base + L.A_TPK] == ax.drive.motor.peak_torque_nm


def test_maps_fields_are_arrays_named_as_built() -> None:
    cv = compile_vehicle(load_vehicle("sedan"))
    assert isinstance(cv.maps, Maps)
    for name in Maps._fields:
        assert isinstance(getattr(cv.maps, name), np.ndarray), name
    cell = load_vehicle("sedan").battery.cell
    assert cv.maps.ocv_v[0] == pytest.approx(cell.min_voltage_v) and cv.maps.ocv_v[-1] == pytest.approx(cell.max_voltage_v)
    assert cv.maps.r0.shape == (cv.maps.r_soc.size, cv.maps.r_temp.size) == cv.maps.r1.shape


def test_cache_guard_lists_every_module_that_compiles_layout_constants() -> None:
    root = Path(L.__file__).resolve().parents[1]
    users = set()
    for f in root.rglob("*.py"):
        text = f.read_text(encoding="utf-8")
        if "njit" in text and re.search(r"from bevtarget\.sim\.layout import|from bevtarget\.sim import layout", text):
            users.add(f.relative_to(root).as_posix())
    assert users == set(L.NUMBA_MODULES)


def test_cache_guard_drops_indexes_built_with_another_layout(tmp_path: Path) -> None:
    src = tmp_path / "pkg" / "mod_a.py"
    src.parent.mkdir()
    src.write_text("x = 1\n")
    d = L.numba_cache_dir(src)
    assert d is not None
    mine, other = d / "mod_a.fn-3.py311.nbi", d / "other.fn-3.py311.nbi"
    mine.write_bytes(b"stale")
    other.write_bytes(b"keep")
    assert L.expire_stale_kernel_caches([src], key="k1") == [mine]
    assert not mine.exists() and other.exists()
    mine.write_bytes(b"fresh")  # numba recompiled with layout k1
    assert L.expire_stale_kernel_caches([src], key="k1") == [] and mine.exists()
    assert L.expire_stale_kernel_caches([src], key="k2") == [mine] and not mine.exists()
    assert (d / L.KEY_FILE).read_text() == "mod_a=k2"
    # this checkout's kernels were compiled with today's layout
    for rel in L.NUMBA_MODULES:
        f = Path(L.__file__).resolve().parents[1] / rel
        assert f"{f.stem}={L.LAYOUT_KEY}" in (L.numba_cache_dir(f) / L.KEY_FILE).read_text().split()
