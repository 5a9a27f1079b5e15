"""Benchmark: the default univariate sensitivity matrix and a Sobol study, on all cores.

Goals (issue "sensitivity", part 8), on the 2-core machine:

* ``matrix_s`` <= 5: the default univariate matrix of the example vehicle (``sedan``):
  every registered parameter x its default variations, every status figure;
* a Sobol study with N = 1024 over 10 parameters in <= 600 s (the thesis ran 2100
  simulations at ~25 minutes per status). The default run here uses N = 256 (``--n``
  to change it); ``sobol_projected_1024_s`` scales the measured time per evaluation
  to N = 1024.

Sobol: the ten parameters of the thesis's optimization example (spec Table 26), their
registry ranges, outputs WLTC range and consumption, 0-100 km/h and quarter mile (only
the WLTC and acceleration procedures run), first and total order indices, seed 0.

Prints progress lines, then one JSON object on the last line: ``matrix_s``,
``matrix_statuses``, ``matrix_ms_per_status``, ``sobol_s``, ``sobol_n``,
``sobol_evaluations``, ``sobol_parameters``, ``sobol_ms_per_evaluation``,
``sobol_projected_1024_s``, ``workers``, goals and whether they are met. Process
start-up and the workers' numba cache load are inside the timings.

Usage: ``python bench/sensitivity.py [--n N] [--workers N] [--skip-sobol]``
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=256, help="Sobol base sample size N (default 256)")
    ap.add_argument("--workers", type=int, default=None, help="worker processes (default: all cores)")
    ap.add_argument("--skip-sobol", action="store_true", help="only the univariate matrix")
    args = ap.parse_args()
    os.environ.setdefault("BEVTARGET_HOME", tempfile.mkdtemp(prefix="bevtarget-bench-sens-"))

    from bevtarget.parallel import default_workers
    from bevtarget.procedures.status import run_status
    from bevtarget.sensitivity.global_ import vehicle_sobol
    from bevtarget.sensitivity.parameters import THESIS_TABLE26_PARAMETERS
    from bevtarget.sensitivity.univariate import univariate

    run_status("sedan")  # load numba's cache in this process first (as any session does once)
    t0 = time.perf_counter()
    res = univariate("sedan", workers=args.workers)
    matrix_s = time.perf_counter() - t0
    print(f"univariate matrix: {res.n_statuses} statuses, {len(res.params)} parameters x "
          f"{len(res.outputs)} figures in {matrix_s:.2f} s", file=sys.stderr)
    out: dict = {
        "matrix_s": round(matrix_s, 2),
        "matrix_statuses": res.n_statuses,
        "matrix_parameters": len(res.params),
        "matrix_figures": len(res.outputs),
        "matrix_ms_per_status": round(1000 * matrix_s / res.n_statuses, 1),
        "matrix_goal_s": 5.0,
        "matrix_goal_met": matrix_s <= 5.0,
    }
    if not args.skip_sobol:
        outputs = ["wltc_range_km", "wltc_consumption_battery_wh_per_km", "t_0_100kmh_s", "quarter_mile_s"]
        last = [0.0]

        def progress(done: int, total: int) -> None:
            if time.perf_counter() - last[0] > 5 or done == total:
                last[0] = time.perf_counter()
                print(f"sobol: {done}/{total} evaluations", file=sys.stderr)

        t0 = time.perf_counter()
        sob = vehicle_sobol("sedan", outputs, list(THESIS_TABLE26_PARAMETERS), n=args.n, seed=0,
                            workers=args.workers, progress=progress)
        sobol_s = time.perf_counter() - t0
        ms_per = 1000 * sobol_s / sob.n_evaluations
        projected = ms_per * 1024 * (len(sob.problem.names) + 2) / 1000
        st = sob.indices[sob.indices["output"] == "wltc_range_km"].sort_values("ST", ascending=False)
        print("sobol ST of the WLTC range: " + ", ".join(f"{r.parameter} {r.ST:.3f}" for r in st.itertuples()),
              file=sys.stderr)
        out.update({
            "sobol_s": round(sobol_s, 2),
            "sobol_n": args.n,
            "sobol_evaluations": sob.n_evaluations,
            "sobol_parameters": len(sob.problem.names),
            "sobol_ms_per_evaluation": round(ms_per, 2),
            "sobol_projected_1024_s": round(projected, 1),
            "sobol_goal_1024_s": 600.0,
            "sobol_goal_met": (sobol_s if args.n >= 1024 else projected) <= 600.0,
        })
    out["workers"] = args.workers or default_workers()
    print(json.dumps(out))


if __name__ == "__main__":
    main()
