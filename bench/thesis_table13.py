"""The thesis's three reference architectures (spec Table 13) composed from the catalog,
and the shipped example sedan, side by side with the table.

    python bench/thesis_table13.py [--markdown]

Prints one table per vehicle (thesis value, ours, difference) and, on the last line, one
JSON object with every figure. The differences are explained in docs/VALIDATION.md §3.
"""

from __future__ import annotations

import argparse
import json

from bevtarget.procedures.status import FIGURE_LABELS
from bevtarget.validation.thesis import compare_table13


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--markdown", action="store_true", help="print markdown tables (for docs/VALIDATION.md)")
    args = ap.parse_args()
    out = {}
    for case in compare_table13():
        rows = [(r.figure, r.thesis, r.ours, r.diff_pct, r.reason) for r in case.rows]
        out[case.key] = {k: {"thesis": t, "ours": o} for k, t, o, _, _ in rows}
        out[case.key]["top_speed_limiter"] = case.top_speed_limiter
        if args.markdown:
            print(f"\n**{case.title}** — top speed limited by {case.top_speed_limiter}\n")
            print("| figure | thesis | bevtarget | difference |")
            print("|---|---:|---:|---:|")
            for k, t, o, d, why in rows:
                os_ = "—" if o is None else f"{o:.3g}" if abs(o) < 10 else f"{o:.1f}"
                ds = why or ("" if d is None else f"{d:+.1f} %")
                print(f"| {FIGURE_LABELS.get(k, k)} | {t:g} | {os_} | {ds} |")
        else:
            print(f"\n{case.title}: top speed limited by {case.top_speed_limiter}")
            for k, t, o, d, why in rows:
                os_ = "None" if o is None else f"{o:9.3f}"
                print(f"  {k:38s} thesis {t:9.3f}   ours {os_:>9s}   {why or ('' if d is None else f'{d:+6.1f} %')}")
    print(json.dumps(out))


if __name__ == "__main__":
    main()
