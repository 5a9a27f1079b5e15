"""One definition of the main parameters (``architecture.vehicle_parameters``) and of ``aux_load_w``."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bevtarget import units
from bevtarget.architecture import architecture_parameters, aux_load_w, compose_vehicle, vehicle_parameters
from bevtarget.loader import load_vehicle
from bevtarget.optimize.surrogate import NUMERIC_FEATURES, vehicle_features
from bevtarget.sensitivity.parameters import apply_changes, base_value, get_parameter, not_applicable
from bevtarget.targeting.validate import vehicle_values
from bevtarget.vehicle.load import with_overrides

# taken on main before the three copies became one (architecture_parameters of the SUV code,
# vehicle_features of a rear-drive code): the values must not move
SUV_BEFORE = {'usable_energy_kwh': 52.0400497010625, 'nominal_energy_kwh': 55.902, 'cells_series': 154, 'cells_parallel': 20, 'pack_nominal_voltage_v': 559.02, 'non_powertrain_mass_kg': 1644.0, 'pack_mass_kg': 308.154, 'motors_mass_kg': 135.0, 'inverters_mass_kg': 30.0, 'transmissions_mass_kg': 75.0, 'curb_mass_kg': 2192.154, 'frontal_area_m2': 2.8, 'drag_coefficient': 0.28, 'rolling_radius_front_m': 0.3915, 'rolling_radius_rear_m': 0.3915, 'rolling_resistance_kg_per_t': 8.4, 'friction_coefficient': 1.15, 'aux_load_w': 300.0, 'gear_ratio_front': 9.19, 'peak_torque_front_nm': 720.0, 'peak_power_front_w': 560000.0, 'gear_ratio_rear': 9.19, 'peak_torque_rear_nm': 360.0, 'peak_power_rear_w': 280000.0, 'peak_power_total_w': 840000.0, 'front_torque_share': 0.6666666666666666, 'body_cost_usd': 19700.0, 'battery_cost_usd': 7770.378, 'motors_cost_usd': 5994.0, 'inverters_cost_usd': 4836.0, 'transmissions_cost_usd': 2070.0, 'powertrain_cost_usd': 20670.378, 'cost_usd': 40370.378}
RWD_FEATURES_BEFORE = {'usable_energy_kwh': 45.984480281302496, 'nominal_energy_kwh': 48.988800000000005, 'cells_series': 162.0, 'cells_parallel': 20.0, 'pack_nominal_voltage_v': 583.2, 'pack_mass_kg': 328.86, 'curb_mass_kg': 1708.8600000000001, 'frontal_area_m2': 2.44, 'drag_coefficient': 0.23, 'rolling_radius_front_m': 0.29095, 'rolling_radius_rear_m': 0.29095, 'rolling_resistance_kg_per_t': 8.4, 'friction_coefficient': 1.15, 'aux_load_w': 300.0, 'front_torque_share': 0.0, 'gear_ratio_front': None, 'peak_torque_front_nm': 0.0, 'peak_power_front_w': 0.0, 'gear_ratio_rear': 9.19, 'peak_torque_rear_nm': 360.0, 'peak_power_rear_w': 280000.0, 'peak_power_total_w': 280000.0}


def test_architecture_parameters_unchanged_in_values_and_order():
    now = architecture_parameters("5222211011021")
    assert list(now) == list(SUV_BEFORE)
    for k, v in SUV_BEFORE.items():
        assert now[k] == pytest.approx(v, rel=1e-12), k
        assert type(now[k]) is type(v), k
    assert set(now) == set(units.PARAMETER_LABELS)


def test_surrogate_features_unchanged():
    f = vehicle_features(compose_vehicle("1111100011001"))
    assert set(f) == set(NUMERIC_FEATURES) == set(RWD_FEATURES_BEFORE)
    for k, v in RWD_FEATURES_BEFORE.items():
        if v is None:
            assert math.isnan(f[k]), k
        else:
            assert f[k] == pytest.approx(v, rel=1e-12), k


@pytest.mark.parametrize("code", ["1111111011011", "5222211011021", "8333333022012", "1111100011001"])
def test_the_three_consumers_read_one_definition(code):
    v = compose_vehicle(code)
    vp = vehicle_parameters(v)
    ap = architecture_parameters(code)
    vv = vehicle_values(v)
    vf = vehicle_features(v)
    assert vv == vp
    for k, x in vp.items():
        assert ap[k] == pytest.approx(x, rel=1e-9, nan_ok=True) or (x is None and ap[k] is None), k
        if k in vf:
            assert vf[k] == pytest.approx(np.nan if x is None else float(x), rel=1e-12, nan_ok=True), k
    # no drive on an axle: no gear ratio (None / NaN), zero torque and power
    if v.front.drive is None:
        assert vp["gear_ratio_front"] is None and math.isnan(vf["gear_ratio_front"])
        assert vp["peak_torque_front_nm"] == vp["peak_power_front_w"] == 0.0


def test_aux_load_is_lv_plus_hv_everywhere():
    v = with_overrides(load_vehicle("sedan"), {"auxiliaries.lv_load_w": 250.0, "auxiliaries.hv_load_w": 400.0})
    assert aux_load_w(v) == 650.0
    assert vehicle_parameters(v)["aux_load_w"] == 650.0
    assert vehicle_values(v)["aux_load_w"] == 650.0
    assert vehicle_features(v)["aux_load_w"] == 650.0
    p = get_parameter("aux_load_w")
    assert base_value(p, v) == 650.0
    ch = apply_changes(v, {"aux_load_w": 0.10})
    assert ch.vehicle.auxiliaries.lv_load_w == pytest.approx(275.0)
    assert ch.vehicle.auxiliaries.hv_load_w == pytest.approx(440.0)
    assert ch.applied["aux_load_w"] == pytest.approx(0.10)
    assert aux_load_w(ch.vehicle) == pytest.approx(715.0)
    assert units.unit(p.name) == "W" and p.label == units.label("aux_load_w")


def test_aux_load_applies_when_only_the_hv_side_is_loaded():
    v = with_overrides(load_vehicle("sedan"), {"auxiliaries.lv_load_w": 0.0, "auxiliaries.hv_load_w": 500.0})
    p = get_parameter("aux_load_w")
    assert not_applicable(p, v) is None
    ch = apply_changes(v, {"aux_load_w": -0.2})
    assert aux_load_w(ch.vehicle) == pytest.approx(400.0)
    none = with_overrides(v, {"auxiliaries.hv_load_w": 0.0})
    assert "is 0" in (not_applicable(p, none) or "")


def test_thesis_example_aux_load_is_table25():
    from bevtarget.optimize.rule_based import THESIS_TABLE25, thesis_example_vehicle

    assert aux_load_w(thesis_example_vehicle()) == THESIS_TABLE25["aux_load_w"]
