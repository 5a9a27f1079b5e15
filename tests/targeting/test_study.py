"""The study file (name sanitizing, no overwrite, JSON twin, workbook) and the four stages, API and CLI.

A small real database (six architectures of the shipped catalog, simulated by
``build_database``) backs the stage tests; the thesis's case study on a larger one is in
``test_casestudy.py``.
"""

from __future__ import annotations

import json
import warnings

import pytest
from openpyxl import load_workbook
from typer.testing import CliRunner

from bevtarget.errors import InputError
from bevtarget.targeting import Priorities, Study, Target, Targets, safe_study_name
from bevtarget.targeting.study import choose_architecture, prioritize, replay_study, research
from bevtarget.targeting.validate import validate_study

CODES = ["4111133033011", "4111111011012", "1111111011011", "4333333033012", "8222233033022", "2111111011011"]
TARGETS = Targets((Target("curb_mass_kg", 1800, 2800), Target("wltc_range_km", 250, None),
                   Target("drag_coefficient", None, 0.314, stage="validation")))


@pytest.fixture(scope="module")
def db_path(tmp_path_factory):
    from bevtarget.database import build_database

    p = tmp_path_factory.mktemp("db") / "six.duckdb"
    build_database(p, codes=CODES, workers=1, progress=False)
    return p


@pytest.fixture(scope="module")
def db(db_path):
    from bevtarget.database import open_database

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "holds 6 of 864 architectures": intended here
        return open_database(db_path)


# --------------------------------------------------------------------------- names
@pytest.mark.parametrize("given, safe", [
    ("Podium Advanced Technolog", "Podium_Advanced_Technolog"),
    ("Études 2", "Etudes_2"),
    ("CS_Veh_01", "CS_Veh_01"),
    ("  my  study ", "my_study"),
    ("a:b*c?", "a_b_c"),
    ("v1.2-final", "v1.2-final"),
])
def test_safe_names(given, safe):
    assert safe_study_name(given) == safe


@pytest.mark.parametrize("bad, why", [
    ("../evil", "must not contain"), ("a/b", "must not contain"), ("a\\b", "must not contain"),
    ("..", "must not contain"), (".hidden", "start with '.'"), ("", "empty"), ("   ", "empty"),
    ("CON", "reserved"), ("nul.txt", "reserved"), ("x" * 81, "at most 80"), ("???", "no letters or digits"),
    ("a\x07b", "control characters"),
])
def test_unsafe_names_are_refused_and_nothing_is_written(tmp_path, bad, why):
    root = tmp_path / "studies"
    root.mkdir()
    before = sorted(p.name for p in tmp_path.rglob("*"))
    with pytest.raises(InputError, match=why):
        Study.create(bad, folder=root)
    assert sorted(p.name for p in tmp_path.rglob("*")) == before


def test_existing_study_is_not_overwritten_without_force(tmp_path):
    s = Study.create("Podium Advanced Technolog", folder=tmp_path)
    assert s.folder == tmp_path / "Podium_Advanced_Technolog"
    assert s.twin_path.is_file() and s.workbook_path.is_file()
    s.add_log("note", "work to keep")
    s.save()
    with pytest.raises(InputError, match="already exists"):
        Study.create("Podium_Advanced_Technolog", folder=tmp_path)
    assert any(e["detail"] == "work to keep" for e in Study.open("Podium_Advanced_Technolog", folder=tmp_path).log)
    fresh = Study.create("Podium_Advanced_Technolog", folder=tmp_path, force=True)
    assert not any(e["detail"] == "work to keep" for e in fresh.log)
    (tmp_path / "notes").mkdir()
    (tmp_path / "notes" / "mine.txt").write_text("precious")
    with pytest.raises(InputError, match="not a bevtarget study"):
        Study.create("notes", folder=tmp_path, force=True)
    assert (tmp_path / "notes" / "mine.txt").read_text() == "precious"


def test_open_by_name_folder_or_twin_and_bad_twins(tmp_path):
    s = Study.create("alpha", folder=tmp_path, targets=TARGETS)
    for ref in ("alpha", s.folder, s.twin_path):
        o = Study.open(ref, folder=tmp_path)
        assert o.name == "alpha" and o.targets == TARGETS
    with pytest.raises(InputError, match="did you mean 'alpha'"):
        Study.open("alpah", folder=tmp_path)
    s.twin_path.write_text("{ not json")
    with pytest.raises(InputError, match="cannot be read as a study file"):
        Study.open("alpha", folder=tmp_path)
    s.twin_path.write_text(json.dumps({"format": "something else"}))
    with pytest.raises(InputError, match="not a bevtarget study file"):
        Study.open("alpha", folder=tmp_path)
    s.twin_path.write_text(json.dumps({"format": "bevtarget study", "version": 99, "name": "alpha"}))
    with pytest.raises(InputError, match="newer"):
        Study.open("alpha", folder=tmp_path)


