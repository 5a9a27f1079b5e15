"""Regenerate the golden status snapshots (tests/golden/*.json).

Run this only on purpose, when the model version changes and the new figures have been
reviewed:  python scripts/update_golden.py
The snapshots hold every figure of the full status of the example sedan and of the three
architecture codes of the thesis's Table 13; tests/test_golden.py compares a fresh run with
them at 1e-6 relative tolerance.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from bevtarget.procedures.status import run_status
from bevtarget.validation.thesis import CODES

GOLDEN = Path(__file__).resolve().parents[1] / "tests" / "golden"


def snapshot(ref: str) -> dict:
    s = run_status(ref)
    figures = {k: (None if v is None or (isinstance(v, float) and math.isnan(v)) else float(v))
               for k, v in s.figures.items()}
    return {"vehicle": ref, "figures": figures, "reasons": dict(s.reasons)}


def main() -> None:
    import bevtarget

    GOLDEN.mkdir(parents=True, exist_ok=True)
    refs = {"sedan": "sedan", **{f"table13_{k.lower()}": code for k, code in CODES.items()}}
    for name, ref in refs.items():
        data = snapshot(ref)
        data["model_version"] = getattr(bevtarget, "MODEL_VERSION", None)
        path = GOLDEN / f"{name}.json"
        tmp = path.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n", encoding="utf-8")
        tmp.replace(path)
        print(f"wrote {path} ({len(data['figures'])} figures)")


if __name__ == "__main__":
    main()
