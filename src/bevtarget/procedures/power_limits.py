"""Battery peak tests at 35 °C: a wide-open-throttle run from standstill with the cells
and the ambient at 35 °C, from a displayed SoC (default 50 %, the usual reference
point of pulse-power tests such as the USABC HPPC).

Figures: the largest 3-s mean of pack terminal power and current, the lowest pack
voltage during the run, the largest 3-s mean of the motors' shaft power.
"""

from __future__ import annotations

from dataclasses import dataclass

from bevtarget.procedures.base import Result, VehicleLike, as_compiled, procedure_doc
from bevtarget.sim import layout as L
from bevtarget.sim.run import moving_average_max, run_wot


@dataclass(frozen=True)
class Settings:
    """Settings of the battery peak test.

    Attributes
    ----------
    temp_c : float
        Cell and ambient temperature [°C].
    soc_start : float
        Displayed state of charge at the start [-] (0 = ``soc_min``, 1 = ``soc_max``).
    window_s : float
        Averaging window of the peak figures [s].
    duration_s : float
        Length of the wide-open-throttle run [s].
    dt_s : float
        Time step [s].
    """
    temp_c: float = 35.0
    soc_start: float = 0.5
    window_s: float = 3.0
    duration_s: float = 15.0
    dt_s: float = 0.02  # 3-s windows: 150 steps each


@procedure_doc(settings="Temperature [°C], starting SoC [-], window [s], duration [s], time step [s].")
def run(vehicle: VehicleLike, *, settings: Settings = Settings()) -> Result:
    """Wide-open throttle from standstill with the cells and ambient at ``temp_c``.

    Returns the ``Result``:
    Figures ``peak_battery_power_3s_kw`` [kW], ``peak_battery_current_3s_a`` [A] (largest
    ``window_s`` means at the pack terminals), ``min_pack_voltage_v`` [V],
    ``peak_mech_power_3s_kw`` [kW] (motor shafts). Trace ``"peak_power"``.
    """
    cv = as_compiled(vehicle)
    p = cv.p.copy()
    p[L.T_AMB] = settings.temp_c
    r = run_wot(cv, stop_speed_mps=1e9, stop_distance_m=1e9, dt_s=settings.dt_s, max_time_s=settings.duration_s,
                soc_start=settings.soc_start, cell_temp_c=settings.temp_c, name="peak power 35 °C", p=p)
    tr = r.trace
    t = tr.steps("time_s")
    figures = {
        "peak_battery_power_3s_kw": moving_average_max(t, tr.steps("battery_power_w"), settings.window_s) / 1000.0,
        "peak_battery_current_3s_a": moving_average_max(t, tr.steps("battery_current_a"), settings.window_s),
        "min_pack_voltage_v": float(tr.steps("battery_voltage_v").min()),
        "peak_mech_power_3s_kw": moving_average_max(
            t, tr.steps("mech_power_front_w") + tr.steps("mech_power_rear_w"), settings.window_s) / 1000.0,
    }
    return Result("power_limits", figures, traces={"peak_power": tr}, audits={"peak_power": r.audit()})
