"""Export the architecture database to Parquet, CSV or an Excel workbook (thesis Table 12 layout).

The workbook has three header groups, as the thesis's database table: component codes
(grey), main parameters (green), performance and range results (yellow), then notes
(status, error, why a figure is empty). Labels carry their units ("WLTC (EU) range [km]").
Default layout: one architecture per row, which Excel can sort and filter (864 rows);
``layout="columns"`` writes the thesis's orientation (one architecture per column).
Every file is written to a temporary name and moved into place, so an interrupted
export never leaves half a file.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import pandas as pd

from bevtarget import units
from bevtarget.database import store
from bevtarget.database.query import _path, reasons_of
from bevtarget.errors import InputError
from bevtarget.units import FIGURE_LABELS

FORMATS = ("parquet", "csv", "excel")
_SUFFIX = {".parquet": "parquet", ".pq": "parquet", ".csv": "csv", ".xlsx": "excel"}

# the labels are the registry's (bevtarget.units); the workbook uses the thesis's Table 12 wording
CODE_LABELS: dict[str, str] = units.CODE_LABELS
PARAMETER_LABELS: dict[str, str] = {k: units.label(k, thesis=True) for k in units.PARAMETER_LABELS}
NOTE_LABELS: dict[str, str] = units.NOTE_LABELS
GROUP_TITLES = {"codes": "Component codes", "parameters": "Main parameters",
                "figures": "Performance and range results", "notes": "Notes"}
GROUP_FILLS = {"codes": "D9D9D9", "parameters": "C6E0B4", "figures": "FFE699", "notes": "F2F2F2"}  # thesis colours
_FORMATS = {"s": "0.00", "km/h": "0.0", "km": "0", "Wh/km": "0.0", "kWh": "0.0", "kg": "0", "-": "0.000",
            "kW": "0.0", "A": "0", "V": "0", "%": "0.0", "min": "0.0", "m": "0.000", "m²": "0.00", "W": "0",
            "USD": "#,##0", "kg/t": "0.0", "m/s²": "0.00"}


def label_for(key: str) -> str:
    """Display label with unit for any column key ("Label [unit]"; thesis wording where it has one)."""
    return units.label(key, thesis=True)


def _unit(label: str) -> str:
    return units.unit_of_label(label)


def _resolve_format(out: Path, fmt: str | None) -> str:
    if fmt is None:
        fmt = _SUFFIX.get(out.suffix.lower())
        if fmt is None:
            raise InputError(f"--out {out}: cannot tell the format from the suffix '{out.suffix}'; "
                             f"use .parquet, .csv or .xlsx, or give --format ({', '.join(FORMATS)})")
    fmt = fmt.lower()
    if fmt in ("xlsx", "xls"):
        fmt = "excel"
    if fmt not in FORMATS:
        import difflib

        near = difflib.get_close_matches(fmt, FORMATS, 1)
        raise InputError(f"--format: unknown format '{fmt}'" + (f" (did you mean '{near[0]}'?)" if near else "")
                         + f"; allowed: {', '.join(FORMATS)}")
    return fmt


def _tmp(out: Path) -> Path:
    return out.with_name(f".{out.name}.tmp{os.getpid()}{out.suffix}")


def export_database(out: str | Path, fmt: str | None = None, path: str | Path | None = None, *,
                    layout: str = "rows") -> Path:
    """Write the architectures table (and its metadata) to ``out``.

    Parameters
    ----------
    out : str or Path
        Output file.
    fmt : {"parquet", "csv", "excel"}, optional
        Default: from the suffix of ``out`` (.parquet, .csv, .xlsx).
    path : str or Path, optional
        Database file (default ``bevtarget.paths.default_db_path()``).
    layout : {"rows", "columns"}
        Excel only: one architecture per row (default) or per column (thesis Table 12).

    Returns
    -------
    Path
        The file written. Parquet keeps the metadata in the file's key-value metadata
        (key ``bevtarget``); CSV is the bare table; Excel adds the sheets "Metadata" and
        "Columns" (key, label, unit, group of every column).
    """
    out = Path(out)
    fmt = _resolve_format(out, fmt)
    if layout not in ("rows", "columns"):
        raise InputError(f"--layout: must be 'rows' or 'columns', got '{layout}'")
    db = _path(path)
    if not db.exists():
        raise InputError(f"{db}: no architecture database here; run `bevtarget db build` first")
    con = store.connect(db, read_only=True)
    try:
        if not store.has_tables(con):
            raise InputError(f"{db}: the database holds no architectures yet; run `bevtarget db build`")
        query = f"SELECT * FROM {store.TABLE} ORDER BY ordinal NULLS LAST, code"
        meta = store.read_metadata(con)
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = _tmp(out)
        try:
            if fmt == "parquet":
                import pyarrow.parquet as pq

                tbl = con.sql(query).to_arrow_table()
                tbl = tbl.replace_schema_metadata({**(tbl.schema.metadata or {}),
                                                   b"bevtarget": json.dumps(meta, sort_keys=True).encode()})
                pq.write_table(tbl, tmp)
            elif fmt == "csv":
                con.execute(f"COPY ({query}) TO '{_sql_str(tmp)}' (HEADER, DELIMITER ',')")
            else:
                _write_excel(con.execute(query).df(), meta, tmp, layout)
            os.replace(tmp, out)
        finally:
            if tmp.exists():
                tmp.unlink()
    finally:
        con.close()
    return out


def _sql_str(p: Path) -> str:
    return str(p).replace("'", "''")


def column_groups(df: pd.DataFrame, meta: dict[str, str]) -> list[tuple[str, list[str]]]:
    """(group, columns) for the workbook, from the column groups the build recorded."""
    try:
        groups = json.loads(meta.get("columns", "{}"))
    except ValueError:
        groups = {}
    codes = ["code", *store.CODE_FIELDS]
    figures = [c for c in groups.get("figures", list(FIGURE_LABELS)) if c in df.columns]
    params = [c for c in df.columns if c not in codes and c not in figures and c != "ordinal"
              and c not in store.BOOK_COLUMNS]
    # thesis order for the known parameters, then the others as the build stored them
    known = list(PARAMETER_LABELS)
    params.sort(key=lambda c: (0, known.index(c)) if c in known else (1, list(df.columns).index(c)))
    return [("codes", [c for c in codes if c in df.columns]), ("parameters", params),
            ("figures", figures), ("notes", ["status", "error", "reasons"])]


def _cell_value(key: str, v: Any) -> Any:
    if v is None or (isinstance(v, float) and v != v):
        return None
    if key == "reasons":
        d = reasons_of({"reasons": v})
        return "; ".join(f"{label_for(k)}: {why}" for k, why in d.items()) or None
    if hasattr(v, "item"):
        v = v.item()
    return v


def _write_excel(df: pd.DataFrame, meta: dict[str, str], out: Path, layout: str) -> None:
    from openpyxl import Workbook
    from openpyxl.comments import Comment
    from openpyxl.styles import Alignment, Border, Font, PatternFill, Side
    from openpyxl.utils import get_column_letter

    groups = column_groups(df, meta)
    cols = [(g, c) for g, cs in groups for c in cs]
    wb = Workbook()
    ws = wb.active
    ws.title = "Architectures"
    bold = Font(bold=True)
    wrap = Alignment(wrap_text=True, vertical="center", horizontal="center")
    thin = Side(style="thin", color="808080")
    fills = {g: PatternFill("solid", fgColor=GROUP_FILLS[g]) for g in GROUP_FILLS}
    records = df.to_dict("records")
    reasons = [reasons_of(r) for r in records]

    def place(item: int, arch: int) -> tuple[int, int]:
        """(row, column) of column-item ``item`` of architecture ``arch`` (both 0-based, data area)."""
        return (arch + 3, item + 1) if layout == "rows" else (item + 1, arch + 3)

    # headers: group titles, then labels with units
    start = 0
    for g, cs in groups:
        if not cs:
            continue
        end = start + len(cs) - 1
        if layout == "rows":
            ws.cell(1, start + 1, GROUP_TITLES[g])
            if end > start:
                ws.merge_cells(start_row=1, start_column=start + 1, end_row=1, end_column=end + 1)
            cell = ws.cell(1, start + 1)
        else:
            ws.cell(start + 1, 1, GROUP_TITLES[g])
            if end > start:
                ws.merge_cells(start_row=start + 1, start_column=1, end_row=end + 1, end_column=1)
            cell = ws.cell(start + 1, 1)
        cell.font, cell.fill, cell.alignment = bold, fills[g], wrap
        start = end + 1
    for i, (g, c) in enumerate(cols):
        cell = ws.cell(2, i + 1) if layout == "rows" else ws.cell(i + 1, 2)
        cell.value = label_for(c)
        cell.font, cell.fill, cell.alignment = bold, fills[g], wrap
        cell.border = Border(bottom=thin) if layout == "rows" else Border(right=thin)

    fmts = [_FORMATS.get(_unit(label_for(c)), "General") if g in ("parameters", "figures") else "General"
            for g, c in cols]
    for a, (rec, why) in enumerate(zip(records, reasons, strict=True)):
        for i, (_, c) in enumerate(cols):
            r, k = place(i, a)
            v = _cell_value(c, rec.get(c))
            cell = ws.cell(r, k, v)
            if fmts[i] != "General" and isinstance(v, float):
                cell.number_format = fmts[i]
            if v is None and c in why:
                cell.comment = Comment(why[c], "bevtarget")
    if layout == "rows":
        ws.freeze_panes = "B3"
        ws.auto_filter.ref = f"A2:{get_column_letter(len(cols))}{len(records) + 2}"
        ws.row_dimensions[2].height = 60
        for i, (_, c) in enumerate(cols):
            ws.column_dimensions[get_column_letter(i + 1)].width = 16 if c != "reasons" else 60
    else:
        ws.freeze_panes = "C2"
        ws.column_dimensions["A"].width = 18
        ws.column_dimensions["B"].width = 40
        for a in range(len(records)):
            ws.column_dimensions[get_column_letter(a + 3)].width = 15

    mws = wb.create_sheet("Metadata")
    mws.append(["key", "value"])
    for k in sorted(meta):
        mws.append([k, meta[k]])
    mws.column_dimensions["A"].width = 22
    mws.column_dimensions["B"].width = 100
    cws = wb.create_sheet("Columns")
    cws.append(["key", "label", "unit", "group"])
    for g, c in cols:
        lab = label_for(c)
        cws.append([c, lab, _unit(lab), GROUP_TITLES[g]])
    for cell in (*mws[1], *cws[1]):
        cell.font = bold
    wb.save(out)
