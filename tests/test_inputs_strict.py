"""Strict inputs at the edge (issue 14): every bad input is a one-line InputError naming the file and
the field; no bool as a number, finite values only, physical bounds, per-map value checks, safe file
reading (encodings, duplicate keys, depth, aliases, pipes, confined map paths, xlsx bombs). And every
valid input that worked before still loads (the example, the catalog architectures, the real cars).
"""

from __future__ import annotations

import io
import os
import random
import shutil
import signal
import time
import tracemalloc
import zipfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest
import yaml
from openpyxl import load_workbook

from bevtarget import safe_files
from bevtarget.app import uploads
from bevtarget.components.map_types import Map1D, Map2D
from bevtarget.errors import InputError
from bevtarget.io.vehicle_folder import MAP_GRID_ROW, load_vehicle_folder, write_vehicle_folder
from bevtarget.loader import load_vehicle
from bevtarget.vehicle.load import example_path, with_overrides
from bevtarget.vehicle.schema import MAX_CELL_SPECIFIC_ENERGY_WH_PER_KG


def _sedan_dict() -> dict:
    return yaml.safe_load(example_path("sedan").read_text(encoding="utf-8"))


def _write(tmp_path: Path, data: dict, name: str = "car.yaml") -> Path:
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return p


def _error(ref) -> str:
    with pytest.raises(InputError) as e:
        load_vehicle(ref)
    return str(e.value)


@contextmanager
def _no_hang(seconds: int = 10) -> Iterator[None]:
    """Fail (instead of hanging the suite) when the body blocks."""

    def boom(*_):
        raise AssertionError(f"blocked for more than {seconds} s")

    old = signal.signal(signal.SIGALRM, boom)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


# ------------------------------------------------------------------ schema: numbers
@pytest.mark.parametrize(("path", "value", "expect"), [
    ("body.drag_coefficient", True, "a number is expected, not true/false"),
    ("battery.pack.cells_parallel", True, "a number is expected, not true/false"),
    ("front.drive.motor_count", False, "a number is expected, not true/false"),
    ("body.drag_coefficient", float("nan"), "finite number"),
    ("body.curb_mass_kg", float("inf"), "finite number"),
    ("front.drive.motor.continuous_power_w", 1e300, "less than or equal to 2000000"),
    ("front.drive.motor.heat_capacity_j_per_k", 1e300, "less than or equal to 1000000"),
    ("battery.cell.max_pulse_discharge_a", 1e300, "less than or equal to 10000"),
])
def test_bool_nan_inf_and_huge_numbers_are_refused_in_files(tmp_path, path, value, expect):
    d = _sedan_dict()
    cur = d
    parts = path.split(".")
    for p in parts[:-1]:
        cur = cur[p]
    cur[parts[-1]] = value
    msg = _error(_write(tmp_path, d))
    assert "car.yaml: " + path in msg and expect in msg
    # one line per problem (the sedan's rear drive is a YAML alias of the front one: same value twice)
    assert all(line.startswith(f"{tmp_path / 'car.yaml'}: ") for line in msg.splitlines())


def test_bool_is_refused_also_through_overrides_but_bool_fields_take_bools():
    v = load_vehicle("sedan")
    with pytest.raises(InputError, match="body.drag_coefficient: a number is expected"):
        with_overrides(v, {"body.drag_coefficient": True})
    assert with_overrides(v, {"control.traction_control": False}).control.traction_control is False
    assert with_overrides(v, {"body.curb_mass_kg": 1900}).body.curb_mass_kg == 1900.0  # ints for floats


def test_yaml_nan_and_toml_nan_are_refused(tmp_path):
    text = example_path("sedan").read_text(encoding="utf-8").replace("drag_coefficient: 0.23", "drag_coefficient: .nan")
    p = tmp_path / "nan.yaml"
    p.write_text(text, encoding="utf-8")
    assert "body.drag_coefficient: Input should be a finite number" in _error(p)
    t = tmp_path / "nan.toml"
    t.write_text("name = 'x'\n[body]\ncurb_mass_kg = nan\n", encoding="utf-8")
    assert "body.curb_mass_kg: Input should be a finite number" in _error(t)


