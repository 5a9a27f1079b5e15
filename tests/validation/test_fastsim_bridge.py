"""bevtarget vs FASTSim 3.1 on FASTSim's shipped BEVs (docs/VALIDATION.md §1).

FASTSim is the optional extra ``pip install -e .[compare]`` (fastsim==3.1.0); without it
this module is skipped. Bounds are regression guards from the measured differences
(``python bench/fastsim_compare.py``): largest |difference| of the consumption at the
battery over 4 vehicles x 3 cycles 7.5 % (bound 8.5 %); with the ablation L3 (no rotor
inertia or gear drag, FASTSim's efficiency curve, start at 90 % SoC) 3.5 % (bound 4.5 %).
"""

from __future__ import annotations

import numpy as np
import pytest

fastsim = pytest.importorskip(
    "fastsim", reason="FASTSim is an optional extra (pip install -e .[compare], fastsim==3.1.0); not installed")

from bevtarget.data.cycles import wltc_class3b  # noqa: E402
from bevtarget.sim.compile import compile_vehicle  # noqa: E402
from bevtarget.validation import fastsim_bridge as fb  # noqa: E402

DIFF_BOUND_PCT = 8.5
DIFF_BOUND_L3_PCT = 4.5


@pytest.fixture(scope="module")
def fsvs():
    return {r: fb.fastsim_vehicle_dict(r) for r in fb.FASTSIM_BEVS}


@pytest.fixture(scope="module")
def cycles():
    w = wltc_class3b()
    return {"UDDS": (fb.cycle_from_fastsim("udds.csv"), fastsim.Cycle.from_resource("udds.csv")),
            "HWFET": (fb.cycle_from_fastsim("hwfet.csv"), fastsim.Cycle.from_resource("hwfet.csv")),
            "WLTC": (w, fb.cycle_to_fastsim(w))}


@pytest.fixture(scope="module")
def runs(fsvs, cycles):
    out = {}
    for res, d in fsvs.items():
        v = fb.vehicle_from_fastsim(res, d)
        l2 = fb.fastsim_like(v, res, d, level=2)
        for cname, (bc, fc) in cycles.items():
            out[res, cname] = (fb.run_fastsim(res, fc), fb.run_bevtarget(v, bc), fb.run_bevtarget(l2, bc, soc_start=0.9))
    return out


def test_version_and_resources():
    assert fastsim.__version__ == fb.FASTSIM_VERSION
    names = {str(p) for p in fastsim.Vehicle.list_resources()}
    assert set(fb.FASTSIM_BEVS) <= names


def test_mapping_reproduces_fastsim_inputs(fsvs):
    for res, d in fsvs.items():
        v = fb.vehicle_from_fastsim(res, d)
        cv = compile_vehicle(v)
        ch = d["chassis"]
        bev = d["pt_type"]["BEV"]
        b = v.body
        assert b.curb_mass_kg + b.driver_mass_kg + b.payload_kg == pytest.approx(d["mass_kilograms"])
        assert b.drag_coefficient * b.frontal_area_m2 == pytest.approx(ch["drag_coef"] * ch["frontal_area_square_meters"])
        axle = v.front if ch["drive_type"] == "FWD" else v.rear
        assert axle.tire.rolling_radius_m == pytest.approx(ch["wheel_radius_meters"])
        assert axle.tire.rolling_resistance_kg_per_t == pytest.approx(1000 * ch["wheel_rr_coef"])
        assert axle.drive.motor.peak_power_w == pytest.approx(bev["em"]["pwr_out_max_watts"])
        _, eff, _ = fb.em_efficiency_curve(bev["em"])
        assert axle.drive.motor.peak_efficiency * axle.drive.inverter.peak_efficiency == pytest.approx(eff.max())
        e_usable = bev["res"]["energy_capacity_joules"] / 3600 * (bev["res"]["max_soc"] - bev["res"]["min_soc"])
        assert cv.usable_energy_wh == pytest.approx(e_usable, rel=1e-6)
        assert v.auxiliaries.hv_load_w == d["pwr_aux_base_watts"]
        assert v.auxiliaries.lv_load_w == 0 and v.thermal.pump_power_w == 0


def test_cycle_round_trip(cycles):
    w, fw = cycles["WLTC"]
    back = fw.to_dict()
    assert np.allclose(back["time_seconds"], w.time_s) and np.allclose(back["speed_meters_per_second"], w.speed_mps)
    udds, fudds = cycles["UDDS"]
    assert udds.distance_m == pytest.approx(fudds.to_dict()["dist_meters"][-1], rel=1e-3)


def test_same_road_load_and_distance(runs):
    """Same inputs, same road: distance within 0.05 %, aero drag and rolling energy within 0.5 %
    (drag with FASTSim's effective air density, see fastsim_bridge.FASTSIM_AIR_DENSITY_KG_PER_M3)."""
    for (res, cname), (f, b, _) in runs.items():
        assert b["distance_km"] == pytest.approx(f["distance_km"], rel=5e-4), (res, cname)
        for term in ("aero_drag", "rolling_resistance"):
            assert b["breakdown_wh_per_km"][term] == pytest.approx(f["breakdown_wh_per_km"][term], rel=5e-3), (
                res, cname, term)


def test_consumption_side_by_side_within_bounds(runs):
    worst = 0.0
    worst_l3 = 0.0
    for (res, cname), (f, b, b3) in runs.items():
        d = 100 * (b["chemical_wh_per_km"] / f["chemical_wh_per_km"] - 1)
        d3 = 100 * (b3["chemical_wh_per_km"] / f["chemical_wh_per_km"] - 1)
        assert abs(d) <= DIFF_BOUND_PCT, f"{res} {cname}: {d:+.1f} %"
        assert abs(d3) <= DIFF_BOUND_L3_PCT, f"{res} {cname} (L3): {d3:+.1f} %"
        assert b["audit_rel_error"] < 1e-3
        worst, worst_l3 = max(worst, abs(d)), max(worst_l3, abs(d3))
    assert worst_l3 < worst  # removing the modelled differences brings the tools together
