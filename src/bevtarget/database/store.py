"""The DuckDB file behind the architecture database: schema, metadata, batched writes.

One file, two tables:

``architectures``
    one row per architecture, primary key ``code``. Column groups: the 13 code fields
    (INTEGER), the architecture parameters, every status figure (DOUBLE, NULL when not
    reached or withheld by the result gate, ``procedures.gate``: its reason in ``reasons``
    then starts with "not valid: "), then bookkeeping (``reasons`` JSON text figure -> why, ``info`` JSON text,
    ``status`` 'ok'|'failed', ``error``, ``elapsed_ms``, ``computed_at``). Columns are
    added on first sight of a new key (``ALTER TABLE ... ADD COLUMN``), so a new figure in
    a later model version never breaks an old file.
``metadata``
    ``key VARCHAR PRIMARY KEY, value VARCHAR``: catalog hash/version, model version,
    package version, settings JSON, space size, column groups, timestamps.

Only one process writes (DuckDB allows one writer per file): the build's parent process.
Every batch is one transaction with ``INSERT OR REPLACE`` on the primary key, so a killed
build loses at most the batch in flight and never duplicates a row.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import duckdb
import pyarrow as pa

from bevtarget.errors import InputError

SCHEMA_VERSION = "1"
TABLE = "architectures"
META = "metadata"

# the Architecture fields, in code order (thesis Table 12)
CODE_FIELDS: tuple[str, ...] = (
    "hvbs", "vhcl", "aero", "whl_front", "whl_rear", "trsm_front", "mtr_front", "inv_front",
    "mtr_rear", "trsm_rear", "inv_rear", "n_mtr_front", "n_mtr_rear",
)
# bookkeeping columns, always last
BOOK_COLUMNS: dict[str, str] = {
    "reasons": "VARCHAR",
    "info": "VARCHAR",
    "status": "VARCHAR",
    "error": "VARCHAR",
    "elapsed_ms": "DOUBLE",
    "computed_at": "VARCHAR",
}
DONE_STATUSES = ("ok", "failed")

_ARROW = {"BIGINT": pa.int64(), "INTEGER": pa.int32(), "DOUBLE": pa.float64(), "VARCHAR": pa.string(),
          "BOOLEAN": pa.bool_()}


class DatabaseBusy(InputError):
    """The file is locked by another process (a build in progress)."""


def sql_type(value: Any) -> str:
    """The DuckDB column type for a Python value (None -> DOUBLE, the type of a missing figure)."""
    if isinstance(value, bool):
        return "BOOLEAN"
    if isinstance(value, int):
        return "BIGINT"
    if isinstance(value, str):
        return "VARCHAR"
    return "DOUBLE"


def _q(name: str) -> str:
    return '"' + name.replace('"', '""') + '"'


def connect(path: Path, *, read_only: bool = False) -> duckdb.DuckDBPyConnection:
    """Open the database file; a lock held by another process becomes a clear DatabaseBusy."""
    try:
        return duckdb.connect(str(path), read_only=read_only)
    except duckdb.IOException as exc:
        msg = str(exc)
        if "lock" in msg.lower():
            raise DatabaseBusy(
                f"{path}: the database is in use by another process (a `bevtarget db build` still running?); "
                "wait for it to finish or stop it, then try again"
            ) from None
        raise InputError(f"{path}: cannot open the database: {msg}") from None
    except duckdb.ConnectionException as exc:  # same process, already open with another mode
        raise DatabaseBusy(f"{path}: the database is open for writing in this process (a build running?): {exc}") from None
    except duckdb.Error as exc:
        raise InputError(f"{path}: not a readable bevtarget database ({exc})") from None


def has_tables(con: duckdb.DuckDBPyConnection) -> bool:
    names = {r[0] for r in con.execute("SELECT table_name FROM information_schema.tables").fetchall()}
    return TABLE in names and META in names


def create_tables(con: duckdb.DuckDBPyConnection, columns: Mapping[str, str]) -> None:
    """Create both tables (if missing) with the given non-key columns (name -> SQL type)."""
    cols = [f"{_q('code')} VARCHAR PRIMARY KEY", f"{_q('ordinal')} INTEGER"]
    cols += [f"{_q(c)} INTEGER" for c in CODE_FIELDS]
    cols += [f"{_q(c)} {t}" for c, t in columns.items() if c not in CODE_FIELDS and c not in BOOK_COLUMNS]
    cols += [f"{_q(c)} {t}" for c, t in BOOK_COLUMNS.items()]
    con.execute(f"CREATE TABLE IF NOT EXISTS {TABLE} ({', '.join(cols)})")
    con.execute(f"CREATE TABLE IF NOT EXISTS {META} (key VARCHAR PRIMARY KEY, value VARCHAR)")


def table_columns(con: duckdb.DuckDBPyConnection) -> dict[str, str]:
    """Column name -> SQL type of the architectures table, in table order."""
    rows = con.execute(
        "SELECT column_name, data_type FROM information_schema.columns WHERE table_name = ? ORDER BY ordinal_position",
        [TABLE],
    ).fetchall()
    return {r[0]: r[1] for r in rows}


def read_metadata(con: duckdb.DuckDBPyConnection) -> dict[str, str]:
    return dict(con.execute(f"SELECT key, value FROM {META}").fetchall())


def write_metadata(con: duckdb.DuckDBPyConnection, items: Mapping[str, Any]) -> None:
    """Upsert metadata entries (values that are not strings are stored as canonical JSON)."""
    for k, v in items.items():
        s = v if isinstance(v, str) else json.dumps(v, sort_keys=True)
        con.execute(f"INSERT OR REPLACE INTO {META} VALUES (?, ?)", [k, s])


def done_codes(con: duckdb.DuckDBPyConnection) -> set[str]:
    """Codes whose row is complete ('ok' or 'failed'): a resumed build skips them."""
    rows = con.execute(f"SELECT code FROM {TABLE} WHERE status IN {DONE_STATUSES}").fetchall()
    return {r[0] for r in rows}


def _clean_value(v: Any) -> Any:
    if hasattr(v, "item") and callable(v.item):  # numpy scalar
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def _ensure_columns(con: duckdb.DuckDBPyConnection, cols: dict[str, str], rows: list[dict[str, Any]]) -> None:
    """Add columns for keys never seen before; widen BIGINT to DOUBLE when a fraction arrives."""
    for row in rows:
        for k, v in row.items():
            if v is None:
                if k not in cols:
                    con.execute(f"ALTER TABLE {TABLE} ADD COLUMN {_q(k)} DOUBLE")
                    cols[k] = "DOUBLE"
                continue
            t = sql_type(v)
            if k not in cols:
                con.execute(f"ALTER TABLE {TABLE} ADD COLUMN {_q(k)} {t}")
                cols[k] = t
            elif cols[k] in ("BIGINT", "INTEGER") and t == "DOUBLE" and k not in CODE_FIELDS and k != "ordinal":
                con.execute(f"ALTER TABLE {TABLE} ALTER {_q(k)} TYPE DOUBLE")
                cols[k] = "DOUBLE"


def write_rows(con: duckdb.DuckDBPyConnection, rows: Iterable[dict[str, Any]],
               metadata: Mapping[str, Any] | None = None) -> int:
    """Write one batch of rows (and metadata updates) in a single transaction.

    ``INSERT OR REPLACE`` on the primary key ``code``: writing a row twice keeps one row.
    Returns the number of rows written.
    """
    by_code: dict[str, dict[str, Any]] = {}
    for r in rows:
        by_code[str(r["code"])] = {k: _clean_value(v) for k, v in r.items()}
    batch = list(by_code.values())
    if not batch and not metadata:
        return 0
    con.execute("BEGIN TRANSACTION")
    try:
        if batch:
            cols = table_columns(con)
            _ensure_columns(con, cols, batch)
            names = [c for c in cols if any(c in r for r in batch)]
            arrays = []
            for c in names:
                typ = _ARROW.get(cols[c].upper(), pa.string())
                vals = [r.get(c) for r in batch]
                if typ == pa.string():
                    vals = [None if v is None else str(v) for v in vals]
                elif typ == pa.float64():
                    vals = [None if v is None else float(v) for v in vals]
                arrays.append(pa.array(vals, type=typ))
            tbl = pa.Table.from_arrays(arrays, names=names)  # noqa: F841 - read by DuckDB by name
            con.register("_bevtarget_batch", tbl)
            try:
                col_list = ", ".join(_q(c) for c in names)
                con.execute(f"INSERT OR REPLACE INTO {TABLE} ({col_list}) SELECT {col_list} FROM _bevtarget_batch")
            finally:
                con.unregister("_bevtarget_batch")
        if metadata:
            write_metadata(con, metadata)
        con.execute("COMMIT")
    except BaseException:
        con.execute("ROLLBACK")
        raise
    return len(batch)


def clear(con: duckdb.DuckDBPyConnection) -> None:
    """Drop both tables (``--force`` rebuild), in one transaction."""
    con.execute("BEGIN TRANSACTION")
    con.execute(f"DROP TABLE IF EXISTS {TABLE}")
    con.execute(f"DROP TABLE IF EXISTS {META}")
    con.execute("COMMIT")


def atomic_write_json(path: Path, obj: Any) -> None:
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    tmp.write_text(json.dumps(obj, indent=1, sort_keys=True))
    os.replace(tmp, path)


def progress_path(db_path: Path) -> Path:
    """Side file where a running build publishes its progress (readable while the DB is locked)."""
    return db_path.with_name(db_path.name + ".progress.json")


def read_progress(db_path: Path) -> dict[str, Any] | None:
    """The progress of a build still running on this file, or None (no build, or its process is gone)."""
    p = progress_path(db_path)
    try:
        d = json.loads(p.read_text())
    except (OSError, ValueError):
        return None
    pid = int(d.get("pid", -1))
    try:
        os.kill(pid, 0)
    except (OSError, ValueError):
        return None
    return d
