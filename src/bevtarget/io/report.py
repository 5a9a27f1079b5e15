"""Write a status to a folder: figures as CSV and Excel, traces as CSV, PNG plots."""

from __future__ import annotations

from pathlib import Path

from bevtarget.io.plots import plot_drive_trace
from bevtarget.procedures.status import Status

PLOTTED = {"wltc": "WLTC class 3b", "wot": "Wide-open throttle from standstill", "cs150": "Constant 150 km/h",
           "peak_power": "Peak power at 35 °C"}


def write_status(status: Status, out: Path) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    written = []
    df = status.to_frame()
    p = out / "status.csv"
    df.to_csv(p, index=False)
    written.append(p)
    p = out / "status.xlsx"
    df.to_excel(p, index=False, sheet_name="status")
    written.append(p)
    for res in status.results.values():
        for name, tr in res.traces.items():
            if name in PLOTTED:
                tp = out / f"trace_{name}.csv"
                tr.to_frame().to_csv(tp, index=False)
                written.append(tp)
                written.append(plot_drive_trace(tr, out / f"trace_{name}.png", f"{status.vehicle_name}: {PLOTTED[name]}"))
    return written
