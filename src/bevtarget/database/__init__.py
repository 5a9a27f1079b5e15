"""The architecture database: the full status of every architecture, in one DuckDB file.

* ``build_database`` runs it in parallel (local processes or a Dask cluster), resumable;
* ``open_database`` returns it as a pandas DataFrame (reading never builds: a missing file
  raises ``InputError``); ``ensure_database`` builds it first when it holds nothing yet;
* ``database_info`` says what a file holds; ``export_database`` writes Parquet/CSV/Excel.

Schema, resume design and the Dask how-to: ``docs/DATABASE.md``.
"""

from __future__ import annotations

from bevtarget.database.build import BuildReport, build_database, build_settings, ensure_database
from bevtarget.database.export import export_database, label_for
from bevtarget.database.job import simulate_architecture
from bevtarget.database.query import DatabaseWarning, database_info, open_database, reasons_of

__all__ = [
    "BuildReport",
    "DatabaseWarning",
    "build_database",
    "build_settings",
    "database_info",
    "ensure_database",
    "export_database",
    "label_for",
    "open_database",
    "reasons_of",
    "simulate_architecture",
]
