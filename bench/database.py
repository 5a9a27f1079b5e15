"""Benchmark: build the full architecture database from scratch, on all cores of this machine.

Goal (issue part 6): all ~864 architectures in <= 30 s on the 2-core machine (the thesis
needed ~25 min per architecture in Simulink, about 15 days for the database).

Prints progress lines, then one JSON object on the last line: ``architectures`` (rows
built), ``build_s`` (wall time of ``build_database``, process start-up and numba cache
load of the workers included), ``status_ms_per_architecture`` (mean time of one job in a
worker: compose + full status), ``wall_ms_per_architecture`` (build_s / architectures),
``status_ms_median`` and ``status_ms_max`` (a worker's first job loads numba's cache),
``workers``, ``ok``, ``failed``, ``goal_s``, ``goal_met``.

Usage: ``python bench/database.py [--workers N] [--limit N] [--chunk-size N]``
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import duckdb

from bevtarget.database import build_database
from bevtarget.parallel import default_workers


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=None, help="worker processes (default: all cores)")
    ap.add_argument("--limit", type=int, default=None, help="only the first N architectures (default: all)")
    ap.add_argument("--chunk-size", type=int, default=4, help="architectures per task")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="bevtarget-bench-db-") as tmp:
        os.environ["BEVTARGET_HOME"] = tmp  # nothing of the user's home is read or written
        path = Path(tmp) / "architectures.duckdb"
        t0 = time.perf_counter()
        rep = build_database(path, workers=args.workers, progress=False, limit=args.limit,
                             chunk_size=args.chunk_size,
                             on_progress=_printer())
        total_s = time.perf_counter() - t0
        size_mb = path.stat().st_size / 1e6
        con = duckdb.connect(str(path), read_only=True)
        median_ms, first_ms = con.execute(
            "SELECT median(elapsed_ms), max(elapsed_ms) FROM architectures").fetchone()
        rows = con.execute("SELECT count(*), count(DISTINCT code) FROM architectures").fetchone()
        con.close()
    out = {
        "architectures": rep.computed,
        "build_s": round(rep.build_s, 2),
        "status_ms_per_architecture": round(rep.status_ms_per_architecture, 1),
        "status_ms_median": round(median_ms, 1),
        "status_ms_max": round(first_ms, 1),  # a worker's first job: it loads numba's cache
        "wall_ms_per_architecture": round(rep.wall_ms_per_architecture, 1),
        "rows_unique": rows[0] == rows[1] == rep.computed,
        "workers": rep.workers,
        "cores": default_workers(),
        "ok": rep.ok,
        "failed": rep.failed,
        "db_size_mb": round(size_mb, 2),
        "total_s": round(total_s, 2),
        "goal_s": 30.0,
        "goal_met": rep.build_s <= 30.0 and rep.computed >= 864,
    }
    print(json.dumps(out))


def _printer():
    last = [0.0]
    t0 = time.perf_counter()

    def show(done: int, total: int) -> None:
        now = time.perf_counter()
        if done == total or now - last[0] >= 5.0:
            last[0] = now
            print(f"{done}/{total} architectures, {now - t0:.1f} s", flush=True)

    return show


if __name__ == "__main__":
    main()
