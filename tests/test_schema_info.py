"""The one schema-introspection helper (bevtarget.schema_info) and its users."""

from __future__ import annotations

from pathlib import Path

from bevtarget import schema_info
from bevtarget.vehicle.schema import Body, Motor, Vehicle

SRC = Path(__file__).resolve().parents[1] / "src" / "bevtarget"


def test_paths_models_and_constraints():
    assert schema_info.model_at(Vehicle, "front.drive.motor") is Motor
    assert schema_info.owner_model(Vehicle, "body.curb_mass_kg") is Body
    assert schema_info.owner_model(Vehicle, ("front", "drive", "motor", "peak_torque_nm")) is Motor
    assert schema_info.model_at(Vehicle, "body.no_such_field") is None
    f = schema_info.field_info(Vehicle, "auxiliaries.lv_load_w")
    assert f is not None and schema_info.constraints(f) == {"ge": 0, "le": 5000}
    assert schema_info.leaf_kind(Vehicle.model_fields["name"].annotation)[0] == "str"
    assert schema_info.leaf_kind(Motor.model_fields["peak_torque_nm"].annotation)[0] == "float"


def test_users_give_the_same_ranges():
    from bevtarget.errors import _range_text
    from bevtarget.io.vehicle_folder import range_text

    assert range_text(Body, "curb_mass_kg").startswith(">")
    assert "allowed" in _range_text(Body, "curb_mass_kg")
    lo, hi = schema_info.constraints(Body.model_fields["curb_mass_kg"]).values()
    assert str(lo) in range_text(Body, "curb_mass_kg") and str(hi) in range_text(Body, "curb_mass_kg")


def test_no_other_module_walks_the_schema_by_hand():
    """Field constraints are read in schema_info only (no getattr(m, "ge") loops elsewhere)."""
    offenders = []
    for path in sorted(SRC.rglob("*.py")):
        if path.name == "schema_info.py":
            continue
        text = path.read_text(encoding="utf-8")
        if "in f.metadata" in text or ".metadata:" in text or '("ge", ' in text:
            offenders.append(str(path.relative_to(SRC)))
    assert not offenders, offenders