# --------------------------------------------------------------------------- stages
@pytest.mark.slow
def test_stages_record_everything_and_reopen_from_the_twin(tmp_path, db, db_path):
    s = Study.create("flow", folder=tmp_path, targets=TARGETS)
    res = research(s, db, db_path=db_path)
    expect = [c for c in CODES if 1800 <= db.set_index("code").loc[c, "curb_mass_kg"] <= 2800
              and db.set_index("code").loc[c, "wltc_range_km"] >= 250]
    assert sorted(res.codes) == sorted(expect) and res.count == len(expect) > 0
    pr = prioritize(s, db, Priorities(range=2), db_path=db_path)
    assert len(pr.kept) > 0
    with pytest.raises(InputError, match="rank 99 is not on the shortlist"):
        choose_architecture(s, rank=99)
    folder = choose_architecture(s, rank=1)
    assert s.choice["code"] == pr.codes[0] and s.choice["in_shortlist"]
    from bevtarget.loader import load_vehicle

    v = load_vehicle(folder)
    assert v.name == f"flow ({pr.codes[0]})"
    val = validate_study(s)
    assert [c.key for c in val.checks] == TARGETS.keys
    cx = next(c for c in val.checks if c.key == "drag_coefficient")
    assert cx.value == v.body.drag_coefficient and cx.met == (v.body.drag_coefficient <= 0.314)
    assert (s.validation_dir / "trace_wltc.png").is_file() and (s.validation_dir / "trace_wot.png").is_file()

    again = Study.open("flow", folder=tmp_path)
    assert again.to_json_dict() == s.to_json_dict()
    assert [e["action"] for e in again.log] == ["create", "research", "priorities", "choose", "validate"]

    wb = load_workbook(s.workbook_path)
    assert wb.sheetnames[:3] == ["study", "targets", "architectures"]
    for name in ("priorities", "shortlist", "choice", "validation", "validation history", "log"):
        assert name in wb.sheetnames
    arch = wb["architectures"]
    assert arch["A1"].value == "Components IDs" and arch["A3"].value == "code"
    assert sorted(arch.cell(row=r, column=1).value for r in range(4, 4 + res.count)) == sorted(expect)
    short = wb["shortlist"]
    assert short["C2"].value == pr.codes[0]
    # top-3 marks: the range row has its best cell highlighted
    rr = next(r for r in range(3, short.max_row + 1) if short.cell(row=r, column=2).value == "wltc_range_km")
    best = max(range(len(pr.kept)), key=lambda i: pr.kept["wltc_range_km"].iloc[i])
    assert short.cell(row=rr, column=3 + best).fill.fgColor.rgb.endswith("9BC2E6")
    val_sheet = wb["validation"]
    marks = {val_sheet.cell(row=r, column=2).value: val_sheet.cell(row=r, column=8).value
             for r in range(1, val_sheet.max_row + 1)
             if val_sheet.cell(row=r, column=6).value in ("research", "validation")}
    assert marks == {c.key: "met" if c.met else "missed" for c in val.checks}


def test_new_research_clears_the_shortlist_but_keeps_the_choice(tmp_path, db):
    s = Study.create("redo", folder=tmp_path, targets=TARGETS)
    research(s, db)
    prioritize(s, db, Priorities())
    choose_architecture(s, code="1111111011011")
    assert s.choice["in_shortlist"] is (("1111111011011") in [r["code"] for r in s.priorities["architectures"]])
    research(s, db, targets=Targets((Target("curb_mass_kg", 1000, 5000),)))
    assert s.priorities is None and s.choice["code"] == "1111111011011"
    with pytest.raises(InputError, match="no shortlist yet"):
        choose_architecture(s, rank=1)
    with pytest.raises(InputError, match="position 1"):
        choose_architecture(s, code="9111111011011")


def test_replay_recomputes_the_stages_of_a_saved_study(tmp_path, db, db_path):
    s = Study.create("replayed", folder=tmp_path, targets=TARGETS)
    loads = []

    def frame():
        loads.append(1)
        return db

    empty = replay_study(Study.open("replayed", folder=tmp_path), frame)
    assert empty.research is None and empty.priority_result is None and empty.vehicle is None and loads == []
    res = research(s, db, db_path=db_path)
    pr = prioritize(s, db, Priorities(range=3, price=2), method="equal", db_path=db_path)
    choose_architecture(s, rank=1)
    rep = replay_study(Study.open("replayed", folder=tmp_path), frame, db_path=db_path)
    assert loads == [1]  # the database is read once, only because the study has a research stage
    assert sorted(rep.research.codes) == sorted(res.codes)
    assert rep.priorities == Priorities(range=3, price=2) and rep.method == "equal"
    assert list(rep.priority_result.codes) == list(pr.codes)
    assert rep.code == pr.codes[0] and rep.vehicle.name == f"replayed ({pr.codes[0]})"


