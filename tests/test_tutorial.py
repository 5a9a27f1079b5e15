"""docs/TUTORIAL.md: every ```python block runs, in order, in one namespace.

``BEVTARGET_HOME`` points at a temporary folder. So that the test does not build the whole
864-architecture database (~1.5 min on one core), the default database file there is built
beforehand with the architectures of HVBS 3 and 4 and the sedan and sport bodies (144, which
hold all 21 case-study matches of the full database); the tutorial's ``open_database()``
then reads it instead of building it.
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import pytest

TUTORIAL = Path(__file__).resolve().parents[1] / "docs" / "TUTORIAL.md"


def _blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", TUTORIAL.read_text(encoding="utf-8"), flags=re.S)


def test_tutorial_has_code():
    assert len(_blocks()) >= 8


@pytest.mark.slow
def test_tutorial_runs(tmp_path, monkeypatch, capsys):
    from bevtarget.architecture import SpaceRules
    from bevtarget.database import build_database
    from bevtarget.paths import default_db_path

    monkeypatch.setenv("BEVTARGET_HOME", str(tmp_path / "home"))
    build_database(default_db_path(), rules=SpaceRules(packs=(3, 4), bodies=(1, 3)), workers=2, progress=False)
    ns: dict = {"__name__": "tutorial"}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "holds 144 of 864 architectures": intended here
        for i, block in enumerate(_blocks(), 1):
            try:
                exec(compile(block, f"TUTORIAL.md block {i}", "exec"), ns)
            except Exception as exc:  # pragma: no cover - the message says which block
                pytest.fail(f"docs/TUTORIAL.md python block {i} failed: {type(exc).__name__}: {exc}\n{block}")
    out = capsys.readouterr().out
    assert "did you mean 't_0_100kmh_s'" in out
    assert "min 2400 is above max 2300" in out
    assert "-1 is below the allowed minimum > 0.05" in out
    study = ns["again"]
    assert study.folder == tmp_path / "home" / "studies" / "CS_Veh_01"
    assert [e["action"] for e in study.log][-3:] == ["choose", "validate", "validate"]
    assert ns["cx"].met and ns["val"].status.figures["wltc_range_km"] > ns["before"]
