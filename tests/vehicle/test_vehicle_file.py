"""Vehicle definition files: round trip and clear errors for user mistakes."""

from pathlib import Path

import pytest
import yaml

from bevtarget.errors import InputError
from bevtarget.loader import load_vehicle
from bevtarget.vehicle.load import dump_vehicle, example_path, with_overrides


def _example_dict() -> dict:
    return yaml.safe_load(example_path("sedan").read_text())


def _write(tmp_path: Path, data: dict, name: str = "car.yaml") -> Path:
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data))
    return p


def test_example_loads_and_round_trips(tmp_path):
    v = load_vehicle("sedan")
    p = tmp_path / "again.yaml"
    dump_vehicle(v, p)
    assert load_vehicle(p) == v


def test_toml_file_loads(tmp_path):
    import tomllib  # noqa: F401  (stdlib reader used by the loader)

    v = load_vehicle("sedan")
    # write a TOML twin by hand: flat enough for a minimal writer
    data = v.model_dump(mode="json", exclude_none=True)

    def toml_lines(d, prefix=""):
        simple = {k: x for k, x in d.items() if not isinstance(x, dict)}
        tables = {k: x for k, x in d.items() if isinstance(x, dict)}
        out = [f"[{prefix}]"] if prefix else []
        for k, x in simple.items():
            out.append(f"{k} = {_toml_value(x)}")
        for k, x in tables.items():
            out += toml_lines(x, f"{prefix}.{k}" if prefix else k)
        return out

    def _toml_value(x):
        if isinstance(x, bool):
            return "true" if x else "false"
        if isinstance(x, str):
            return '"' + x.replace("\\", "\\\\").replace('"', '\\"') + '"'
        if isinstance(x, list):
            return "[" + ", ".join(_toml_value(i) for i in x) + "]"
        return repr(x)

    data["sources"] = {k.replace(".", "_"): s for k, s in data["sources"].items()}
    p = tmp_path / "car.toml"
    p.write_text("\n".join(toml_lines(data)))
    v2 = load_vehicle(p)
    assert v2.body == v.body and v2.battery == v.battery


def test_missing_field_names_file_and_field(tmp_path):
    d = _example_dict()
    del d["body"]["drag_coefficient"]
    p = _write(tmp_path, d)
    with pytest.raises(InputError) as e:
        load_vehicle(p)
    msg = str(e.value)
    assert str(p) in msg and "body.drag_coefficient" in msg and "missing" in msg


def test_negative_mass_gives_range(tmp_path):
    d = _example_dict()
    d["body"]["curb_mass_kg"] = -5
    with pytest.raises(InputError) as e:
        load_vehicle(_write(tmp_path, d))
    msg = str(e.value)
    assert "body.curb_mass_kg" in msg and "> 300" in msg and "-5" in msg


def test_wrong_type(tmp_path):
    d = _example_dict()
    d["battery"]["pack"]["cells_series"] = "many"
    with pytest.raises(InputError) as e:
        load_vehicle(_write(tmp_path, d))
    assert "battery.pack.cells_series" in str(e.value) and "int" in str(e.value)


def test_unknown_key_suggests_closest(tmp_path):
    d = _example_dict()
    d["body"]["frontal_area_m"] = d["body"].pop("frontal_area_m2")
    with pytest.raises(InputError) as e:
        load_vehicle(_write(tmp_path, d))
    msg = str(e.value)
    assert "body.frontal_area_m" in msg and "did you mean 'frontal_area_m2'" in msg


def test_wrong_unit_key_suggests(tmp_path):
    d = _example_dict()
    d["front"]["drive"]["motor"]["peak_power_kw"] = 280
    del d["front"]["drive"]["motor"]["peak_power_w"]
    with pytest.raises(InputError) as e:
        load_vehicle(_write(tmp_path, d))
    msg = str(e.value)
    assert "peak_power_kw" in msg and "did you mean 'peak_power_w'" in msg
    assert "front.drive.motor.peak_power_w: required field is missing" in msg


def test_several_problems_reported_together(tmp_path):
    d = _example_dict()
    d["body"]["curb_mass_kg"] = 0
    d["body"]["drag_coefficient"] = 9
    with pytest.raises(InputError) as e:
        load_vehicle(_write(tmp_path, d))
    assert len(e.value.problems) == 2


def test_not_yaml_and_unknown_reference(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("body: [unclosed")
    with pytest.raises(InputError, match="not valid YAML"):
        load_vehicle(p)
    with pytest.raises(InputError, match="did you mean 'sedan'"):
        load_vehicle("sedna")


def test_overrides_validate():
    v = load_vehicle("sedan")
    v2 = with_overrides(v, {"body.drag_coefficient": 0.25})
    assert v2.body.drag_coefficient == 0.25 and v.body.drag_coefficient == 0.23
    with pytest.raises(InputError, match="did you mean 'drag_coefficient'"):
        with_overrides(v, {"body.drag_coeficient": 0.25})
    with pytest.raises(InputError, match="curb_mass_kg"):
        with_overrides(v, {"body.curb_mass_kg": -1})


def test_base_speed_must_be_below_max_speed(tmp_path):
    d = _example_dict()
    d["front"]["drive"]["motor"]["max_speed_rpm"] = 5000
    with pytest.raises(InputError, match="base speed"):
        load_vehicle(_write(tmp_path, d))


def test_maps_from_csv_files_beside_the_vehicle(tmp_path):
    d = _example_dict()
    (tmp_path / "ocv.csv").write_text("soc,ocv_v\n0,3.0\n0.5,3.7\n1,4.2\n")
    rows = ["speed_rpm,torque_nm,loss_w"] + [f"{s},{t},{10 + s / 100 + t}" for s in (0, 9000, 18000)
                                              for t in (0, 180, 360)]
    (tmp_path / "loss.csv").write_text("\n".join(rows) + "\n")
    d["battery"]["cell"]["ocv"] = "ocv.csv"
    import copy

    d["front"]["drive"] = copy.deepcopy(d["front"]["drive"])
    d["front"]["drive"]["motor"]["loss_map"] = "loss.csv"
    v = load_vehicle(_write(tmp_path, d))
    assert v.battery.cell.ocv.y == [3.0, 3.7, 4.2]
    assert v.front.drive.motor.loss_map.z[2][2] == pytest.approx(10 + 180 + 360)
    assert v.rear.drive.motor.loss_map is None
    (tmp_path / "bad.csv").write_text("soc,ocv_v\n0,abc\n")
    d["battery"]["cell"]["ocv"] = "bad.csv"
    with pytest.raises(InputError, match="line 2: every value must be a number"):
        load_vehicle(_write(tmp_path, d))


def test_generated_ocv_refused_for_other_chemistry(tmp_path):
    d = _example_dict()
    # an LFP-like nominal voltage with an NMC window: the generic NMC curve cannot represent it
    d["battery"]["cell"].update(nominal_voltage_v=3.2, min_voltage_v=2.5, max_voltage_v=4.2)
    d["battery"]["cell"]["ocv"] = None
    del d["battery"]["cell"]["ocv"]
    with pytest.raises(InputError, match="give the cell's ocv map"):
        load_vehicle(_write(tmp_path, d))
