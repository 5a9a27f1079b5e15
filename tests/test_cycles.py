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