def test_a_500_ah_cell_of_70_g_is_refused(tmp_path):
    d = _sedan_dict()
    d["battery"]["cell"]["capacity_ah"] = 500
    d["battery"]["cell"]["mass_kg"] = 0.070
    msg = _error(_write(tmp_path, d))
    assert "car.yaml: battery.cell: specific energy" in msg and "25714 Wh/kg" in msg
    assert f"{MAX_CELL_SPECIFIC_ENERGY_WH_PER_KG:.0f} Wh/kg" in msg


def test_an_impossible_pulse_power_and_a_pack_heavier_than_the_car_are_refused(tmp_path):
    d = _sedan_dict()
    d["battery"]["cell"]["max_pulse_discharge_a"] = 5000
    assert "specific power max_pulse_discharge_a" in _error(_write(tmp_path, d))
    d = _sedan_dict()
    d["battery"]["pack"]["cells_parallel"] = 200  # 162 x 200 x 70 g x 1.45 = 3.3 t > 2 t curb mass
    assert "the battery pack alone weighs 3289 kg" in _error(_write(tmp_path, d))


# ------------------------------------------------------------------ schema: maps
def _inverter_map(z: float) -> dict:
    return {"x_name": "speed_rpm", "y_name": "torque_nm", "z_name": "efficiency",
            "x": [0, 9000, 18000], "y": [0, 180, 360], "z": [[0.9, 0.95, 0.95], [0.9, z, 0.96], [0.9, 0.95, 0.95]]}


@pytest.mark.parametrize("z", [5.0, 1.5, 0.0, -0.2])
def test_inverter_efficiency_outside_0_1_is_refused(tmp_path, z):
    d = _sedan_dict()
    d["front"]["drive"]["inverter"]["efficiency_map"] = _inverter_map(z)
    msg = _error(_write(tmp_path, d))
    assert "front.drive.inverter.efficiency_map: efficiency_map: value" in msg
    assert "at speed_rpm = 9000, torque_nm = 180 is outside the allowed (0, 1]" in msg


def test_negative_motor_losses_and_bad_cell_maps_are_refused(tmp_path):
    d = _sedan_dict()
    d["front"]["drive"]["motor"]["loss_map"] = {
        "x_name": "speed_rpm", "y_name": "torque_nm", "z_name": "loss_w",
        "x": [0, 18000], "y": [0, 360], "z": [[0, 100], [-50, 900]]}
    assert "loss_map: value -50 at speed_rpm = 18000, torque_nm = 0 is outside the allowed [0, 2e+06]" in _error(
        _write(tmp_path, d))
    ocv = {"x_name": "soc", "y_name": "ocv_v", "x": [0, 0.5, 1]}
    for y, expect in (([3.0, 3.0, 4.2], "must increase strictly"), ([3.0, 3.7, 4.6], "leaves the cell's window")):
        d = _sedan_dict()
        d["battery"]["cell"]["ocv"] = {**ocv, "y": y}
        msg = _error(_write(tmp_path, d))
        assert "car.yaml: battery.cell: ocv: " in msg and expect in msg
    d = _sedan_dict()
    d["battery"]["cell"]["r0"] = {"x_name": "soc", "y_name": "temp_c", "z_name": "r0_ohm", "x": [0, 1],
                                  "y": [-20, 60], "z": [[0.01, 0.0], [0.01, 0.01]]}
    assert "battery.cell.r0: r0: value 0 at soc = 0, temp_c = 60 is outside the allowed (0, 1)" in _error(
        _write(tmp_path, d))


