"""Default locations. Everything lives under ``$BEVTARGET_HOME`` (default ``~/.bevtarget``)."""

from __future__ import annotations

import os
from pathlib import Path


def home_dir() -> Path:
    p = Path(os.environ.get("BEVTARGET_HOME", Path.home() / ".bevtarget")).expanduser()
    p.mkdir(parents=True, exist_ok=True)
    return p


def default_db_path() -> Path:
    """The architecture database built by ``bevtarget db build`` (and on first use)."""
    return home_dir() / "architectures.duckdb"


def studies_dir() -> Path:
    p = home_dir() / "studies"
    p.mkdir(parents=True, exist_ok=True)
    return p
