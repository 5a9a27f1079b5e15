"""Statuses of many vehicles at once: one row of figures per vehicle, in parallel.

``status_table(vehicles, tests=None, workers=None, scheduler=None)`` takes Vehicles or any
references ``load_vehicle`` understands (files, examples, architecture codes, folders)
and returns a DataFrame (one row per vehicle, one column per figure, ``None``/NaN where a
figure is not reached). Runs on ``bevtarget.parallel.map_unordered`` (local processes
or a Dask cluster).
"""

from __future__ import annotations

from typing import Any

import pandas as pd

from bevtarget.loader import load_vehicle
from bevtarget.parallel import map_unordered
from bevtarget.procedures.status import run_status
from bevtarget.vehicle.schema import Vehicle


def _one(job: tuple[Any, list[str] | None]) -> dict[str, Any]:
    ref, tests = job
    v = ref if isinstance(ref, Vehicle) else load_vehicle(ref)
    st = run_status(v, tests)
    row: dict[str, Any] = {"vehicle": st.vehicle_name}
    row.update(st.figures)
    return row


def status_table(vehicles: list[Vehicle | str], tests: list[str] | None = None, *, workers: int | None = None,
                 scheduler: str | None = None) -> pd.DataFrame:
    """The status of many vehicles, one row each, computed in parallel.

    Parameters
    ----------
    vehicles : list of Vehicle or str
        Vehicles or references ``load_vehicle`` understands (example names, files,
        architecture codes, vehicle definition folders).
    tests : list[str], optional
        Names from ``PROCEDURES``; default all.
    workers : int, optional
        Local worker processes; default from ``bevtarget.parallel``.
    scheduler : str, optional
        Address of a Dask scheduler (``tcp://HOST:8786``) to run on a cluster instead.

    Returns
    -------
    pandas.DataFrame
        Column ``vehicle`` (the name), then one column per figure (unit-suffixed keys, as
        ``Status.figures``; NaN/None where not reached), rows in the order of ``vehicles``.
    """
    jobs = [(v, tests) for v in vehicles]
    rows: list[dict[str, Any] | None] = [None] * len(jobs)
    for i, row in map_unordered(_one, jobs, workers=workers, scheduler=scheduler, chunk_size=1):
        rows[i] = row
    return pd.DataFrame(rows)
