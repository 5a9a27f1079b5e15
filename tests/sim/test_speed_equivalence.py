"""The shortcuts of task "speed" (issue 11 speed goal) give exactly what the long way gives.

Each shortcut is held bit for bit against the computation it replaces: compact traces against the
full trace of the same run, the compiled running energy sums against numpy's cumsum, the GTR 15
band computed once against the two functions that each computed it, the cached audit error
against its formula. (The whole status of seven cars was compared bit for bit when the shortcuts
went in; tests/test_golden.py holds every figure.)
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from bevtarget.data.cycles import Cycle, constant_speed, wltc_class3b
from bevtarget.procedures import depletion, gate, wltp
from bevtarget.procedures.base import as_compiled
from bevtarget.sim import kernel as K
from bevtarget.sim import layout as L
from bevtarget.sim import memory
from bevtarget.sim.run import run_cycle


@pytest.fixture(scope="module")
def sedan():
    return as_compiled("sedan")


@pytest.mark.parametrize("ref", ["sedan", "8333333022022", "5111100024001"])
def test_compact_trace_is_the_full_trace_columns(ref: str):
    cv = as_compiled(ref)
    for cyc, dt in ((wltc_class3b(), 1.0), (constant_speed(50 / 3.6, 600.0, 0.08), 2.0)):
        full = run_cycle(cv, cyc, dt_s=dt, soc_start=0.7)
        comp = run_cycle(cv, cyc, dt_s=dt, soc_start=0.7, compact=True)
        assert comp.trace.channels == K.COMPACT_CHANNEL_NAMES
        assert comp.trace.data.shape == (full.trace.data.shape[0], len(K.COMPACT_CHANNEL_NAMES))
        for ch in K.COMPACT_CHANNEL_NAMES:
            assert np.array_equal(comp.trace[ch], full.trace[ch]), ch
        assert np.array_equal(comp.energy_j, full.energy_j)
        assert np.array_equal(comp.counters, full.counters)
        assert comp.steps == full.steps
        assert set(comp.trace.labels) == set(K.COMPACT_CHANNEL_NAMES)


def test_cumulative_energy_equals_numpy_cumsum(sedan):
    ds, _ = wltp.dynamic_segment()
    tr = run_cycle(sedan, ds).trace
    for dt in (1.0, 10.0, 0.37):
        p_term = tr.steps("battery_power_w")
        p_chem = p_term + tr.steps("battery_loss_w")
        z = np.zeros(1)
        want_t = np.concatenate([z, np.cumsum(p_term)]) * dt / 3600.0
        want_c = np.concatenate([z, np.cumsum(p_chem)]) * dt / 3600.0
        got_t, got_c = depletion._cumulative(tr, dt)
        assert np.array_equal(got_t, want_t) and np.array_equal(got_c, want_c)


def _traces(rng, n):
    t = np.arange(n, dtype=float)
    ref = np.clip(np.cumsum(rng.normal(0.0, 1.0, n)), 0.0, None) / 3.6 * 4.0
    v = ref.copy()
    for _ in range(3):  # out-of-band stretches, some starting at a drive limit
        a = int(rng.integers(0, n - 5))
        v[a:a + int(rng.integers(1, 5))] -= rng.uniform(1.0, 3.0)
    v = np.clip(v, 0.0, None)
    lim = rng.integers(0, 6, n).astype(float)
    return t, v, ref, lim


@pytest.mark.parametrize("seed", range(12))
def test_follow_excursion_equals_the_two_calls(seed: int):
    rng = np.random.default_rng(seed)
    t, v, ref, lim = _traces(rng, int(rng.integers(3, 400)))
    want = gate.band_excursion_kmh(t, v, ref, excused=gate.insufficient_power_excused(t, v, ref, lim))
    assert gate.follow_excursion_kmh(t, v, ref, lim) == want
    assert gate.follow_excursion_kmh(t, v, ref) == gate.band_excursion_kmh(t, v, ref)
    v_bad = v.copy()
    v_bad[1] = np.nan  # a failed run: infinite excursion, as band_excursion_kmh says
    assert gate.follow_excursion_kmh(t, v_bad, ref, lim) == gate.band_excursion_kmh(t, v_bad, ref, excused=None)


def test_audit_error_cached_equals_formula(sedan):
    a = run_cycle(sedan, wltc_class3b()).audit()
    gross = max(abs(a.source_wh), sum(abs(x) for x in a.terms_wh.values()) / 2.0, 1e-9)
    assert a.rel_error == abs(a.source_wh - a.sinks_wh) / gross
    assert vars(a)["rel_error"] == a.rel_error  # kept on the audit after the first read


def test_recharge_key_follows_maps_and_state(sedan):
    k1 = depletion._recharge_key(sedan, 0.2, 10.0)
    assert depletion._recharge_key(sedan, 0.2, 10.0) == k1
    assert depletion._recharge_key(sedan, 0.21, 10.0) != k1
    other = as_compiled("8333333022022")
    assert depletion._recharge_key(other, 0.2, 10.0) != k1


def test_ramps_are_shared_and_unchanged():
    r1 = depletion._ramp(0.0, 100 / 3.6)
    assert depletion._ramp(0.0, 100 / 3.6) is r1
    assert r1.speed_mps[0] == 0.0 and r1.speed_mps[-1] == pytest.approx(100 / 3.6)
    assert np.all(np.diff(r1.speed_mps) <= depletion.RAMP_ACCEL_MPS2 + 1e-12)


def test_tune_allocator_is_idempotent():
    first = memory.tune_allocator()
    assert memory.tune_allocator() is first


# ---- kernel shortcuts of the second speed pass (issue 11 sedan budget) --------------------------------


def _uncollapsed(maps):
    """The cell maps as the generated 2 x 2 constant maps they were before ``compile_vehicle`` collapsed them."""
    sx, sy = np.array([0.0, 1.0]), np.array([-20.0, 60.0])
    return maps._replace(tau_soc=sx, tau_temp=sy, tau1=np.full((2, 2), maps.tau1[0, 0]),
                         r2_soc=sx, r2_temp=sy, r2=np.full((2, 2), maps.r2[0, 0]),
                         tau2_soc=sx, tau2_temp=sy, tau2=np.full((2, 2), maps.tau2[0, 0]))


def test_constant_cell_maps_are_read_without_a_lookup(sedan):
    """A map with one value everywhere is stored 1 x 1 and read as that value: what the bilinear lookup
    of the 2 x 2 map gives (to rounding), and the same run."""
    m = sedan.maps
    assert m.tau1.shape == (1, 1) and m.r2.shape == (1, 1) and m.tau2.shape == (1, 1)
    assert m.r0.shape[0] > 1  # a real map stays a map
    full = _uncollapsed(m)
    for soc in (0.05, 0.5, 0.97):
        for tc in (-25.0, 10.0, 45.0):  # -25 °C: outside the generated axes (clamped, same value)
            a = K.cell_state(m, soc, tc, np.zeros(1, np.int64))
            b = K.cell_state(full, soc, tc, np.zeros(1, np.int64))
            assert a == pytest.approx(b, rel=1e-15, abs=0.0)
    r1 = run_cycle(sedan, wltc_class3b())
    r2 = run_cycle(dataclasses.replace(sedan, maps=full), wltc_class3b())
    np.testing.assert_allclose(r1.energy_j, r2.energy_j, rtol=1e-12, atol=1e-6)
    np.testing.assert_allclose(r1.trace["soc"], r2.trace["soc"], rtol=1e-13, atol=0.0)


@pytest.mark.parametrize("grade", [0.0, 0.05, -0.12, 0.4])
def test_slope_forms_agree(sedan, grade: float):
    """road_loads / normal_loads / capability from (cos, sin) are the grade forms, bit for bit."""
    p, cs = sedan.p, K._slope(grade)
    for v in (0.0, 5.0, 30.0):
        assert K.road_loads(p, v, grade) == K.road_loads_cs(p, v, *cs)
        assert K.normal_loads(p, grade, 1.5, 200.0) == K.normal_loads_cs(p, *cs, 1.5, 200.0)
        a = K.capability(p, sedan.maps, v, grade, 0.5, 0.8, 25.0, 0.0, 40.0, 40.0, 0.0, 0.0, np.zeros(1, np.int64))
        b = K.capability_cs(p, sedan.maps, v, *cs, 0.5, 0.8, 25.0, 0.0, 40.0, 40.0, 0.0, 0.0,
                            np.zeros(1, np.int64))
        assert tuple(a) == tuple(b)


def test_grade_changes_within_a_run_are_followed(sedan):
    """The kernel takes the slope's trigonometry once per grade: a hold that is flat, then climbs 6 % for
    200 s, then flat again does the climbing work of exactly those 200 s (m g sin(atan 0.06) v t)."""
    v = 50 / 3.6
    t = np.arange(0.0, 601.0)
    g = np.where((t >= 200.0) & (t < 400.0), 0.06, 0.0)
    cyc = Cycle("flat-climb-flat", t, np.full(t.shape, v), g)
    r = run_cycle(sedan, cyc, v0_mps=v)
    want_wh = sedan.p[L.MASS_TEST] * 9.80665 * np.sin(np.arctan(0.06)) * v * 200.0 / 3600.0
    assert r.energy_wh("grade") == pytest.approx(want_wh, rel=2e-3)
    flat = run_cycle(sedan, constant_speed(v, 600.0), v0_mps=v)
    assert flat.energy_wh("grade") == 0.0
