"""Energy audit closure on every catalog architecture and every procedure that audits.

    python bench/energy_audit_catalog.py [--workers N] [--limit N]

For each architecture of ``bevtarget.architecture.enumerate_architectures()`` the
vehicle is composed and the status run with wltc, cs150, acceleration, elasticity,
charging and power_limits; every drive run's (and charge's) audit residual must stay
below 1e-3 (tests/test_physics_checks.py checks a deterministic sample of 30). Prints
the worst cases; the last line is one JSON object (count, failures, max residual,
seconds).
"""

from __future__ import annotations

import argparse
import json
import sys
import time

PROCEDURES = ["wltc", "cs150", "acceleration", "elasticity", "charging", "power_limits"]
TOL = 1e-3


def audit_one(code: str) -> tuple[str, float, str, str]:
    """(code, largest residual, its run, error text) for one architecture code."""
    from bevtarget.architecture import compose_vehicle, parse_code
    from bevtarget.procedures.status import run_status

    try:
        s = run_status(compose_vehicle(parse_code(code)), tests=PROCEDURES)
    except Exception as exc:  # report, do not stop the sweep
        return code, float("nan"), "", f"{type(exc).__name__}: {exc}"
    worst, where = 0.0, ""
    for n, r in s.results.items():
        for k, a in r.audits.items():
            if a.rel_error > worst:
                worst, where = a.rel_error, f"{n}/{k}"
    return code, worst, where, ""


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    ap.add_argument("--limit", type=int, default=None, help="only the first N architectures")
    a = ap.parse_args()
    from bevtarget.architecture import enumerate_architectures, format_code
    from bevtarget.parallel import map_unordered

    codes = [format_code(x) for x in enumerate_architectures()]
    if a.limit:
        codes = codes[: a.limit]
    t0 = time.perf_counter()
    results = [r for _, r in map_unordered(audit_one, codes, workers=a.workers, chunk_size=8)]
    dt = time.perf_counter() - t0
    errors = [r for r in results if r[3]]
    fails = [r for r in results if not r[3] and not r[1] < TOL]
    results.sort(key=lambda r: -r[1] if r[1] == r[1] else 0.0)
    print(f"{len(codes)} architectures x {len(PROCEDURES)} procedures in {dt:.0f} s; "
          f"{len(fails)} above {TOL:g}, {len(errors)} errors")
    print("| Code | Largest residual | Run |")
    print("|---|---:|---|")
    for code, worst, where, _ in results[:5]:
        print(f"| {code} | {worst:.2e} | {where} |")
    for code, _, _, err in errors[:10]:
        print(f"error {code}: {err}")
    ok = [r[1] for r in results if not r[3]]
    print(json.dumps({"architectures": len(codes), "procedures": PROCEDURES, "above_tolerance": len(fails),
                      "errors": len(errors), "max_rel_error": max(ok) if ok else None, "seconds": dt}))
    return 0 if not fails and not errors else 1


if __name__ == "__main__":
    sys.exit(main())
