"""The unit of work of a database build: one architecture code -> one row.

``simulate_architecture`` runs in the worker processes (local or Dask). It never raises
for a problem of the architecture itself: an architecture that cannot reach a figure
gets NULL plus a reason (from the procedure), and one whose composition or simulation
raises is recorded with ``status='failed'`` and the error text. Only interruptions
(KeyboardInterrupt, SystemExit) propagate, so an interrupted job is never stored as a
failure.

The catalog is loaded once per worker process and its content hash travels with every
row, so the parent can check that every worker (a Dask worker on another machine
included) computed with the same data.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from datetime import UTC, datetime
from typing import Any

import bevtarget
from bevtarget.io.jsonsafe import json_safe
from bevtarget.procedures.gate import INVALID_PREFIX
from bevtarget.procedures.status import DEFAULT_TESTS, PROCEDURES, run_status

_CATALOG: Any = None


def _catalog() -> Any:
    global _CATALOG
    if _CATALOG is None:
        from bevtarget.catalog import load_catalog

        _CATALOG = load_catalog()
    return _CATALOG


def default_settings() -> dict[str, Any]:
    """The procedure settings of a build as plain JSON data: {procedure: {field: value}}."""
    return {name: json_safe(dataclasses.asdict(mod.Settings())) for name, mod in PROCEDURES.items()}


def _tuples(o: Any) -> Any:
    """JSON lists back to tuples (settings dataclasses use tuples, e.g. elasticity pairs)."""
    if isinstance(o, list):
        return tuple(_tuples(v) for v in o)
    return o


def procedure_settings(settings: dict[str, Any] | None) -> dict[str, Any]:
    """Settings dataclasses for ``run_status`` from their JSON form."""
    out: dict[str, Any] = {}
    for name, mod in PROCEDURES.items():
        d = (settings or {}).get(name)
        out[name] = mod.Settings() if d is None else mod.Settings(**{k: _tuples(v) for k, v in d.items()})
    return out


def _num(v: Any) -> Any:
    if v is None or isinstance(v, bool | str):
        return v
    if isinstance(v, int):
        return v
    try:
        f = float(v)
    except (TypeError, ValueError):
        return str(v)
    return f if math.isfinite(f) else None


def _error_text(exc: BaseException) -> str:
    lines = getattr(exc, "problems", None)
    text = "; ".join(lines) if lines else str(exc)
    return f"{type(exc).__name__}: {text}"[:2000]


def simulate_architecture(code: str, settings: dict[str, Any] | None = None,
                          tests: list[str] | None = None) -> dict[str, Any]:
    """Compose the architecture ``code``, run its status and return one database row.

    Parameters
    ----------
    code : str
        Architecture code (thesis Table 12 format, see ``bevtarget.architecture``).
    settings : dict, optional
        Procedure settings in JSON form ({procedure: {field: value}}); default: each
        procedure's ``Settings()``.
    tests : list of str, optional
        Procedures to run (default: all of ``PROCEDURES``).

    Returns
    -------
    dict
        ``code`` (canonical), the 13 code fields, the architecture parameters, every
        status figure (float or None), ``reasons`` (JSON text figure -> why None),
        ``info`` (JSON text), ``status`` ('ok' or 'failed'), ``error`` (text or None),
        ``elapsed_ms`` (wall time of this job in the worker, ms), ``computed_at``
        (UTC ISO time) and fields popped by the builder (``_catalog_hash``,
        ``_model_version`` to check the worker, ``_figure_keys`` and ``_parameter_keys``
        to group the columns).
    """
    from bevtarget.architecture import architecture_parameters, compose_vehicle, format_code, parse_code

    t0 = time.perf_counter()
    row: dict[str, Any] = {"code": code}
    errors: list[str] = []
    reasons: dict[str, str] = {}
    info: dict[str, Any] = {}
    try:
        catalog = _catalog()
        arch = parse_code(code, catalog)
        row["code"] = format_code(arch)
        for f in dataclasses.fields(arch):
            row[f.name] = int(getattr(arch, f.name))
        row["_catalog_hash"] = getattr(catalog, "content_hash", None)
        try:
            params = architecture_parameters(arch, catalog)
            row.update({k: _num(v) for k, v in params.items()})
            row["_parameter_keys"] = tuple(params)
        except Exception as exc:
            errors.append(f"parameters: {_error_text(exc)}")
        vehicle = compose_vehicle(arch, catalog)
        figures, reasons, info = _status(vehicle, settings, tests, errors)
        for k, v in figures.items():  # the simulated figure wins a name clash
            row[k] = _num(v)
            if row[k] is None and v is not None:  # the gate never lets this through; never silent anyway
                reasons.setdefault(k, f"{INVALID_PREFIX}{k} is not a finite number")
        row["_figure_keys"] = tuple(figures)
    except Exception as exc:
        errors.append(_error_text(exc))
    row["reasons"] = json.dumps(reasons, sort_keys=True, ensure_ascii=False)
    row["info"] = json.dumps(info, sort_keys=True, ensure_ascii=False, default=str)
    row["status"] = "failed" if errors else "ok"
    row["error"] = "\n".join(errors) if errors else None
    row["elapsed_ms"] = (time.perf_counter() - t0) * 1000.0
    row["computed_at"] = datetime.now(UTC).isoformat(timespec="milliseconds")
    row["_model_version"] = bevtarget.MODEL_VERSION
    return row


def _status(vehicle: Any, settings: dict[str, Any] | None, tests: list[str] | None,
            errors: list[str]) -> tuple[dict[str, Any], dict[str, str], dict[str, Any]]:
    """Run the status; if it raises, run procedure by procedure and keep what works."""
    from bevtarget.sim.compile import compile_vehicle

    names = list(DEFAULT_TESTS) if tests is None else list(tests)
    ps = procedure_settings(settings)
    cv = compile_vehicle(vehicle)
    try:
        st = run_status(cv, names, ps)
        return dict(st.figures), dict(st.reasons), _info(st.info)
    except Exception as exc:
        first = _error_text(exc)
    figures: dict[str, Any] = {}
    reasons: dict[str, str] = {}
    info: dict[str, Any] = {}
    failed: list[str] = []
    for n in names:
        try:
            st = run_status(cv, [n], ps)
        except Exception as exc:
            failed.append(n)
            errors.append(f"{n}: {_error_text(exc)}")
            continue
        for k, v in st.figures.items():
            if k == "energy_audit_max_rel_error":
                figures[k] = max(v or 0.0, figures.get(k) or 0.0)
            else:
                figures[k] = v
        reasons.update(st.reasons)
        info.update(_info(st.info))
    if not failed:  # the failure depended on running procedures together: report it as such
        errors.append(f"status: {first}")
    return figures, reasons, info


def _info(info: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in info.items() if isinstance(v, str | int | float | bool)}
