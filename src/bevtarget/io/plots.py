"""PNG plots of traces (matplotlib, headless)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from bevtarget.sim.run import Trace  # noqa: E402


def save_figure(fig: plt.Figure, path: Path | str, dpi: int = 120) -> Path:
    """Lay out, write as PNG (folders created) and close a matplotlib figure; returns the path."""
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def plot_drive_trace(tr: Trace, path: Path, title: str) -> Path:
    """Speed, torque split, battery current/voltage/SoC/temperature and losses of one run."""
    t = tr["time_s"]
    fig, ax = plt.subplots(3, 2, figsize=(13, 9), sharex=True)
    a = ax[0, 0]
    a.plot(t, tr["speed_mps"] * 3.6, label="vehicle")
    if tr["speed_ref_mps"].any():
        a.plot(t, tr["speed_ref_mps"] * 3.6, "--", lw=0.8, label="reference")
    a.set_ylabel("Speed [km/h]")
    a.legend(loc="upper left")
    a = ax[0, 1]
    a.plot(t, tr["motor_torque_front_nm"], label="front (each motor)")
    a.plot(t, tr["motor_torque_rear_nm"], label="rear (each motor)")
    a.set_ylabel("Motor torque [N·m]")
    a.legend(loc="upper right")
    a = ax[1, 0]
    a.plot(t, tr["battery_current_a"], color="tab:red")
    a.set_ylabel("Pack current [A]")
    b = a.twinx()
    b.plot(t, tr["battery_voltage_v"], color="tab:blue", lw=0.8)
    b.set_ylabel("Pack voltage [V]", color="tab:blue")
    a = ax[1, 1]
    a.plot(t, tr["soc"] * 100, color="tab:green")
    a.set_ylabel("SoC [%]")
    b = a.twinx()
    b.plot(t, tr["cell_temp_c"], color="tab:orange", label="cell")
    b.plot(t, tr["motor_temp_front_c"], color="tab:purple", lw=0.8, label="front motor")
    b.plot(t, tr["motor_temp_rear_c"], color="tab:brown", lw=0.8, label="rear motor")
    b.set_ylabel("Temperature [°C]")
    b.legend(loc="lower right", fontsize=8)
    a = ax[2, 0]
    for ch, lab in (("motor_loss_front_w", "motor F"), ("motor_loss_rear_w", "motor R"),
                    ("inverter_loss_front_w", "inverter F"), ("inverter_loss_rear_w", "inverter R"),
                    ("transmission_loss_front_w", "gear F"), ("transmission_loss_rear_w", "gear R"),
                    ("battery_loss_w", "battery")):
        a.plot(t, tr[ch] / 1000, lw=0.8, label=lab)
    a.set_ylabel("Losses [kW]")
    a.set_xlabel("Time [s]")
    a.legend(loc="upper left", fontsize=7, ncol=2)
    a = ax[2, 1]
    a.plot(t, tr["battery_power_w"] / 1000, label="pack terminal")
    a.plot(t, tr["discharge_limit_w"] / 1000, "--", lw=0.8, label="BMS discharge limit")
    a.plot(t, -tr["charge_limit_w"] / 1000, "--", lw=0.8, label="BMS charge limit")
    a.plot(t, tr["brake_power_w"] / -1000, lw=0.8, label="friction brake")
    a.set_ylabel("Power [kW]")
    a.set_xlabel("Time [s]")
    a.legend(loc="upper right", fontsize=7)
    for a in ax.flat:
        a.grid(alpha=0.3)
    fig.suptitle(title)
    return save_figure(fig, path, dpi=110)
