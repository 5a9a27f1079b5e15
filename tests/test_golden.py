"""Golden snapshots: every figure of the full status of the example sedan and of the three
Table 13 architecture codes, at 1e-6 relative tolerance.

A change of any figure beyond that is either a bug or a deliberate model change; for the
latter, bump ``bevtarget.MODEL_VERSION`` and regenerate with ``python scripts/update_golden.py``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

import bevtarget
from bevtarget.procedures.status import run_status

GOLDEN = Path(__file__).resolve().parent / "golden"
FILES = sorted(GOLDEN.glob("*.json"))
REL_TOL = 1e-6


def test_snapshots_exist():
    assert {f.stem for f in FILES} >= {"sedan", "table13_sedan", "table13_suv", "table13_sport"}


@pytest.mark.parametrize("path", FILES, ids=[f.stem for f in FILES])
def test_status_matches_golden(path: Path):
    data = json.loads(path.read_text(encoding="utf-8"))
    assert str(data["model_version"]) == str(bevtarget.MODEL_VERSION), (
        "model version changed: regenerate the snapshots with python scripts/update_golden.py")
    s = run_status(data["vehicle"])
    assert set(s.figures) == set(data["figures"]), "the set of figures changed"
    bad = []
    for k, ref in data["figures"].items():
        got = s.figures[k]
        if ref is None or got is None:
            if (ref is None) != (got is None):
                bad.append(f"{k}: golden {ref}, now {got}")
            continue
        if not math.isclose(float(got), ref, rel_tol=REL_TOL, abs_tol=1e-12):
            bad.append(f"{k}: golden {ref!r}, now {float(got)!r} ({(float(got) - ref) / (abs(ref) or 1):+.2e} rel)")
    assert not bad, "figures differ from the golden snapshot:\n" + "\n".join(bad)
    assert {k: v for k, v in s.reasons.items()} == data["reasons"]