def test_cost_target_is_never_dropped_silently(tmp_path):
    """The cost of the chosen architecture is the catalog's; when it cannot be had, validation says so."""
    s = Study.create("costed", folder=tmp_path, targets=Targets((Target("cost_usd", None, 60000.0),)))
    choose_architecture(s, code="1111111011011")
    s.choice["code"] = "9111111011011"  # e.g. the catalog lost that battery since the choice
    with pytest.raises(InputError, match="cost target needs the catalog cost of architecture 9111111011011"):
        validate_study(s)


# --------------------------------------------------------------------------- CLI
def _cli(*args: str):
    from bevtarget.cli import app

    return CliRunner().invoke(app, list(args))


@pytest.mark.parametrize("cmd", ["targets", "priorities", "choose", "validate", "casestudy"])
def test_help(cmd):
    r = _cli(cmd, "--help")
    assert r.exit_code == 0 and "--json" in r.output


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::bevtarget.database.DatabaseWarning")
def test_cli_stages(tmp_path, db_path):
    common = ["--studies", str(tmp_path)]
    r = _cli("targets", "CLI study", "-t", "curb_mass_kg=1800:2800", "-t", "wltc_range_km=250:",
             "-v", "drag_coefficient=:0.314", "--db", str(db_path), *common, "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["study"] == "CLI_study" and d["count"] > 0 and len(d["architectures"]) == d["count"]
    r = _cli("targets", "CLI study", "--db", str(db_path), *common)  # table, same targets: no question
    assert r.exit_code == 0 and "architectures meet every research target" in r.output
    r = _cli("targets", "CLI study", "-t", "curb_mass_kg=1000:2000", "--db", str(db_path), *common)
    assert r.exit_code == 2 and "--force" in r.output  # other targets on an existing study: not without asking
    r = _cli("priorities", "CLI study", "-r", "2", "--db", str(db_path), *common, "--json")
    assert r.exit_code == 0, r.output
    pri = json.loads(r.stdout)
    assert pri["priorities"] == {"performance": 1, "range": 2, "price": 1} and pri["count"] > 0
    r = _cli("priorities", "CLI study", "-r", "2", "--db", str(db_path), *common)
    assert r.exit_code == 0 and "Shortlist" in r.output
    r = _cli("choose", "CLI study", "--rank", "1", *common, "--json")
    assert r.exit_code == 0, r.output
    ch = json.loads(r.stdout)
    assert ch["choice"]["code"] == pri["architectures"][0]["code"] and "body.xlsx" in ch["workbooks"]
    r = _cli("choose", "CLI study", "--rank", "1", *common)
    assert r.exit_code == 2 and "may hold your edits" in r.output
    r = _cli("validate", "CLI study", *common, "--json")
    assert r.exit_code == 0, r.output
    val = json.loads(r.stdout)
    assert {c["key"] for c in val["checks"]} == {"curb_mass_kg", "wltc_range_km", "drag_coefficient"}
    assert val["plots"]["wltc"].endswith("trace_wltc.png")
    r = _cli("validate", "CLI study", *common)
    assert r.exit_code == 0 and "Targets of CLI_study" in r.output and "Status" in r.output


@pytest.mark.filterwarnings("ignore::bevtarget.database.DatabaseWarning")
def test_cli_bad_input_is_a_message_not_a_traceback(tmp_path, db_path):
    common = ["--db", str(db_path), "--studies", str(tmp_path)]
    r = _cli("targets", "x", "-t", "curb_mass_kg=3000:1500", *common)
    assert r.exit_code == 2 and "above max" in r.output and "Traceback" not in r.output
    r = _cli("targets", "x", "-t", "t_0_100_kmh_s=:3.5", *common)
    assert r.exit_code == 2 and "did you mean" in r.output and "t_0_100kmh_s" in r.output
    r = _cli("targets", "../../etc", *common)
    assert r.exit_code == 2 and "outside" in r.output
    r = _cli("priorities", "nobody", *common)
    assert r.exit_code == 2 and "no study 'nobody'" in r.output
    r = _cli("validate", "x", "--studies", str(tmp_path))
    assert r.exit_code == 2 and "no study" in r.output
    assert not (tmp_path.parent / "etc").exists()


def test_later_stages_record_their_results_in_the_study(tmp_path):
    s = Study.create("later", folder=tmp_path)
    s.record_result("sensitivity", [{"parameter": "body.drag_coefficient", "wltc_range_km_pct_per_pct": -0.31}],
                    ["Cx +1 % -> WLTC range -0.31 %"])
    again = Study.open("later", folder=tmp_path)
    assert again.results["sensitivity"]["rows"] == [{"parameter": "body.drag_coefficient",
                                                     "wltc_range_km_pct_per_pct": -0.31}]
    ws = load_workbook(again.workbook_path)["sensitivity"]
    assert ws["A1"].value == "Cx +1 % -> WLTC range -0.31 %"
    for bad in ("log", "a/b", "x" * 32, ""):
        with pytest.raises(InputError, match="result name"):
            s.record_result(bad, [])