def test_nan_and_bool_never_pass_map_axes():
    with pytest.raises(ValueError, match="finite number"):
        Map1D(x_name="soc", y_name="v", x=[0.0, float("nan"), 1.0], y=[1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="finite number"):
        Map2D(x_name="a", y_name="b", z_name="c", x=[0, 1], y=[0, 1], z=[[0, 1], [float("inf"), 1]])
    with pytest.raises(ValueError, match="not true/false"):
        Map1D(x_name="soc", y_name="v", x=[0, 1], y=[1, True])
    with pytest.raises(ValueError, match="strictly increasing"):
        Map1D(x_name="soc", y_name="v", x=[0, 0], y=[1, 2])
    with pytest.raises(ValueError, match="beyond"):
        Map1D(x_name="soc", y_name="v", x=[0, 1], y=[1, 1e300])


# ------------------------------------------------------------------ reading YAML / TOML
def test_duplicate_yaml_keys_name_the_key_and_line(tmp_path):
    text = example_path("sedan").read_text(encoding="utf-8") + "body:\n  curb_mass_kg: 900\n"
    p = tmp_path / "dup.yaml"
    p.write_text(text, encoding="utf-8")
    msg = _error(p)
    last = len(text.splitlines()) - 1
    assert msg.startswith(f"{p}, line {last}: key 'body' appears twice in the same mapping (also line ")


@pytest.mark.parametrize("text", ["name: x\x01\n", "!!python/object/apply:os.system ['true']\n", "? [a, b]\n: 1\n",
                                  "--- 1\n--- 2\n", "a: [1, 2\n"])
def test_odd_yaml_is_one_clean_line(tmp_path, text):
    p = tmp_path / "odd.yaml"
    p.write_text(text, encoding="utf-8")
    msg = _error(p)
    assert msg.startswith(str(p)) and "not valid YAML" in msg and len(msg.splitlines()) == 1


@pytest.mark.parametrize("encoding", ["utf-16", "utf-16-le", "latin-1", "binary"])
def test_non_utf8_vehicle_files_give_one_line(tmp_path, encoding):
    text = example_path("sedan").read_text(encoding="utf-8").replace("name: ", "name: Citroën ", 1)
    data = os.urandom(4096) if encoding == "binary" else text.encode(encoding)
    p = tmp_path / "car.yaml"
    p.write_bytes(data)
    msg = _error(p)
    assert msg.startswith(f"{p}: not UTF-8 text") and len(msg.splitlines()) == 1


def test_deep_yaml_toml_and_json_nesting_is_refused(tmp_path):
    p = tmp_path / "deep.yaml"
    p.write_text("name: " + "[" * 1000 + "]" * 1000 + "\n", encoding="utf-8")
    assert "nested deeper than 50 levels" in _error(p)
    t = tmp_path / "deep.toml"
    t.write_text("name = " + "[" * 1000 + "]" * 1000 + "\n", encoding="utf-8")
    assert "nested" in _error(t)
    with pytest.raises(InputError, match="nested"):
        safe_files.load_json("[" * 100000 + "]" * 100000, "deep.json")


def test_a_500_kb_alias_bomb_fails_fast_with_little_memory(tmp_path):
    lines = ["a0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]"]
    i = 1
    while sum(len(x) + 1 for x in lines) < 500_000:
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]")
        i += 1
    p = tmp_path / "bomb.yaml"
    p.write_text("\n".join(lines) + "\n", encoding="utf-8")
    assert p.stat().st_size >= 500_000
    tracemalloc.start()
    t0 = time.perf_counter()
    try:
        msg = _error(p)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert "line 7: expands to more than 1000000 values through its aliases" in msg
    assert time.perf_counter() - t0 < 5.0 and peak < 50e6
    many = "\n".join(["base: &b 1"] + [f"k{j}: *b" for j in range(1001)])
    with pytest.raises(InputError, match="more than 1000 aliases"):
        safe_files.load_yaml(many, "many.yaml")


def test_yaml_anchors_that_the_example_uses_still_work_and_big_files_are_refused(tmp_path):
    assert "&tire" in example_path("sedan").read_text(encoding="utf-8")
    assert load_vehicle("sedan").rear.tire == load_vehicle("sedan").front.tire
    p = tmp_path / "big.yaml"
    p.write_text("name: x\n" + "#" * (3 * 1024 * 1024) + "\n", encoding="utf-8")
    assert "is larger than the 2.0 MB allowed" in _error(p)


def test_a_named_pipe_as_vehicle_file_or_csv_map_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "car.yaml"
    os.mkfifo(fifo)
    with _no_hang():
        assert "is not a vehicle file" in _error(fifo)
        with pytest.raises(InputError, match="is a named pipe, not a regular file"):
            safe_files.read_text(fifo)
    os.mkfifo(tmp_path / "ocv.csv")
    d = _sedan_dict()
    d["battery"]["cell"]["ocv"] = "ocv.csv"
    with _no_hang():
        assert "ocv.csv: is a named pipe, not a regular file" in _error(_write(tmp_path, d, "v.yaml"))


