"""Thesis reference vehicles (spec Table 13) side by side with bevtarget (docs/VALIDATION.md §3).

Reference: the thesis's Table 13 (``../shared/spec/thesis.md`` section 3.4), copied into
``bevtarget.validation.thesis.TABLE13``. Two kinds of checks:

* figures VALIDATION §3 calls close are within a stated tolerance of the table;
* for each large difference, the mechanism §3 gives for it holds in the simulation
  (a speed limit, a battery limit), so the explanation cannot silently go stale.

Tolerances are set at the measured difference plus a margin (measured with
``python bench/thesis_table13.py``; values in the comments).
"""

from __future__ import annotations

import math

import pytest

from bevtarget.sim import layout as L
from bevtarget.sim.compile import compile_vehicle
from bevtarget.validation import thesis as th


@pytest.fixture(scope="module")
def cases():
    return {c.key: c for c in th.compare_table13()}


def _speed_limit_kmh(case, axle: str) -> float:
    """Vehicle speed at the transmission/motor speed limit of one axle [km/h]."""
    veh = case.vehicle
    ax = veh.front if axle == "front" else veh.rear
    cv = compile_vehicle(veh)
    r = cv.p[(L.AX_F if axle == "front" else L.AX_R) + L.A_R]
    rpm = min(ax.drive.motor.max_speed_rpm, ax.drive.transmission.max_input_speed_rpm)
    return rpm * 2.0 * math.pi / 60.0 / ax.drive.transmission.ratio * r * 3.6


@pytest.mark.parametrize(
    "case, figure, tol_pct",
    [
        # example sedan (Table 13 column 1 with its 2000 kg): measured -4.0, +3.8, +2.9, +0.8, -0.0 %
        ("sedan", "wltc_consumption_battery_wh_per_km", 8.0),
        ("sedan", "wltc_range_km", 8.0),
        ("sedan", "cs150_range_km", 8.0),
        ("sedan", "quarter_mile_exit_speed_kmh", 3.0),
        ("sedan", "usable_energy_kwh", 1.0),  # the usable window was set for this value
        ("sedan", "quarter_mile_s", 8.0),  # measured -5.1 %
        # catalog compositions: consumption measured -8.3, +1.5, +11.6 %; range +8.8, +2.6, -6.9 %
        ("1111111011011", "wltc_consumption_battery_wh_per_km", 12.0),
        ("5222211011021", "wltc_consumption_battery_wh_per_km", 5.0),
        ("8333333022012", "wltc_consumption_battery_wh_per_km", 15.0),
        ("1111111011011", "wltc_range_km", 12.0),
        ("5222211011021", "wltc_range_km", 6.0),
        ("8333333022012", "wltc_range_km", 10.0),
        ("5222211011021", "usable_energy_kwh", 5.0),  # measured +4.1 %
        ("8333333022012", "usable_energy_kwh", 5.0),  # measured +4.1 %
    ],
)
def test_close_figures_within_tolerance(cases, case, figure, tol_pct):
    row = cases[case].row(figure)
    assert row.ours is not None, f"{case} {figure}: {row.reason}"
    assert abs(row.diff_pct) <= tol_pct, f"{case} {figure}: {row.ours:.3f} vs Table 13 {row.thesis} ({row.diff_pct:+.1f} %)"


def test_front_torque_share_follows_the_table(cases):
    """The VCU's WLTC front share equals the Table 13 split (fixed split of the architecture)."""
    for key in ("sedan", "1111111011011", "5222211011021"):
        r = cases[key].row("wltc_front_torque_share")
        assert r.ours == pytest.approx(r.thesis, abs=0.01), key


def test_sedan_top_speed_is_its_transmission_speed_limit(cases):
    """§3: the sedan tops out where transmission 1's 17 000 rpm input limit puts it (203 km/h), not
    at the table's 266 km/h, which would need ~22 400 rpm."""
    for key in ("sedan", "1111111011011"):
        c = cases[key]
        assert c.top_speed_limiter == "motor or transmission speed"
        lim = min(_speed_limit_kmh(c, "front"), _speed_limit_kmh(c, "rear"))
        assert c.status.figures["top_speed_kmh"] == pytest.approx(lim, rel=0.01)
        ax = c.vehicle.front
        rpm_needed = 266 / 3.6 / compile_vehicle(c.vehicle).p[L.AX_F + L.A_R] * ax.drive.transmission.ratio * 60 / (2 * math.pi)
        assert rpm_needed > 1.25 * ax.drive.transmission.max_input_speed_rpm


def test_suv_is_battery_limited(cases):
    """§3: the SUV's LG M50-class pack (datasheet 7.3 A continuous) limits power: the top speed is set
    by the battery, below the speed limits, and the acceleration is far slower than the table."""
    c = cases["5222211011021"]
    assert c.top_speed_limiter == "battery power (BMS)"
    top = c.status.figures["top_speed_kmh"]
    assert top < min(_speed_limit_kmh(c, "front"), _speed_limit_kmh(c, "rear"))
    assert c.row("t_0_100kmh_s").diff_pct > 30
    assert c.row("t_0_200kmh_s").ours is None and "not reached" in c.row("t_0_200kmh_s").reason


def test_sport_rear_axle_speed_limit_explains_slow_0_200(cases):
    """§3: the sport car's rear transmission (ratio 13.645, 14 000 rpm) reaches its limit near
    128 km/h; above it only the front drives, so 0-200 km/h is much slower than the table."""
    c = cases["8333333022012"]
    v_rear = _speed_limit_kmh(c, "rear")
    assert 120 < v_rear < 135
    assert c.row("t_0_200kmh_s").ours > 1.5 * c.row("t_0_200kmh_s").thesis
    assert c.status.figures["top_speed_kmh"] > v_rear  # the front axle alone goes on


def test_every_procedure_closes_its_energy_audit(cases):
    for key, c in cases.items():
        assert c.status.figures["energy_audit_max_rel_error"] < 1e-3, key
