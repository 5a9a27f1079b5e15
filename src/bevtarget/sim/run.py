"""Python-side drivers of the kernel: drive runs, traces and the energy audit."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from bevtarget.data.cycles import Cycle
from bevtarget.sim import kernel as K
from bevtarget.sim import layout as L
from bevtarget.sim.compile import CompiledVehicle


@dataclass(frozen=True)
class EnergyAudit:
    """Battery chemical energy out = every sink. Values in Wh; residual relative to the gross flow."""

    terms_wh: dict[str, float]
    source_wh: float
    sinks_wh: float

    @property
    def residual_wh(self) -> float:
        return self.source_wh - self.sinks_wh

    @property
    def rel_error(self) -> float:
        gross = max(abs(self.source_wh), sum(abs(v) for v in self.terms_wh.values()) / 2.0, 1e-9)
        return abs(self.residual_wh) / gross


SINKS = ["battery_loss", "inverter_loss", "motor_loss", "transmission_loss", "slip_loss", "friction_brake",
         "aero_drag", "rolling_resistance", "grade", "auxiliaries", "kinetic_change"]


@dataclass(frozen=True)
class Trace:
    """A recorded run: one row per time step plus the final state, one column per channel.

    Attributes
    ----------
    name : str
        Name of the run (``"WLTC"``, ``"WOT 0-300 km/h"``, ...).
    data : numpy.ndarray
        (samples, channels) array, SI units as the channel names state (``time_s`` [s],
        ``speed_mps`` [m/s], ``distance_m`` [m], ``battery_power_w`` [W], ``cell_temp_c``
        [°C], ...); the channels of ``layout.CHANNELS``.
    channels : tuple[str, ...]
        Column names of ``data``.
    labels : dict[str, str]
        Channel -> display label with its unit.

    Examples
    --------
    ``trace["speed_mps"]`` is one channel as an array; ``trace.to_frame()`` a DataFrame with
    one column per channel.
    """

    name: str
    data: np.ndarray
    channels: tuple[str, ...] = tuple(n for n, _ in L.CHANNELS)
    labels: dict[str, str] = field(default_factory=lambda: dict(L.CHANNELS))

    def __getitem__(self, name: str) -> np.ndarray:
        return self.data[:, self.channels.index(name)]

    def to_frame(self) -> pd.DataFrame:
        return pd.DataFrame(self.data, columns=list(self.channels))


@dataclass(frozen=True)
class DriveRun:
    """A drive run: its trace, energy integrals and counters.

    Attributes
    ----------
    trace : Trace
        The recorded channels.
    energy_j : numpy.ndarray
        Energy integrals [J] in the order of ``layout.ENERGY_NAMES``; ``energy_wh(name)`` gives one in Wh.
    counters : numpy.ndarray
        Event counters (e.g. clamped map lookups, ``clamped_lookups``).
    steps : int
        Time steps run [-].
    dt_s : float
        Time step [s].
    """

    trace: Trace
    energy_j: np.ndarray
    counters: np.ndarray
    steps: int
    dt_s: float

    def energy_wh(self, name: str) -> float:
        return float(self.energy_j[L.ENERGY_NAMES.index(name)] / 3600.0)

    def audit(self) -> EnergyAudit:
        terms = {n: self.energy_wh(n) for n in SINKS}
        return EnergyAudit(terms_wh=terms, source_wh=self.energy_wh("battery_chemical"), sinks_wh=sum(terms.values()))

    @property
    def distance_m(self) -> float:
        return float(self.trace["distance_m"][-1])

    @property
    def clamped_lookups(self) -> int:
        return int(self.counters[L.K_CLAMP])


def initial_soc(cv: CompiledVehicle, displayed: float | None) -> float:
    """Absolute SoC from the displayed (usable-window) SoC; None = full (soc_max)."""
    lo, hi = cv.p[L.SOC_MIN], cv.p[L.SOC_MAX]
    if displayed is None:
        return float(hi)
    return float(lo + displayed * (hi - lo))


def displayed_soc(cv: CompiledVehicle, soc: np.ndarray | float) -> np.ndarray | float:
    lo, hi = cv.p[L.SOC_MIN], cv.p[L.SOC_MAX]
    return (np.asarray(soc) - lo) / (hi - lo)


def run_cycle(cv: CompiledVehicle, cycle: Cycle, *, dt_s: float = 1.0, soc_start: float | None = None,
              v0_mps: float | None = None, cell_temp_c: float | None = None, motor_temp_c: float | None = None,
              name: str | None = None, p: np.ndarray | None = None) -> DriveRun:
    """Follow a speed trace with the PI driver."""
    pp = cv.p if p is None else p
    n = int(round(cycle.duration_s / dt_s))
    t_amb = pp[L.T_AMB]
    tc = cv.vehicle.battery.pack.initial_temp_c if cell_temp_c is None else cell_temp_c
    tc = t_amb if tc is None else tc
    tm = pp[L.EDU_T] if motor_temp_c is None else motor_temp_c
    v0 = float(cycle.speed_mps[0]) if v0_mps is None else v0_mps
    tr, en, cnt, done = K.simulate(pp, cv.maps, K.MODE_TRACE, cycle.time_s - cycle.time_s[0], cycle.speed_mps,
                                   cycle.grade, dt_s, n, v0, initial_soc(cv, soc_start), tc, tm, 0.0, 0.0, 1)
    return DriveRun(Trace(name or cycle.name, tr), en, cnt, done, dt_s)


def run_wot(cv: CompiledVehicle, *, v0_mps: float = 0.0, stop_speed_mps: float = 1e9, stop_distance_m: float = 0.0,
            dt_s: float = 0.01, max_time_s: float = 120.0, soc_start: float | None = None,
            cell_temp_c: float | None = None, grade: float = 0.0, name: str = "WOT",
            p: np.ndarray | None = None) -> DriveRun:
    """Wide-open throttle from v0 until both stop conditions hold (or the car stops accelerating)."""
    pp = cv.p if p is None else p
    t_amb = pp[L.T_AMB]
    tc = t_amb if cell_temp_c is None else cell_temp_c
    n = int(round(max_time_s / dt_s))
    dummy = np.zeros(2)
    tr, en, cnt, done = K.simulate(pp, cv.maps, K.MODE_WOT, dummy, dummy, np.array([grade, grade]), dt_s, n, v0_mps,
                                   initial_soc(cv, soc_start), tc, pp[L.EDU_T], stop_speed_mps, stop_distance_m, 1)
    return DriveRun(Trace(name, tr), en, cnt, done, dt_s)


def crossing_time(t: np.ndarray, y: np.ndarray, level: float) -> float | None:
    """First time y reaches ``level`` (linear interpolation); None if never."""
    idx = np.nonzero(y >= level)[0]
    if idx.size == 0:
        return None
    i = int(idx[0])
    if i == 0:
        return float(t[0])
    y0, y1 = y[i - 1], y[i]
    return float(t[i - 1] + (level - y0) / (y1 - y0) * (t[i] - t[i - 1]))


def moving_average_max(t: np.ndarray, y: np.ndarray, window_s: float) -> float:
    """Largest mean of y over any window of ``window_s`` (uniform steps)."""
    if t.size < 2:
        return float(y.max()) if y.size else 0.0
    dt = float(t[1] - t[0])
    n = max(int(round(window_s / dt)), 1)
    if y.size < n:
        return float(y.mean())
    c = np.concatenate([[0.0], np.cumsum(y)])
    return float(((c[n:] - c[:-n]) / n).max())
