"""Read the architecture database: as a DataFrame, or a summary of what it holds."""

from __future__ import annotations

import json
import warnings
from pathlib import Path
from typing import Any

import pandas as pd

import bevtarget
from bevtarget.database import store
from bevtarget.errors import InputError
from bevtarget.procedures.gate import GATE_VERSION


class DatabaseWarning(UserWarning):
    """The database is incomplete or was built with another catalog or model version."""


def _path(path: str | Path | None) -> Path:
    from bevtarget.paths import default_db_path

    return Path(path) if path is not None else default_db_path()


def _decode(value: str) -> Any:
    """JSON objects and lists decoded; scalars stay the strings they were written as."""
    if not isinstance(value, str) or not value.startswith(("{", "[")):
        return value
    try:
        return json.loads(value)
    except (TypeError, ValueError):
        return value


def _current() -> dict[str, str]:
    """Catalog hash and model version of the installed bevtarget (what a build would use now)."""
    from bevtarget.catalog import load_catalog

    return {"catalog_hash": str(load_catalog().content_hash), "model_version": str(bevtarget.MODEL_VERSION)}


def database_info(path: str | Path | None = None, *, check_current: bool = True) -> dict[str, Any]:
    """What the database file holds.

    Returns
    -------
    dict
        ``path``, ``exists``; and when it exists: ``architectures`` (rows), ``complete``
        (rows 'ok' or 'failed'), ``ok``, ``failed``, ``space_size`` (architectures in the
        space it was built for), ``missing`` (space_size - complete), ``metadata`` (every
        entry, JSON values decoded), ``matches_current`` (same catalog hash and model
        version as the installed bevtarget) with ``mismatch`` lines. While a build is
        writing the file (DuckDB then refuses readers) only ``building`` (its progress:
        pid, done, total, timestamps) is returned besides ``path`` and ``exists``.
    """
    p = _path(path)
    out: dict[str, Any] = {"path": str(p), "exists": p.exists()}
    if not p.exists():
        return out
    try:
        con = store.connect(p, read_only=True)
    except store.DatabaseBusy:
        out["building"] = store.read_progress(p) or {"state": "the file is locked by another process"}
        return out
    try:
        if not store.has_tables(con):
            out.update({"architectures": 0, "complete": 0, "ok": 0, "failed": 0, "metadata": {}})
            return out
        counts = dict(con.execute(f"SELECT status, count(*) FROM {store.TABLE} GROUP BY status").fetchall())
        meta = {k: _decode(v) for k, v in store.read_metadata(con).items()}
    finally:
        con.close()
    n = int(sum(counts.values()))
    ok, failed = int(counts.get("ok", 0)), int(counts.get("failed", 0))
    out.update({"architectures": n, "complete": ok + failed, "ok": ok, "failed": failed})
    space = meta.get("space_size")
    if space is not None:
        out["space_size"] = int(space)
        out["missing"] = max(int(space) - (ok + failed), 0)
    out["metadata"] = meta
    if check_current:
        cur = _current()
        mism = [f"{k}: file {str(meta.get(k))!r}, installed {v!r}" for k, v in cur.items() if str(meta.get(k)) != v]
        gate_v = (meta.get("settings") or {}).get("result_gate") if isinstance(meta.get("settings"), dict) else None
        if meta.get("settings") and gate_v != GATE_VERSION:  # built before (or with another) result gate
            mism.append(f"result gate: file {gate_v!r}, installed {GATE_VERSION!r} (figures of runs that are not "
                        "valid may be stored as numbers; rebuild with `bevtarget db build --force`)")
        out["matches_current"] = not mism
        out["mismatch"] = mism
    return out


def _notify(msg: str, console: Any | None) -> None:
    if console is not None:
        console.print(f"[yellow]note:[/] {msg}", highlight=False, soft_wrap=True)
    else:
        warnings.warn(msg, DatabaseWarning, stacklevel=3)


def open_database(path: str | Path | None = None, *, console: Any | None = None) -> pd.DataFrame:
    """The architectures table as a DataFrame (space order). Reading never builds.

    Parameters
    ----------
    path : str or Path, optional
        Database file; default ``bevtarget.paths.default_db_path()``
        (``$BEVTARGET_HOME/architectures.duckdb``).
    console : rich.console.Console, optional
        Print the notes below on this console; default: ``DatabaseWarning`` warnings.

    Raises
    ------
    InputError
        When the file does not exist or holds no architectures: build it first with
        ``bevtarget db build`` (or ``bevtarget.database.ensure_database``).

    Notes
    -----
    An incomplete file (an interrupted or ``--limit`` build) or one built with another
    catalog or model version is returned as it is, with a note that says how to complete or
    rebuild it.
    """
    p = _path(path)
    if not has_rows(p):
        raise InputError(f"{p}: no architecture database here; run `bevtarget db build` to create it")
    con = store.connect(p, read_only=True)
    try:
        df = con.execute(f"SELECT * FROM {store.TABLE} ORDER BY ordinal NULLS LAST, code").df()
    finally:
        con.close()
    info = database_info(p)
    if info.get("missing"):
        _notify(f"{p} holds {info['complete']} of {info['space_size']} architectures; "
                "run `bevtarget db build` to complete it", console)
    if info.get("mismatch"):
        _notify(f"{p} was built with another catalog or model ({'; '.join(info['mismatch'])}); "
                "run `bevtarget db build --force` to rebuild it", console)
    return df


def has_rows(p: Path) -> bool:
    """Whether the database file ``p`` exists and holds at least one architecture."""
    if not p.exists():
        return False
    con = store.connect(p, read_only=True)
    try:
        return store.has_tables(con) and bool(con.execute(f"SELECT count(*) FROM {store.TABLE}").fetchone()[0])
    finally:
        con.close()


def reasons_of(row: pd.Series | dict[str, Any]) -> dict[str, str]:
    """The reasons (figure -> why it is NULL) of one row of ``open_database``."""
    raw = row.get("reasons") if hasattr(row, "get") else None
    if not raw:
        return {}
    try:
        d = json.loads(raw)
    except (TypeError, ValueError):
        return {}
    return {str(k): str(v) for k, v in d.items()}
