"""Drive cycles.

WLTC class 3b: UN GTR No. 15 Annex 1 / Regulation (EU) 2017/1151 Sub-Annex 1; 1 Hz,
0-1800 s, speed in km/h with one decimal. Checksum: the sum of the speed samples is
83758.6 km/h; distance about 23.27 km; maximum 131.3 km/h.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from importlib import resources

import numpy as np

from bevtarget.errors import InputError

WLTC_CHECKSUM_KMH = 83758.6
WLTC_PHASES_S = {"low": (0, 589), "medium": (589, 1022), "high": (1022, 1477), "extra_high": (1477, 1800)}


@dataclass(frozen=True)
class Cycle:
    """A speed trace to follow.

    Attributes
    ----------
    name : str
        Name of the cycle.
    time_s : numpy.ndarray
        Sample times [s], strictly increasing; linear in between.
    speed_mps : numpy.ndarray
        Target speed at each time [m/s].
    grade : numpy.ndarray
        Road grade at each time [-] (tan of the slope angle, positive uphill).
    """

    name: str
    time_s: np.ndarray
    speed_mps: np.ndarray
    grade: np.ndarray  # tan(theta), positive uphill

    @property
    def duration_s(self) -> float:
        return float(self.time_s[-1] - self.time_s[0])

    @property
    def distance_m(self) -> float:
        return float(np.trapezoid(self.speed_mps, self.time_s))


@functools.lru_cache(maxsize=1)
def wltc_class3b() -> Cycle:
    """The WLTC class 3b (UN GTR No. 15 Annex 1), 1 Hz, 0-1800 s, flat.

    Returns
    -------
    Cycle
        1801 samples, speed in m/s (the regulation's km/h / 3.6), about 23.27 km; phases in
        ``WLTC_PHASES_S`` [s].
    """
    with resources.files("bevtarget.data").joinpath("wltc_class3b.csv").open() as fh:
        data = np.loadtxt(fh, delimiter=",", skiprows=1)
    t, v = data[:, 0], data[:, 1] / 3.6
    return Cycle("WLTC class 3b", t, v, np.zeros_like(t))


def constant_speed(speed_mps: float, duration_s: float, grade: float = 0.0, name: str = "constant speed") -> Cycle:
    """A constant speed on a constant grade.

    Parameters
    ----------
    speed_mps : float
        Speed [m/s] (150 km/h = 150 / 3.6).
    duration_s : float
        Length [s].
    grade : float, default 0.0
        Road grade [-] (tan of the slope angle, positive uphill).
    name : str
        Name of the cycle.

    Returns
    -------
    Cycle
    """
    t = np.array([0.0, duration_s])
    return Cycle(name, t, np.full(2, speed_mps), np.full(2, grade))


def from_arrays(name: str, time_s, speed_mps, grade=None) -> Cycle:
    """A cycle from arrays (e.g. a measured speed trace).

    Parameters
    ----------
    name : str
        Name of the cycle.
    time_s : array_like
        Times [s], 1-D, strictly increasing, at least 2 samples.
    speed_mps : array_like
        Speed at each time [m/s], >= 0.
    grade : array_like, optional
        Road grade at each time [-] (tan of the slope angle, positive uphill); default flat.

    Returns
    -------
    Cycle

    Raises
    ------
    InputError
        Arrays of different lengths, time not increasing, or a negative speed (a ``ValueError``).
    """
    t = np.asarray(time_s, float)
    v = np.asarray(speed_mps, float)
    g = np.zeros_like(t) if grade is None else np.asarray(grade, float)
    if t.ndim != 1 or t.shape != v.shape or t.shape != g.shape or t.size < 2:
        raise InputError([f"cycle '{name}': time_s, speed_mps and grade must be 1-D arrays of one length >= 2"])
    if np.any(np.diff(t) <= 0):
        raise InputError([f"cycle '{name}': time_s must be strictly increasing"])
    if np.any(v < 0):
        raise InputError([f"cycle '{name}': speed_mps must be >= 0"])
    return Cycle(name, t, v, g)
