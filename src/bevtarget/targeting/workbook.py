"""The study workbook (``NAME.xlsx``): what a person reads; ``study.json`` is what bevtarget reads.

Sheets, in order (each appears once its stage has run):

* ``study`` — name, dates, versions, database, where each stage stands, the summaries;
* ``targets`` — key, label, unit, min, max, stage;
* ``architectures`` — the research matches, one row per architecture, the thesis's three
  sections (grey component codes, green main parameters, yellow results);
* ``nearest misses`` — the closest architectures that miss a target, by how much;
* ``priorities`` — the levels, the cluster parts and which levels each priority keeps;
* ``shortlist`` — the kept architectures as columns, figures as rows (thesis Table 29),
  the top 3 of each row highlighted;
* ``choice`` — the chosen architecture and its vehicle folder;
* ``validation`` — the last validation: every target met/missed with its margin, then the
  full status; ``validation history`` — one row per validation run;
* one sheet per recorded later-stage result (``Study.record_result``: sensitivity, optimization...);
* ``log`` — every stage run, with time.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from openpyxl import Workbook
from openpyxl.styles import Alignment, Font, PatternFill
from openpyxl.utils import get_column_letter

import bevtarget
from bevtarget.targeting.priorities import DIMENSIONS
from bevtarget.targeting.targets import CODE_FIELDS, PARAMETER_LABELS, label, unit

BOLD = Font(bold=True)
FILLS = {"ids": PatternFill("solid", fgColor="D9D9D9"), "params": PatternFill("solid", fgColor="C6E0B4"),
         "results": PatternFill("solid", fgColor="FFE699"), "head": PatternFill("solid", fgColor="DDDDDD"),
         "top3": PatternFill("solid", fgColor="9BC2E6"), "met": PatternFill("solid", fgColor="C6EFCE"),
         "missed": PatternFill("solid", fgColor="FFC7CE"), "misc": PatternFill("solid", fgColor="F2F2F2")}


def _section(col: str) -> str:
    if col == "code" or col in CODE_FIELDS or col == "rank":
        return "ids"
    if col in PARAMETER_LABELS:
        return "params"
    if col.endswith("_level") or col in ("cluster", "score"):
        return "misc"
    return "results"


def _widths(ws: Any, widths: dict[int, float]) -> None:
    for j, w in widths.items():
        ws.column_dimensions[get_column_letter(j)].width = w


def _kv(ws: Any, rows: list[tuple[str, Any]], start: int = 1) -> int:
    r = start
    for k, v in rows:
        ws.cell(row=r, column=1, value=k).font = BOLD
        ws.cell(row=r, column=2, value=v)
        r += 1
    return r


def _num_fmt(col: str) -> str:
    u = unit(col)
    return {"s": "0.00", "km": "0", "Wh/km": "0.0", "kWh": "0.0", "kg": "0", "km/h": "0", "USD": "#,##0",
            "m": "0.000", "m²": "0.00", "W": "0", "kg/t": "0.0"}.get(u, "0.000" if not col.endswith(
                ("_series", "_parallel")) and col not in CODE_FIELDS else "0")


def _table(ws: Any, records: list[dict[str, Any]], columns: list[str], start_row: int = 1) -> None:
    """Rows = architectures; row 1 section names, row 2 labels, row 3 keys, then values."""
    titles = {"ids": "Components IDs", "params": "Main parameters", "results": "Performance and range results",
              "misc": "Clusters"}
    prev = None
    for j, c in enumerate(columns, 1):
        sec = _section(c)
        cell = ws.cell(row=start_row, column=j, value=titles[sec] if sec != prev else None)
        cell.fill, cell.font = FILLS[sec], BOLD
        prev = sec
        lab = ws.cell(row=start_row + 1, column=j, value=label(c) if c not in ("rank", "code") else c.capitalize())
        lab.fill, lab.font = FILLS[sec], BOLD
        lab.alignment = Alignment(wrap_text=True, vertical="top")
        ws.cell(row=start_row + 2, column=j, value=c).font = Font(italic=True, color="808080")
    for i, rec in enumerate(records):
        for j, c in enumerate(columns, 1):
            cell = ws.cell(row=start_row + 3 + i, column=j, value=rec.get(c))
            if isinstance(rec.get(c), float):
                cell.number_format = _num_fmt(c)
    ws.freeze_panes = ws.cell(row=start_row + 3, column=2)
    ws.row_dimensions[start_row + 1].height = 45
    _widths(ws, {j: (16 if c == "code" else 11) for j, c in enumerate(columns, 1)})


def _shortlist_sheet(ws: Any, pri: dict[str, Any]) -> None:
    """Thesis Table 29 layout: figures as rows, architectures as columns, top 3 per row highlighted."""
    recs = pri.get("architectures", [])
    cols = [c for c in pri.get("columns", []) if c not in ("rank", "code")]
    top3 = pri.get("top3", {})
    ws.cell(row=1, column=1, value="Architecture").font = BOLD
    ws.cell(row=1, column=2, value="key").font = BOLD
    ws.cell(row=2, column=1, value="Code").font = BOLD
    for i, rec in enumerate(recs):
        ws.cell(row=1, column=3 + i, value=f"#{rec.get('rank', i + 1)}").font = BOLD
        ws.cell(row=2, column=3 + i, value=rec.get("code")).font = BOLD
    for r, c in enumerate(cols, 3):
        sec = _section(c)
        a = ws.cell(row=r, column=1, value=label(c))
        a.fill = FILLS[sec]
        ws.cell(row=r, column=2, value=c).font = Font(italic=True, color="808080")
        flags = top3.get(c, [])
        for i, rec in enumerate(recs):
            cell = ws.cell(row=r, column=3 + i, value=rec.get(c))
            if isinstance(rec.get(c), float):
                cell.number_format = _num_fmt(c)
            if i < len(flags) and flags[i]:
                cell.fill, cell.font = FILLS["top3"], BOLD
    n = len(cols) + 4
    ws.cell(row=n, column=1, value="Highlighted (blue, bold): the top 3 of each row among the kept architectures "
                                   "(lower is better for times, consumption, mass, cost, Cx; higher for range, "
                                   "speed, efficiency; rows with no better direction are not marked).")
    ws.freeze_panes = "C3"
    _widths(ws, {1: 46, 2: 30, **{3 + i: 15 for i in range(len(recs))}})


def _priorities_sheet(ws: Any, pri: dict[str, Any]) -> None:
    p = pri.get("priorities", {})
    r = _kv(ws, [("Performance priority", p.get("performance")), ("Range priority", p.get("range")),
                 ("Price priority", p.get("price")), ("Clustering", pri.get("method")),
                 ("Parts span (architectures)", pri.get("n_reference")), ("Kept", pri.get("count")),
                 ("Of (research matches)", pri.get("n_input"))])
    r += 1
    heads = ["dimension", "column", "better", "min", "edge 1", "edge 2", "max", "levels kept"]
    for j, h in enumerate(heads, 1):
        c = ws.cell(row=r, column=j, value=h)
        c.font, c.fill = BOLD, FILLS["head"]
    for dim, (col, sign) in DIMENSIONS.items():
        r += 1
        e = pri.get("edges", {}).get(dim, [None] * 4)
        vals = [dim, label(col), "higher" if sign > 0 else "lower", *e, ", ".join(map(str, pri.get("kept_levels", {}).get(dim, [])))]
        for j, v in enumerate(vals, 1):
            ws.cell(row=r, column=j, value=v)
    r += 2
    for line in ("Levels: each dimension is cut in three parts (equal: equal width between the database's min and "
                 "max; tertile: at its 1/3 and 2/3 quantiles). Level 3 = the best third (fastest, longest range, "
                 "cheapest), level 1 = the worst.",
                 "Priority p on a dimension keeps levels p..3: priority 1 keeps all, 2 keeps levels 2-3, 3 keeps "
                 "only level 3. An architecture is kept when every dimension keeps it.",
                 "Score = sum(p_d x m_d) / sum(p_d), m_d = merit 0..1 over the database span (1 = best)."):
        ws.cell(row=r, column=1, value=line)
        r += 1
    r += 1
    recs = pri.get("clusters", [])
    heads = ["code", "performance_level", "range_level", "price_level", "cluster", "score", "kept"]
    for j, h in enumerate(heads, 1):
        c = ws.cell(row=r, column=j, value=h)
        c.font, c.fill = BOLD, FILLS["head"]
    for rec in recs:
        r += 1
        for j, h in enumerate(heads, 1):
            c = ws.cell(row=r, column=j, value=rec.get(h))
            if h == "score":
                c.number_format = "0.000"
            if h == "kept":
                c.fill = FILLS["met"] if rec.get(h) else FILLS["missed"]
    _widths(ws, {1: 28, 2: 44, 3: 10, 4: 12, 5: 12, 6: 12, 7: 12, 8: 14})


def _validation_sheet(ws: Any, val: dict[str, Any]) -> None:
    r = _kv(ws, [("Vehicle", val.get("vehicle")), ("Validated", val.get("time")),
                 ("All targets met", "yes" if val.get("all_met") else "no"), ("Vehicle reference", val.get("vehicle_ref"))])
    r += 1
    heads = ["target", "key", "unit", "min", "max", "stage", "value", "met", "margin", "note"]
    for j, h in enumerate(heads, 1):
        c = ws.cell(row=r, column=j, value=h)
        c.font, c.fill = BOLD, FILLS["head"]
    for chk in val.get("checks", []):
        r += 1
        row = [chk.get("label"), chk.get("key"), chk.get("unit"), chk.get("min"), chk.get("max"), chk.get("stage"),
               chk.get("value"), "met" if chk.get("met") else "missed", chk.get("margin"), chk.get("note")]
        for j, v in enumerate(row, 1):
            c = ws.cell(row=r, column=j, value=v)
            if j == 8:
                c.fill = FILLS["met"] if chk.get("met") else FILLS["missed"]
    r += 1
    ws.cell(row=r, column=1, value="margin: distance to the nearest bound in the unit; >= 0 met by, < 0 missed by.")
    r += 2
    for j, h in enumerate(["status figure", "key", "unit", "value", "note"], 1):
        c = ws.cell(row=r, column=j, value=h)
        c.font, c.fill = BOLD, FILLS["head"]
    reasons = val.get("reasons", {})
    for k, v in val.get("figures", {}).items():
        r += 1
        for j, x in enumerate([label(k), k, unit(k), v, reasons.get(k, "")], 1):
            ws.cell(row=r, column=j, value=x)
    r += 2
    ws.cell(row=r, column=1, value="Plots").font = BOLD
    for k, p in val.get("plots", {}).items():
        r += 1
        ws.cell(row=r, column=1, value=k)
        ws.cell(row=r, column=2, value=p)
    _widths(ws, {1: 46, 2: 34, 3: 8, 4: 12, 5: 12, 6: 11, 7: 12, 8: 8, 9: 10, 10: 50})


def write_study_workbook(study: Any, path: Path) -> Path:
    """Render ``study`` (a ``bevtarget.targeting.study.Study``) into an .xlsx at ``path``."""
    wb = Workbook()
    ws = wb.active
    ws.title = "study"
    res, pri, ch = study.research, study.priorities, study.choice
    stage = [
        ("Study (architecture name)", study.name), ("Created (UTC)", study.created_utc),
        ("Updated (UTC)", study.updated_utc), ("bevtarget", f"{bevtarget.__version__} (model {bevtarget.MODEL_VERSION})"),
        ("Machine-readable twin", "study.json (bevtarget reopens the study from it; this workbook is rewritten)"),
        ("1. Targets", f"{len(study.targets)} targets ({len(study.targets.research())} for the research)"),
        ("2. Research", f"{res['count']} of {res['n_total']} architectures match" if res else "not run"),
        ("3. Priorities", f"{pri['count']} kept" if pri else "not run"),
        ("4. Choice", f"{ch['code']} -> {ch['vehicle_folder']}" if ch else "not made"),
        ("5. Validation", f"{len(study.validations)} run(s); last: {study.validations[-1]['summary'][0]}"
         if study.validations else "not run"),
    ]
    if res and res.get("database"):
        db = res["database"]
        stage.append(("Database", f"{db.get('path', '(in memory)')}, {db.get('rows')} architectures"))
    r = _kv(ws, stage) + 1
    for title, rec in (("Research", res), ("Priorities", pri)):
        if rec:
            ws.cell(row=r, column=1, value=title).font = BOLD
            for line in rec.get("summary", []):
                r += 1
                ws.cell(row=r, column=2, value=line)
            r += 2
    _widths(ws, {1: 28, 2: 110})

    wt = wb.create_sheet("targets")
    heads = ["target", "key", "unit", "min", "max", "stage"]
    for j, h in enumerate(heads, 1):
        c = wt.cell(row=1, column=j, value=h)
        c.font, c.fill = BOLD, FILLS["head"]
    for i, t in enumerate(study.targets, 2):
        for j, v in enumerate([t.label, t.key, t.unit, t.min_value, t.max_value, t.stage], 1):
            wt.cell(row=i, column=j, value=v)
    wt.cell(row=len(study.targets) + 3, column=1,
            value="Bounds are inclusive, in the unit shown. 'research' targets filter the database; 'validation' "
                  "targets are checked only when the chosen vehicle is simulated.")
    _widths(wt, {1: 46, 2: 38, 3: 8, 4: 10, 5: 10, 6: 11})

    if res:
        _table(wb.create_sheet("architectures"), res.get("architectures", []), res.get("columns", []))
        near = res.get("nearest", [])
        if near:
            wn = wb.create_sheet("nearest misses")
            keys = [t["key"] for t in res.get("targets", [])]
            heads = ["code", "distance"] + [x for k in keys for x in (k, f"{k}_miss")]
            for j, h in enumerate(heads, 1):
                lab = h if h in ("code", "distance") else (
                    f"{label(h[:-5])}: missed by" if h.endswith("_miss") else label(h))
                c = wn.cell(row=1, column=j, value=lab)
                c.font, c.fill = BOLD, FILLS["head"]
                c.alignment = Alignment(wrap_text=True)
            for i, rec in enumerate(near, 2):
                for j, h in enumerate(heads, 1):
                    v = rec.get(h)
                    wn.cell(row=i, column=j, value="not reached" if v is None and h.endswith("_miss") else v)
            wn.cell(row=len(near) + 3, column=1, value="distance = sum over targets of (how far outside the bounds) / "
                    "(the target's width, or the database span of the column for one-sided targets)")
            wn.row_dimensions[1].height = 45
            _widths(wn, {1: 16, 2: 10, **{j: 14 for j in range(3, len(heads) + 1)}})
    if pri:
        _priorities_sheet(wb.create_sheet("priorities"), pri)
        _shortlist_sheet(wb.create_sheet("shortlist"), pri)
    if ch:
        wc = wb.create_sheet("choice")
        _kv(wc, [("Architecture code", ch.get("code")), ("Shortlist rank", ch.get("rank")),
                 ("On the shortlist", "yes" if ch.get("in_shortlist") else "no"),
                 ("Vehicle folder", ch.get("vehicle_folder")), ("Vehicle name", ch.get("vehicle_name")),
                 ("Chosen (UTC)", ch.get("time")),
                 ("Next", "edit the workbooks in the vehicle folder, then validate (bevtarget validate NAME)")])
        _widths(wc, {1: 22, 2: 90})
    if study.validations:
        _validation_sheet(wb.create_sheet("validation"), study.validations[-1])
        wh = wb.create_sheet("validation history")
        heads = ["time", "vehicle", "all met", "summary"]
        for j, h in enumerate(heads, 1):
            c = wh.cell(row=1, column=j, value=h)
            c.font, c.fill = BOLD, FILLS["head"]
        for i, v in enumerate(study.validations, 2):
            for j, x in enumerate([v.get("time"), v.get("vehicle"), "yes" if v.get("all_met") else "no",
                                   " | ".join(v.get("summary", []))], 1):
                wh.cell(row=i, column=j, value=x)
        _widths(wh, {1: 22, 2: 34, 3: 8, 4: 120})
    for name, rec in getattr(study, "results", {}).items():
        wr = wb.create_sheet(name[:31])
        r = 1
        for line in rec.get("summary", []):
            wr.cell(row=r, column=1, value=line)
            r += 1
        wr.cell(row=r, column=1, value=f"recorded {rec.get('time')}").font = Font(italic=True, color="808080")
        r += 2
        cols = rec.get("columns", [])
        for j, c in enumerate(cols, 1):
            h = wr.cell(row=r, column=j, value=label(c) if c in PARAMETER_LABELS or unit(c) else c)
            h.font, h.fill = BOLD, FILLS["head"]
            h.alignment = Alignment(wrap_text=True)
            wr.cell(row=r + 1, column=j, value=c).font = Font(italic=True, color="808080")
        for i, row in enumerate(rec.get("rows", []), r + 2):
            for j, c in enumerate(cols, 1):
                v = row.get(c)
                wr.cell(row=i, column=j, value=v if isinstance(v, str | int | float | bool) or v is None else str(v))
        _widths(wr, {j: 16 for j in range(1, len(cols) + 1)})
    wl = wb.create_sheet("log")
    for j, h in enumerate(["time (UTC)", "stage", "what happened"], 1):
        c = wl.cell(row=1, column=j, value=h)
        c.font, c.fill = BOLD, FILLS["head"]
    for i, e in enumerate(study.log, 2):
        for j, k in enumerate(("time", "action", "detail"), 1):
            wl.cell(row=i, column=j, value=e.get(k))
    _widths(wl, {1: 22, 2: 12, 3: 120})
    wb.save(path)
    return path