# ------------------------------------------------------------------ CSV maps
def test_csv_map_paths_are_confined_and_never_echo_the_foreign_file(tmp_path):
    secret = tmp_path / "secret.csv"
    secret.write_text("soc,ocv_v\nTOP-SECRET-CONTENT,1\n", encoding="utf-8")
    car = tmp_path / "car"
    car.mkdir()
    (car / "link.csv").symlink_to(secret)
    for ref in (str(secret), "../secret.csv", "link.csv", "sub/../../secret.csv"):
        d = _sedan_dict()
        d["battery"]["cell"]["ocv"] = ref
        msg = _error(_write(car, d))
        assert "battery.cell.ocv: '" + ref + "'" in msg and ("absolute path" in msg or "leads outside" in msg)
        assert "TOP-SECRET" not in msg
    (car / "maps").mkdir()
    (car / "maps" / "ocv.csv").write_text("soc,ocv_v\n0,3.0\n0.5,3.7\n1,4.2\n", encoding="utf-8")
    d = _sedan_dict()
    d["battery"]["cell"]["ocv"] = "maps/ocv.csv"
    assert load_vehicle(_write(car, d)).battery.cell.ocv.y == [3.0, 3.7, 4.2]


@pytest.mark.parametrize(("content", "expect"), [
    ('soc,ocv_v\n0,3.0\n0.5,"3,700"\n1,4.2\n', "line 3: every value must be a number (column 2: '3,700' is not a number: "
                                               "write numbers with a dot for decimals and no thousands separator"),
    ("soc,ocv_v\n0,3.0\n0.5,3,700\n1,4.2\n", "line 3: expected 2 values, got 3 (a comma inside a number?"),
    ("soc,ocv_v\n0,3.0\n0.5,nan\n1,4.2\n", "'nan' is not a finite number"),
    ("soc,ocv_v\n0,3.0\n0.5,3_700\n1,4.2\n", "'3_700' is not a number"),
])
def test_csv_numbers_are_plain_decimals(tmp_path, content, expect):
    (tmp_path / "ocv.csv").write_text(content, encoding="utf-8")
    d = _sedan_dict()
    d["battery"]["cell"]["ocv"] = "ocv.csv"
    assert expect in _error(_write(tmp_path, d))


@pytest.mark.parametrize("encoding", ["utf-16", "latin-1"])
def test_non_utf8_csv_maps_give_one_line(tmp_path, encoding):
    (tmp_path / "ocv.csv").write_bytes("soc,ocv_v # é\n0,3.0\n1,4.2\n".encode(encoding))
    d = _sedan_dict()
    d["battery"]["cell"]["ocv"] = "ocv.csv"
    msg = _error(_write(tmp_path, d))
    assert f"{tmp_path / 'ocv.csv'}: not UTF-8 text" in msg and len(msg.splitlines()) == 1


# ------------------------------------------------------------------ vehicle folders (xlsx)
@pytest.fixture(scope="module")
def folder0(tmp_path_factory) -> Path:
    return write_vehicle_folder(load_vehicle("sedan"), tmp_path_factory.mktemp("veh") / "veh")


@pytest.fixture
def folder(folder0, tmp_path) -> Path:
    return Path(shutil.copytree(folder0, tmp_path / "veh"))


def _set_param(folder: Path, book: str, field: str, value) -> int:
    wb = load_workbook(folder / book)
    ws = wb["parameters"]
    row = next(r for r in range(1, ws.max_row + 1) if ws.cell(row=r, column=1).value == field)
    ws.cell(row=row, column=2).value = value
    wb.save(folder / book)
    return row


def _folder_error(folder: Path) -> str:
    with pytest.raises(InputError) as e:
        load_vehicle_folder(folder)
    return str(e.value)


def test_folder_formula_without_cached_value_names_sheet_and_cell(folder):
    row = _set_param(folder, "body.xlsx", "body.driver_mass_kg", "=75*2")  # openpyxl stores no computed value
    assert f"body.xlsx, sheet parameters, cell B{row}: a formula without a computed value" in _folder_error(folder)


