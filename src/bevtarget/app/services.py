"""The app's access to the library: the database file, and the checks on what the user types.

No physics and no workflow logic: the stages call the same functions as the CLI
(``bevtarget.targeting.study``, ``bevtarget.targeting.validate``, ``bevtarget.sensitivity``,
``bevtarget.optimize``). What lives here is the part that is about the app itself:

* which database file the app uses (``$BEVTARGET_APP_DB`` set by ``bevtarget app --db``,
  else ``bevtarget.paths.default_db_path()``), and checking a path the user types before it
  is used (:func:`check_db_path`);
* reading the database once per file version (cached by path, size and modification time).
"""

from __future__ import annotations

import os
import threading
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from bevtarget.errors import InputError

DB_ENV = "BEVTARGET_APP_DB"
DB_SUFFIXES = (".duckdb", ".db")
#: bytes 8-11 of every DuckDB database file
DUCKDB_MAGIC = b"DUCK"


def initial_db_path() -> Path:
    """The database the app starts with: ``$BEVTARGET_APP_DB`` (``bevtarget app --db``) or the default."""
    env = os.environ.get(DB_ENV, "").strip()
    if env:
        return Path(env).expanduser().resolve()
    from bevtarget.paths import default_db_path

    return default_db_path().resolve()


def check_db_path(text: str, must_exist: bool = False) -> Path:
    """A database path typed by the user, checked before anything opens it.

    Rules: a file name ending in ``.duckdb`` (or ``.db``); no control characters; the folder
    it is in exists; an existing file must be a DuckDB database (its header says so) and not
    a folder. ``~`` is expanded; the path is made absolute.

    Raises
    ------
    InputError
        Saying which rule the path breaks.
    """
    raw = "" if text is None else str(text)
    s = raw.strip().strip('"').strip("'")
    if not s:
        raise InputError(["database file: empty; give the path of a .duckdb file"])
    if any(ord(c) < 32 for c in s):
        raise InputError([f"database file {raw!r}: contains control characters"])
    p = Path(s).expanduser()
    try:
        p = p.resolve()
    except (OSError, RuntimeError) as exc:
        raise InputError([f"database file {s}: cannot be resolved ({exc})"]) from None
    if p.suffix.lower() not in DB_SUFFIXES:
        raise InputError([f"database file {p}: must end with .duckdb (got '{p.suffix or 'no ending'}')"])
    if p.exists() and not p.is_file():
        raise InputError([f"database file {p}: is a folder, not a file"])
    if not p.parent.is_dir():
        raise InputError([f"database file {p}: the folder {p.parent} does not exist"])
    if p.exists():
        try:
            with p.open("rb") as fh:
                head = fh.read(16)
        except OSError as exc:
            raise InputError([f"database file {p}: cannot be read ({exc.strerror})"]) from None
        if head[8:12] != DUCKDB_MAGIC:
            raise InputError([f"database file {p}: is not a DuckDB database (wrong file header)"])
    elif must_exist:
        raise InputError([f"database file {p}: does not exist; build it first"])
    return p


def _signature(path: Path) -> tuple[str, int, int] | None:
    try:
        st = path.stat()
    except OSError:
        return None
    wal = path.with_name(path.name + ".wal")
    wal_m = wal.stat().st_mtime_ns if wal.exists() else 0
    return (str(path), st.st_mtime_ns + wal_m, st.st_size)


@dataclass(frozen=True)
class LoadedDatabase:
    """The architectures table and what the database layer said about it."""

    path: Path
    frame: pd.DataFrame
    info: dict[str, Any]
    notes: tuple[str, ...] = field(default_factory=tuple)


_CACHE: dict[tuple[str, int, int], LoadedDatabase] = {}
_LOCK = threading.Lock()


def database_info(path: Path) -> dict[str, Any]:
    """``bevtarget.database.database_info`` of the file (``exists`` False when there is none)."""
    from bevtarget.database import database_info as info

    return info(path)


def load_database(path: Path) -> LoadedDatabase:
    """The architectures table of ``path`` (read once per version of the file).

    Raises InputError when the file holds no architectures yet (build it first).
    """
    from bevtarget.database import DatabaseWarning, open_database

    sig = _signature(path)
    if sig is not None and sig in _CACHE:
        return _CACHE[sig]
    with _LOCK, warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DatabaseWarning)
        df = open_database(path)
        notes = tuple(str(w.message) for w in caught if issubclass(w.category, DatabaseWarning))
    info = database_info(path)
    loaded = LoadedDatabase(path, df, info, notes)
    sig = _signature(path)
    if sig is not None:
        _CACHE.clear()  # one version of one file at a time is plenty
        _CACHE[sig] = loaded
    return loaded


def build_database(path: Path, on_progress: Any, limit: int | None = None) -> Any:
    """Build (or complete) the database at ``path`` with the same function as ``bevtarget db build``."""
    from bevtarget.database import build_database as build

    return build(path, progress=False, on_progress=on_progress, limit=limit)


def studies_root() -> Path:
    from bevtarget.paths import studies_dir

    return studies_dir()


def existing_studies() -> list[str]:
    """Names of the studies in the studies folder (folders holding a study.json)."""
    from bevtarget.targeting.study import TWIN

    root = studies_root()
    return sorted(d.name for d in root.iterdir() if d.is_dir() and (d / TWIN).is_file())
