"""The WLTC class 3b trace: checksum and facts of UN GTR No. 15 / Reg. (EU) 2017/1151 Sub-Annex 1."""

import numpy as np
import pytest

from bevtarget.data.cycles import WLTC_CHECKSUM_KMH, from_arrays, wltc_class3b


def test_wltc_checksum_and_facts():
    c = wltc_class3b()
    assert c.time_s.size == 1801
    assert c.time_s[0] == 0 and c.time_s[-1] == 1800
    # regulation checksum: sum of the 1 Hz speed samples, km/h, one decimal each
    assert np.round(c.speed_mps * 3.6, 1).sum() == pytest.approx(WLTC_CHECKSUM_KMH, abs=0.05)
    assert c.speed_mps.max() * 3.6 == pytest.approx(131.3, abs=0.05)
    # distance about 23.27 km (GTR 15: 23 266 m for class 3b)
    assert c.distance_m == pytest.approx(23266, rel=2e-3)


def test_from_arrays_rejects_bad_input():
    with pytest.raises(ValueError, match="strictly increasing"):
        from_arrays("x", [0, 1, 1], [0, 1, 2])
    with pytest.raises(ValueError, match=">= 0"):
        from_arrays("x", [0, 1, 2], [0, -1, 2])


@pytest.mark.parametrize(("fn", "checksum", "duration_s", "distance_mi", "vmax_mph"), [
    ("udds", "UDDS_CHECKSUM_MPH", 1369, 7.45, 56.7),
    ("hwfet", "HWFET_CHECKSUM_MPH", 765, 10.26, 59.9),
])
def test_epa_cycles_checksum_and_facts(fn, checksum, duration_s, distance_mi, vmax_mph):
    """40 CFR 86 Appendix I: UDDS 1369 s, 7.45 mi, max 56.7 mph; HWFET 765 s, 10.26 mi, max 59.9 mph."""
    from bevtarget.data import cycles

    c = getattr(cycles, fn)()
    assert c.time_s[0] == 0 and c.time_s[-1] == duration_s and c.time_s.size == duration_s + 1
    mph = c.speed_mps / cycles.MPH_TO_MPS
    assert np.round(mph, 1).sum() == pytest.approx(getattr(cycles, checksum), abs=0.05)
    assert mph.max() == pytest.approx(vmax_mph, abs=0.05)
    assert c.distance_m / 1609.344 == pytest.approx(distance_mi, abs=0.006)
    assert c.speed_mps[0] == 0 and c.speed_mps[-1] == 0


def test_wltc_city_and_concatenation():
    from bevtarget.data.cycles import concatenate, wltc_city

    city = wltc_city()
    assert city.time_s[-1] == 1022 and city.speed_mps[-1] == 0
    w = wltc_class3b()
    ds = concatenate("DS", w, city)
    assert ds.duration_s == pytest.approx(1800 + 1022)
    assert ds.distance_m == pytest.approx(w.distance_m + city.distance_m, rel=1e-12)
    assert np.all(np.diff(ds.time_s) > 0)
