"""Type-approval range tests: WLTP shortened test procedure (STP) and EPA multi-cycle test (MCT).

Invariants (energy audit of every segment, usable energy at the terminals below the chemical
usable energy, break-off at the bottom of the usable window), the regulations' formulas
checked against hand calculations (test mass, K weighting, 0.7 adjustment, 55/45 weighting),
and the physics signs (a heavier car has less range; a car that cannot follow the cycle gets
no range).
"""

from __future__ import annotations

import pytest

from bevtarget.errors import InputError
from bevtarget.loader import load_vehicle
from bevtarget.procedures import epa, wltp
from bevtarget.procedures.depletion import at_test_mass
from bevtarget.sim import layout as L
from bevtarget.sim.compile import compile_vehicle
from bevtarget.vehicle.load import with_overrides


@pytest.fixture(scope="module")
def sedan():
    return compile_vehicle(load_vehicle("sedan"))


@pytest.fixture(scope="module")
def stp(sedan):
    return wltp.run(sedan)


@pytest.fixture(scope="module")
def mct(sedan):
    return epa.run(sedan)


def test_wltp_test_mass_formula():
    """Class 3: TM = MRO + MO + 25 kg + 0.15 (LM - MRO - MO - 25 kg), MRO = curb + 75 kg."""
    v = with_overrides(load_vehicle("sedan"), {"body.max_laden_mass_kg": 2600.0, "body.optional_equipment_mass_kg": 20.0})
    tm, basis = wltp.wltp_test_mass(v)
    mro = 2000.0 + 75.0
    assert tm == pytest.approx(mro + 20 + 25 + 0.15 * (2600 - mro - 20 - 25))
    assert "2600" in basis
    tm0, basis0 = wltp.wltp_test_mass(load_vehicle("sedan"))
    assert tm0 == pytest.approx(2075 + 25 + 0.15 * 450) and "estimate" in basis0


def test_max_laden_mass_below_running_order_is_refused():
    with pytest.raises(InputError, match="max_laden_mass_kg"):
        with_overrides(load_vehicle("sedan"), {"body.max_laden_mass_kg": 2050.0})


def test_stp_audits_close_and_break_off_at_window_bottom(sedan, stp):
    assert stp.max_audit_error < 1e-3
    assert set(stp.audits) >= {"wltp_DS1", "wltp_CSSM", "wltp_DS2", "wltp_CSSE", "wltp_recharge"}
    # UBE measured at the terminals: below the chemical usable energy by the battery's losses
    ube = stp.figures["wltp_usable_energy_kwh"] * 1000.0
    cvt = at_test_mass(sedan, stp.figures["wltp_test_mass_kg"])
    assert 0.95 * cvt.usable_energy_wh < ube < cvt.usable_energy_wh


def test_stp_range_is_ube_over_weighted_consumption(stp):
    f = stp.figures
    assert f["wltp_range_km"] * f["wltp_consumption_battery_wh_per_km"] == pytest.approx(
        f["wltp_usable_energy_kwh"] * 1000.0, rel=1e-9)
    k1 = stp.info["k1"]
    assert 0.0 < k1 < 0.2  # DS1's WLTC draws a small share of the window
    # grid consumption: mains energy of the recharge over the range; charging costs energy
    assert f["wltp_consumption_grid_wh_per_km"] == pytest.approx(
        stp.info["recharge_grid_energy_kwh"] * 1000.0 / f["wltp_range_km"], rel=1e-9)
    assert f["wltp_consumption_grid_wh_per_km"] > f["wltp_consumption_battery_wh_per_km"]
    # the city cycle (Low + Medium) is more frugal than the whole WLTC
    assert f["wltp_city_range_km"] > f["wltp_range_km"]


def test_stp_segments_cover_the_range(stp):
    seg = stp.info["segments"]
    assert list(seg) == ["DS1", "CSSM", "DS2", "CSSE"]
    total = sum(s["terminal_energy_kwh"] for s in seg.values())
    assert total == pytest.approx(stp.figures["wltp_usable_energy_kwh"], rel=1e-12)
    assert seg["DS1"]["distance_km"] == pytest.approx(seg["DS2"]["distance_km"], rel=1e-6)


def test_heavier_car_has_less_wltp_range(sedan, stp):
    heavy = compile_vehicle(with_overrides(sedan.vehicle, {"body.curb_mass_kg": 2300.0}))
    r = wltp.run(heavy)
    assert r.figures["wltp_test_mass_kg"] == pytest.approx(stp.figures["wltp_test_mass_kg"] + 300.0)
    assert r.figures["wltp_range_km"] < stp.figures["wltp_range_km"]


def test_car_that_cannot_follow_the_cycle_gets_no_range(sedan):
    weak = with_overrides(sedan.vehicle, {"front.drive.motor.peak_power_w": 12000.0,
                                          "rear.drive.motor.peak_power_w": 12000.0})
    r = wltp.run(compile_vehicle(weak))
    assert r.figures["wltp_range_km"] is None
    assert "does not follow" in r.reasons["wltp_range_km"]
    e = epa.run(compile_vehicle(weak))
    assert e.figures["epa_range_km"] is None and "does not follow" in e.reasons["epa_range_km"]


def test_epa_label_formulas(mct):
    f, info = mct.figures, mct.info
    assert mct.max_audit_error < 1e-3
    assert f["epa_city_range_km"] == pytest.approx(0.7 * info["unadjusted_city_range_km"], rel=1e-12)
    assert f["epa_highway_range_km"] == pytest.approx(0.7 * info["unadjusted_highway_range_km"], rel=1e-12)
    assert f["epa_range_km"] == pytest.approx(0.55 * f["epa_city_range_km"] + 0.45 * f["epa_highway_range_km"])
    # adjusted label consumption x adjusted range = the mains energy of the recharge
    ratio = info["recharge_grid_energy_kwh"] / info["usable_energy_kwh"]
    assert f["epa_city_consumption_grid_wh_per_km"] * f["epa_city_range_km"] == pytest.approx(
        ratio * info["usable_energy_kwh"] * 1000.0, rel=1e-9)
    assert list(info["segments"]) == ["UDDS1-HWFET1-UDDS2", "CSC_M", "UDDS3-HWFET2-UDDS4", "CSC_E"]


def test_epa_label_range_below_wltp_range(stp, mct):
    """The 0.7 adjustment puts the label range well below the WLTP figure (on real cars the EPA
    range is typically 15-25 % below WLTP's)."""
    assert mct.figures["epa_range_km"] < 0.9 * stp.figures["wltp_range_km"]


def test_start_state_is_full(sedan):
    from bevtarget.procedures.depletion import start_state

    s = start_state(sedan)
    assert s.soc == pytest.approx(sedan.p[L.SOC_MAX])
