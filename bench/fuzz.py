"""Fuzz run: thousands of mutated inputs, each must give physically possible figures or a clean error.

    python bench/fuzz.py --cases 5000              # the big run (fixed default seed)
    python bench/fuzz.py --cases 200 --seed 7 --out /tmp/fuzz   # reproducers of failing cases
    python bench/fuzz.py --replay /tmp/fuzz/case-00042.json     # rerun one case, print its outcome
    python bench/fuzz.py --kind upload --cases 100             # one generator only

The generators, the physical checker and the worker live in ``tests/fuzz_support.py`` (shared
with ``tests/test_fuzz.py``); see ``docs/RELIABILITY.md``. Cases run in child processes with a
per-case timeout and memory check. The last line of stdout is one JSON object with ``cases``,
``clean_errors``, ``tracebacks``, ``hangs`` (timeouts and memory blow-ups), ``invalid_accepted``
and details (``by_kind``, ``failures``...).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import threading
import time
from collections import Counter, defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import fuzz_support as fz  # noqa: E402

DEFAULT_SEED = 14
FAILING = ("traceback", "hang", "memory", "invalid_accepted", "harness_error", "valid_refused")


def _atomic_write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def run(n: int, seed: int, jobs: int, timeout_s: float, mem_mb: int, kind: str | None, out: Path | None,
        start: int = 0, quiet: bool = False) -> dict:
    t0 = time.perf_counter()
    results: list[tuple[fz.Case, dict] | None] = [None] * n
    lock = threading.Lock()
    next_i = [0]
    workers = [fz.Worker(timeout_s=timeout_s, mem_limit_mb=mem_mb) for _ in range(max(jobs, 1))]
    progress = [0]

    def loop(w: fz.Worker) -> None:
        while True:
            with lock:
                i = next_i[0]
                if i >= n:
                    return
                next_i[0] += 1
            try:
                case = fz.make_case(seed, start + i, kind)
            except Exception as exc:  # a generator bug: counted, never hidden
                case = fz.Case(kind or "?", f"generator failed: {type(exc).__name__}: {exc}"[:200], "either",
                               {"op": "none"}, index=start + i, seed=seed)
                res = {"outcome": "harness_error", "detail": case.mutation, "seconds": 0.0}
            else:
                res = w.run(case)
            results[i] = (case, res)
            with lock:
                progress[0] += 1
                if not quiet and progress[0] % 250 == 0:
                    print(f"  {progress[0]}/{n} cases, {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
            if out is not None and res["outcome"] in FAILING:
                _atomic_write(out / f"case-{case.index:05d}.json",
                              json.dumps({"case": case.to_json(), "result": res}, indent=1))

    threads = [threading.Thread(target=loop, args=(w,)) for w in workers]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for w in workers:
        w.close()
    done = [r for r in results if r is not None]
    counts = Counter(r["outcome"] for _, r in done)
    by_kind: dict[str, Counter] = defaultdict(Counter)
    for c, r in done:
        by_kind[c.kind][r["outcome"]] += 1
    failures = []
    classes: dict[tuple[str, str, str], list[int]] = defaultdict(list)
    for c, r in done:
        if r["outcome"] in FAILING:
            detail = r.get("detail", "")
            key = (c.kind, r["outcome"], _class_of(c, detail))
            classes[key].append(c.index)
            failures.append({"index": c.index, "kind": c.kind, "mutation": c.mutation, "outcome": r["outcome"],
                             "detail": detail[:200]})
    slowest = sorted(((r.get("seconds", 0.0), c.kind, c.mutation) for c, r in done), reverse=True)[:5]
    summary = {
        "cases": len(done),
        "clean_errors": counts["clean_error"],
        "tracebacks": counts["traceback"] + counts["harness_error"],
        "hangs": counts["hang"] + counts["memory"],
        "invalid_accepted": counts["invalid_accepted"],
        "accepted_valid": counts["accepted"],
        "valid_refused": counts["valid_refused"],
        "timeouts": counts["hang"],
        "memory_blowups": counts["memory"],
        "harness_errors": counts["harness_error"],
        "seed": seed,
        "seconds": round(time.perf_counter() - t0, 1),
        "jobs": jobs,
        "by_kind": {k: dict(v) for k, v in sorted(by_kind.items())},
        "mean_seconds_by_kind": {k: round(sum(r.get("seconds", 0.0) for c, r in done if c.kind == k)
                                          / max(sum(by_kind[k].values()), 1), 3) for k in sorted(by_kind)},
        "failure_classes": [{"kind": k, "outcome": o, "class": cl, "count": len(ix), "examples": ix[:3]}
                            for (k, o, cl), ix in sorted(classes.items(), key=lambda kv: -len(kv[1]))],
        "slowest": [{"seconds": round(s, 2), "kind": k, "mutation": m} for s, k, m in slowest],
    }
    if out is not None:
        _atomic_write(out / "summary.json", json.dumps({**summary, "failures": failures}, indent=1))
    return summary


def _class_of(case: fz.Case, detail: str) -> str:
    """A short class name of a failure: the mutation without its value, and the error's first words."""
    import re

    mut = re.sub(r"\d+(\.\d+)?(e[-+]?\d+)?", "N", case.mutation)
    mut = re.sub(r"'[^']*'|\"[^\"]*\"", "'…'", mut)[:70]
    det = re.sub(r"\d+(\.\d+)?(e[-+]?\d+)?", "N", detail)
    det = re.sub(r"'[^']*'|\"[^\"]*\"", "'…'", det)[:90]
    return f"{mut} | {det}"


def replay(path: Path, timeout_s: float, mem_mb: int) -> dict:
    d = json.loads(path.read_text(encoding="utf-8"))
    case = fz.Case.from_json(d.get("case", d))
    w = fz.Worker(timeout_s=timeout_s, mem_limit_mb=mem_mb)
    try:
        res = w.run(case)
    finally:
        w.close()
    return {"index": case.index, "kind": case.kind, "mutation": case.mutation, "expect": case.expect, **res}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", type=int, default=500, help="number of cases (default 500)")
    ap.add_argument("--seed", type=int, default=DEFAULT_SEED, help=f"seed (default {DEFAULT_SEED})")
    ap.add_argument("--start", type=int, default=0, help="index of the first case (to rerun a slice)")
    ap.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    ap.add_argument("--timeout", type=float, default=10.0, help="per-case timeout [s] (default 10)")
    ap.add_argument("--mem-mb", type=int, default=500, help="per-case peak memory limit [MB] (default 500)")
    ap.add_argument("--kind", choices=sorted(fz.GENERATORS), help="only this generator")
    ap.add_argument("--out", type=Path, help="write each failing case (reproducer) and summary.json here")
    ap.add_argument("--replay", type=Path, help="rerun one reproducer file and print its outcome")
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args(argv)
    if a.replay is not None:
        print(json.dumps(replay(a.replay, a.timeout, a.mem_mb)))
        return 0
    s = run(a.cases, a.seed, a.jobs, a.timeout, a.mem_mb, a.kind, a.out, a.start, a.quiet)
    if not a.quiet:
        for fc in s["failure_classes"][:40]:
            print(f"{fc['count']:5d}  {fc['kind']:12s} {fc['outcome']:16s} {fc['class']}  e.g. #{fc['examples'][0]}")
    print(json.dumps(s))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