def test_folder_text_with_thousands_separator_is_refused(folder):
    row = _set_param(folder, "auxiliaries.xlsx", "auxiliaries.lv_load_w", "1,200")
    msg = _folder_error(folder)
    assert (f"auxiliaries.xlsx, sheet parameters, cell B{row} (auxiliaries.lv_load_w): '1,200' is not a number: "
            "write numbers with a dot") in msg


@pytest.mark.parametrize(("sheet", "value", "expect"), [
    ("inverter_efficiency_map", 1.5, "efficiency_map: value 1.5 at"),
    ("motor_loss_map", -100.0, "loss_map: value -100 at"),
])
def test_folder_map_edits_outside_the_physical_range_are_refused(folder, sheet, value, expect):
    wb = load_workbook(folder / "front_drive.xlsx")
    wb[sheet].cell(row=MAP_GRID_ROW + 2, column=3).value = value
    wb.save(folder / "front_drive.xlsx")
    msg = _folder_error(folder)
    assert f"front_drive.xlsx, sheet {sheet}" in msg and expect in msg


def _rezip(src: Path, dst: Path, replace: dict[str, bytes] | None = None, add=None) -> None:
    replace = replace or {}
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for info in zin.infolist():
            zout.writestr(info.filename, replace.get(info.filename, zin.read(info)))
        if add is not None:
            add(zout)


_ENTITY = (b'<?xml version="1.0" encoding="UTF-8"?>\n<!DOCTYPE lolz [<!ENTITY lol "lol">'
           b'<!ENTITY lol2 "&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;">]>\n')


def test_folder_xlsx_with_an_xml_entity_definition_is_refused(folder):
    src = folder / "body.xlsx"
    with zipfile.ZipFile(src) as z:
        sheet = z.read("xl/worksheets/sheet1.xml")
    body = sheet.split(b"?>", 1)[1] if sheet.startswith(b"<?xml") else sheet
    assert b"<v>" in body
    tmp = folder / "body.tmp"
    _rezip(src, tmp, {"xl/worksheets/sheet1.xml": _ENTITY + body.replace(b"<v>", b"<v>&lol2;", 1)})
    tmp.replace(src)
    msg = _folder_error(folder)
    assert "body.xlsx: its part xl/worksheets/sheet1.xml defines XML entities" in msg
    assert "ParseError" not in msg and len(msg.splitlines()) == 1


@pytest.fixture(scope="module")
def gigabyte_sheet_xlsx(folder0, tmp_path_factory) -> bytes:
    """body.xlsx plus a 1 GB sheet of blanks, deflated to about 1 MB."""

    def add(zout: zipfile.ZipFile) -> None:
        zi = zipfile.ZipInfo("xl/worksheets/sheet2.xml")
        zi.compress_type = zipfile.ZIP_DEFLATED
        with zout.open(zi, "w", force_zip64=True) as fh:
            chunk = b" " * (1 << 20)
            for _ in range(1024):
                fh.write(chunk)

    out = tmp_path_factory.mktemp("bomb") / "body.xlsx"
    _rezip(folder0 / "body.xlsx", out, add=add)
    data = out.read_bytes()
    assert len(data) < 2 * 1024 * 1024
    return data


@pytest.mark.slow
def test_folder_xlsx_zip_bomb_is_refused_before_unpacking(folder, gigabyte_sheet_xlsx):
    (folder / "body.xlsx").write_bytes(gigabyte_sheet_xlsx)
    t0 = time.perf_counter()
    with pytest.raises(InputError, match="unpacks to 1024.0 MB"):
        safe_files.check_xlsx(gigabyte_sheet_xlsx, "body.xlsx")
    assert time.perf_counter() - t0 < 1.0  # refused from the zip directory, nothing unpacked
    tracemalloc.start()
    try:
        msg = _folder_error(folder)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert "body.xlsx: its part xl/worksheets/sheet2.xml unpacks to 1024.0 MB, more than the 16.0 MB allowed" in msg
    assert peak < 100e6


def test_folder_xlsx_with_a_cell_at_the_last_row_fails_fast(folder):
    wb = load_workbook(folder / "body.xlsx")
    wb["parameters"].cell(row=1048576, column=1, value="x")
    wb.save(folder / "body.xlsx")
    assert (folder / "body.xlsx").stat().st_size < 20_000
    t0 = time.perf_counter()
    with pytest.raises(InputError, match="declares the range A1:F1048576"):
        safe_files.check_xlsx(folder / "body.xlsx")
    assert time.perf_counter() - t0 < 1.0  # the sheet is refused before openpyxl builds a million rows
    tracemalloc.start()
    try:
        msg = _folder_error(folder)  # (the other workbooks are still read, to report all problems)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert "body.xlsx, sheet parameters: declares the range A1:F1048576, larger than the 2000 rows" in msg
    assert peak < 100e6


def test_uploads_get_the_same_xlsx_and_yaml_checks(folder, gigabyte_sheet_xlsx):
    bomb = uploads.Upload("body.xlsx", gigabyte_sheet_xlsx)
    with pytest.raises(InputError, match="sheet2.xml unpacks to 1024.0 MB"):
        uploads.load_uploads([bomb], current_folder=folder)
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        for p in folder.iterdir():
            zf.writestr(p.name, gigabyte_sheet_xlsx if p.name == "body.xlsx" else p.read_bytes())
    with pytest.raises(InputError, match="sheet2.xml unpacks to 1024.0 MB"):
        uploads.load_uploads([uploads.Upload("veh.zip", buf.getvalue())])
    text = example_path("sedan").read_text(encoding="utf-8")
    with pytest.raises(InputError, match=r"^sedan.yaml: not UTF-8 text"):
        uploads.load_uploads([uploads.Upload("sedan.yaml", text.encode("utf-16"))])
    with pytest.raises(InputError, match=r"key 'body' appears twice"):
        uploads.load_uploads([uploads.Upload("sedan.yaml", (text + "body: {}\n").encode())])
    bomb_yaml = "\n".join(["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"] + [
        f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]" for i in range(1, 12)])
    with pytest.raises(InputError, match="expands to more than"):
        uploads.load_uploads([uploads.Upload("bomb.yaml", bomb_yaml.encode())])


# ------------------------------------------------------------------ every valid input still loads
def test_every_valid_input_still_loads():
    from bevtarget.architecture import compose_vehicle, enumerate_architectures, format_code
    from bevtarget.validation.realcars import car_to_vehicle, load_real_cars
    from bevtarget.validation.thesis import CODES

    assert load_vehicle("sedan").name
    codes = [format_code(a) for a in enumerate_architectures()]
    sample = list(CODES.values()) + random.Random(14).sample(codes, 30)
    for code in sample:
        v = load_vehicle(code)
        assert v == compose_vehicle(code)
    cars = load_real_cars()
    assert len(cars) >= 10
    for car in cars:
        car_to_vehicle(car)


# ------------------------------------------------------------------ other user files
def test_catalog_study_and_surrogate_files_are_read_safely(tmp_path):
    from bevtarget.catalog.loader import load_catalog
    from bevtarget.optimize.surrogate import load_surrogate
    from bevtarget.targeting.study import Study

    extra = tmp_path / "mine"
    (extra / "motors").mkdir(parents=True)
    (extra / "motors" / "mtr9.yaml").write_text("code: 9\nname: x\ncode: 8\n", encoding="utf-8")
    with pytest.raises(InputError, match=r"mtr9.yaml, line 3: key 'code' appears twice"):
        load_catalog(extra=[extra])
    (extra / "motors" / "mtr9.yaml").write_bytes("code: 9\nname: Moteur à aimants\n".encode("latin-1"))
    with pytest.raises(InputError, match=r"mtr9.yaml: not UTF-8 text"):
        load_catalog(extra=[extra])
    s = Study.create("alpha", folder=tmp_path / "studies")
    s.twin_path.write_text("[" * 100000 + "]" * 100000, encoding="utf-8")
    with pytest.raises(InputError, match="cannot be read as a study file .nested too deeply"):
        Study.open("alpha", folder=tmp_path / "studies")
    junk = tmp_path / "s.joblib"
    junk.write_bytes(b"not a pickle")
    with pytest.raises(InputError, match="not a bevtarget surrogate"):
        load_surrogate(junk)
    os.mkfifo(tmp_path / "f.joblib")
    with _no_hang(), pytest.raises(InputError, match="no surrogate here"):  # not a regular file: never opened
        load_surrogate(tmp_path / "f.joblib")
