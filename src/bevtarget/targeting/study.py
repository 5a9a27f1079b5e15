"""A named study (the thesis's "Architecture Name"): one folder that records every stage.

Layout (``docs/TARGETING.md``, "Study file")::

    <studies folder>/<NAME>/          default studies folder: bevtarget.paths.studies_dir()
      NAME.xlsx      the study workbook, rewritten at every stage (for people)
      study.json     its machine-readable twin (``Study.open`` reads it)
      vehicle/       the chosen architecture's vehicle definition folder (``choose``)
      validation/    status, traces and plots of the last validation (``validate``)

The workflow functions here are UI-agnostic (the CLI and the web app call them):

* :func:`research` — targets -> matching architectures (thesis §3.1);
* :func:`prioritize` — priorities -> clusters, scores, shortlist (§3.2);
* :func:`choose_architecture` — a code (or shortlist rank) -> the vehicle folder (§3.3);
* :func:`bevtarget.targeting.validate.validate_study` — simulate the (edited) vehicle (§3.6);
* :func:`replay_study` — recompute a saved study's stages on the current database.

Study names are sanitized (:func:`safe_study_name`): letters, digits, ``-``, ``_`` and
``.`` (spaces become ``_``, accents are dropped); a name with a path separator, ``..``,
a leading dot or a reserved device name is refused, so a study can never be written
outside its studies folder. An existing study is replaced only with ``force=True``.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import tempfile
import unicodedata
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import pandas as pd

import bevtarget
from bevtarget import safe_files
from bevtarget.errors import InputError
from bevtarget.io.jsonsafe import json_safe
from bevtarget.targeting.priorities import DIMENSIONS, Priorities, PriorityResult, apply_priorities
from bevtarget.targeting.targets import (
    CODE_FIELDS,
    DEFAULT_TARGETS,
    PARAMETER_LABELS,
    RESULT_COLUMNS,
    ResearchResult,
    Targets,
    find_architectures,
)

FORMAT_NAME = "bevtarget study"
FORMAT_VERSION = 1
TWIN = "study.json"
MAX_NAME_LENGTH = 80
_RESERVED = {"con", "prn", "aux", "nul", *(f"com{i}" for i in range(1, 10)), *(f"lpt{i}" for i in range(1, 10))}


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


# --------------------------------------------------------------------------- names
def safe_study_name(name: str) -> str:
    """The file-system-safe form of a user's study name, or InputError saying why it cannot be one.

    ``"Podium Advanced Technolog"`` -> ``"Podium_Advanced_Technolog"``; ``"Études 2"`` ->
    ``"Etudes_2"``; ``"../x"``, ``"a/b"``, ``".hidden"``, ``"CON"`` are refused.
    """
    raw = "" if name is None else str(name)
    s = raw.strip()
    where = f"study name {raw!r}"
    if not s:
        raise InputError([f"{where}: empty; give a name such as CS_Veh_01"])
    if any(sep in s for sep in ("/", "\\", "\x00")) or ".." in s:
        raise InputError([f"{where}: must not contain '/', '\\' or '..' (a study cannot be written outside "
                          "the studies folder); use letters, digits, spaces, '-', '_' and '.'"])
    if s.startswith("."):
        raise InputError([f"{where}: must not start with '.'"])
    if any(unicodedata.category(c) == "Cc" for c in s):
        raise InputError([f"{where}: contains control characters"])
    s = unicodedata.normalize("NFKD", s).encode("ascii", "ignore").decode("ascii")
    s = re.sub(r"\s+", "_", s)
    s = re.sub(r"[^A-Za-z0-9._-]", "_", s)
    s = re.sub(r"_+", "_", s).strip("_")
    if not s or s.strip(".") == "":
        raise InputError([f"{where}: has no letters or digits left after removing unsafe characters"])
    if s.split(".")[0].lower() in _RESERVED:
        raise InputError([f"{where}: '{s}' is a reserved device name on Windows; choose another"])
    if len(s) > MAX_NAME_LENGTH:
        raise InputError([f"{where}: {len(s)} characters, at most {MAX_NAME_LENGTH}"])
    return s


def _studies_root(folder: str | Path | None) -> Path:
    if folder is None:
        from bevtarget.paths import studies_dir

        return studies_dir()
    p = Path(folder).expanduser()
    p.mkdir(parents=True, exist_ok=True)
    return p


def study_exists(name: str, folder: str | Path | None = None) -> bool:
    """Whether a study of this (sanitized) name exists in ``folder`` (default studies folder)."""
    return (_inside(_studies_root(folder), safe_study_name(name)) / TWIN).is_file()


def _inside(root: Path, name: str) -> Path:
    path = (root / name).resolve()
    if path.parent != root.resolve():  # defence in depth: safe_study_name already forbids this
        raise InputError([f"study name '{name}' resolves outside the studies folder {root}"])
    return path


def _atomic_write(path: Path, write: Any) -> None:
    """``write(tmp_path)`` then ``os.replace`` onto ``path``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    try:
        write(Path(tmp))
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


# --------------------------------------------------------------------------- the study
@dataclass
class Study:
    """The record of one target-setting study; every stage writes into it and saves.

    Attributes
    ----------
    name : str
        Sanitized name (also the folder and workbook name).
    folder : Path
        The study folder ``<studies>/<name>``.
    targets : Targets
        Research and validation targets (default: the thesis's starting panel).
    research : dict or None
        Last architecture research (``ResearchResult.to_json_dict`` + database info).
    priorities : dict or None
        Last priorities and shortlist (``PriorityResult.to_json_dict``).
    choice : dict or None
        The chosen architecture: code, rank, vehicle folder (relative to ``folder``), time.
    validations : list of dict
        Every validation run, oldest first (``ValidationResult.to_json_dict``).
    results : dict
        Results of later stages (sensitivity, optimization...), by name, each
        ``{"time", "summary", "columns", "rows"}`` (:meth:`record_result`); one workbook sheet each.
    log : list of dict
        ``{"time", "action", "detail"}``, one per stage run.
    """

    name: str
    folder: Path
    targets: Targets = DEFAULT_TARGETS
    research: dict[str, Any] | None = None
    priorities: dict[str, Any] | None = None
    choice: dict[str, Any] | None = None
    validations: list[dict[str, Any]] = field(default_factory=list)
    results: dict[str, dict[str, Any]] = field(default_factory=dict)
    log: list[dict[str, Any]] = field(default_factory=list)
    created_utc: str = field(default_factory=_now)
    updated_utc: str = field(default_factory=_now)

    # -- paths ------------------------------------------------------------------------
    @property
    def workbook_path(self) -> Path:
        return self.folder / f"{self.name}.xlsx"

    @property
    def twin_path(self) -> Path:
        return self.folder / TWIN

    @property
    def vehicle_folder(self) -> Path | None:
        """The chosen vehicle's definition folder (None before ``choose``)."""
        if not self.choice:
            return None
        p = Path(self.choice["vehicle_folder"])
        return p if p.is_absolute() else self.folder / p

    @property
    def validation_dir(self) -> Path:
        return self.folder / "validation"

    # -- life cycle ---------------------------------------------------------------------
    @classmethod
    def create(cls, name: str, folder: str | Path | None = None, force: bool = False,
               targets: Targets | None = None) -> Study:
        """A new study ``<folder>/<safe name>/`` (saved). An existing one needs ``force=True``."""
        safe = safe_study_name(name)
        root = _studies_root(folder)
        path = _inside(root, safe)
        if path.exists():
            if not force:
                raise InputError([f"study '{safe}' already exists ({path}); open it, choose another name, "
                                  "or replace it (--force / force=True)"])
            if path.is_dir() and not (path / TWIN).is_file() and any(path.iterdir()):
                raise InputError([f"{path}: exists and is not a bevtarget study (no {TWIN}); not replacing it"])
            shutil.rmtree(path) if path.is_dir() else path.unlink()
        study = cls(name=safe, folder=path, targets=targets or DEFAULT_TARGETS)
        study.add_log("create", f"study created (name given: {name!r})" if safe != name else "study created")
        study.save()
        return study

    @classmethod
    def open(cls, name: str | Path, folder: str | Path | None = None) -> Study:
        """Reopen a study by name (in ``folder`` or the default studies folder) or by its folder/twin path."""
        p = Path(name)
        if p.is_file() and p.name == TWIN:
            path = p.parent
        elif p.is_dir() and (p / TWIN).is_file():
            path = p
        else:
            safe = safe_study_name(str(name))
            root = _studies_root(folder)
            path = _inside(root, safe)
            if not (path / TWIN).is_file():
                known = sorted(d.name for d in root.iterdir() if (d / TWIN).is_file()) if root.is_dir() else []
                import difflib

                close = difflib.get_close_matches(safe, known, n=1)
                raise InputError([f"no study '{safe}' in {root}" + (f"; did you mean '{close[0]}'?" if close else
                                  (f" (studies: {', '.join(known)})" if known else " (no studies yet)"))
                                  + "; create it with `bevtarget targets NAME`"])
        return cls._from_twin(path)

    @classmethod
    def _from_twin(cls, path: Path) -> Study:
        twin = path / TWIN
        try:
            data = safe_files.load_json(safe_files.read_text(twin, max_bytes=safe_files.MAX_JSON_BYTES,
                                                             what="study file"), str(twin))
        except InputError as exc:
            raise InputError([f"{twin}: cannot be read as a study file ({p.removeprefix(str(twin)).lstrip(':, ')})"
                              for p in exc.problems]) from None
        if not isinstance(data, dict) or data.get("format") != FORMAT_NAME:
            raise InputError([f"{twin}: not a bevtarget study file (format {data.get('format') if isinstance(data, dict) else None!r})"])
        if int(data.get("version", 0)) > FORMAT_VERSION:
            raise InputError([f"{twin}: study file version {data.get('version')} is newer than this bevtarget reads "
                              f"({FORMAT_VERSION}); update bevtarget"])
        try:
            targets = Targets.from_records(data.get("targets") or [], source=f"{twin}: targets")
            return cls(name=str(data["name"]), folder=path, targets=targets, research=data.get("research"),
                       priorities=data.get("priorities"), choice=data.get("choice"),
                       validations=list(data.get("validations") or []), results=dict(data.get("results") or {}),
                       log=list(data.get("log") or []),
                       created_utc=str(data.get("created_utc", "")), updated_utc=str(data.get("updated_utc", "")))
        except KeyError as exc:
            raise InputError([f"{twin}: missing entry {exc}"]) from None

    def to_json_dict(self) -> dict[str, Any]:
        return json_safe({
            "format": FORMAT_NAME, "version": FORMAT_VERSION, "name": self.name,
            "bevtarget_version": bevtarget.__version__, "model_version": bevtarget.MODEL_VERSION,
            "created_utc": self.created_utc, "updated_utc": self.updated_utc,
            "targets": self.targets.to_records(), "research": self.research, "priorities": self.priorities,
            "choice": self.choice, "validations": self.validations, "results": self.results, "log": self.log,
        })

    def record_result(self, name: str, rows: list[dict[str, Any]] | pd.DataFrame, summary: list[str] | None = None,
                      save: bool = True) -> None:
        """Record a later stage's result table (e.g. ``"sensitivity"``) in the study; replaces one of that name.

        Parameters
        ----------
        name : str
            Short name, also the workbook sheet name (at most 31 characters; not a name of
            the fixed sheets).
        rows : list of dict or DataFrame
            The table, unit-suffixed column names.
        summary : list of str, optional
            Plain-language lines shown above the table.
        """
        fixed = {"study", "targets", "architectures", "nearest misses", "priorities", "shortlist", "choice",
                 "validation", "validation history", "log"}
        key = str(name).strip()
        if not key or len(key) > 31 or key.lower() in fixed or any(c in key for c in "[]:*?/\\"):
            raise InputError([f"result name {name!r}: 1-31 characters, none of []:*?/\\, not one of {sorted(fixed)}"])
        recs = _records(rows) if isinstance(rows, pd.DataFrame) else [json_safe(dict(r)) for r in rows]
        cols = list(dict.fromkeys(k for r in recs for k in r))
        self.results[key] = {"time": _now(), "summary": list(summary or []), "columns": cols, "rows": recs}
        self.add_log(key, (summary or [f"{len(recs)} rows recorded"])[0])
        if save:
            self.save()

    def add_log(self, action: str, detail: str) -> None:
        self.log.append({"time": _now(), "action": action, "detail": detail})

    def save(self) -> Path:
        """Write the twin (``study.json``) and the workbook, each atomically; returns the workbook path."""
        self.updated_utc = _now()
        self.folder.mkdir(parents=True, exist_ok=True)
        text = json.dumps(self.to_json_dict(), indent=1, ensure_ascii=False)
        _atomic_write(self.twin_path, lambda p: p.write_text(text, encoding="utf-8"))
        from bevtarget.targeting.workbook import write_study_workbook

        _atomic_write(self.workbook_path, lambda p: write_study_workbook(self, p))
        return self.workbook_path


# --------------------------------------------------------------------------- stages
def _db_info(db: pd.DataFrame, db_path: str | Path | None) -> dict[str, Any]:
    info: dict[str, Any] = {"rows": len(db)}
    if db_path is not None:
        info["path"] = str(db_path)
    meta = db.attrs.get("metadata") if hasattr(db, "attrs") else None
    if isinstance(meta, dict):
        info.update({k: meta.get(k) for k in ("catalog_hash", "catalog_version", "model_version") if k in meta})
    return info


def compact_columns(df: pd.DataFrame, extra: Iterable[str] = ()) -> list[str]:
    """The columns a study records and shows: code, code fields, main parameters, thesis results, extras."""
    cols = ["code"] + [c for c in CODE_FIELDS if c in df.columns]
    cols += [c for c in PARAMETER_LABELS if c in df.columns]
    cols += [c for c in RESULT_COLUMNS if c in df.columns and c not in cols]
    cols += [c for c in extra if c in df.columns and c not in cols]
    return cols


def research(study: Study, db: pd.DataFrame, targets: Targets | None = None,
             sort_by: list[str] | str | None = None, db_path: str | Path | None = None) -> ResearchResult:
    """Stage 1: find the architectures meeting the study's research targets; record and save.

    A new research replaces the previous research and shortlist (they followed other
    targets); the choice and the validations stay (they are the engineer's work).
    """
    res = find_architectures(db, targets if targets is not None else study.targets, sort_by=sort_by)
    if targets is not None:
        study.targets = targets
    keep = compact_columns(res.table, study.targets.keys)
    rec = res.to_json_dict(rows=False)
    rec["architectures"] = _records(res.table[keep])
    rec["columns"] = keep
    rec["database"] = _db_info(db, db_path)
    rec["time"] = _now()
    study.research = rec
    if study.priorities is not None:
        study.priorities = None
        study.add_log("priorities", "cleared: the research targets changed")
    study.add_log("research", f"{res.count} of {res.n_total} architectures meet "
                  + "; ".join(t.describe() for t in study.targets.research()))
    study.save()
    return res


def _records(df: pd.DataFrame) -> list[dict[str, Any]]:
    return [json_safe(r) for r in df.to_dict(orient="records")]


def prioritize(study: Study, db: pd.DataFrame, priorities: Priorities, method: str = "equal",
               sort_by: list[str] | str | None = None, db_path: str | Path | None = None) -> PriorityResult:
    """Stage 2: cluster the research matches and keep the clusters the priorities allow.

    The research is re-run on ``db`` with the study's targets (so the two stages always
    see the same database); the cluster parts span the whole database (``reference=db``).
    """
    res = find_architectures(db, study.targets, sort_by=sort_by)
    if study.research is not None:
        before = {r["code"] for r in study.research.get("architectures", [])}
        if before != set(res.codes):
            study.add_log("research", f"re-run on the database: {len(before)} -> {res.count} matches")
            research(study, db, sort_by=sort_by, db_path=db_path)
    else:
        research(study, db, sort_by=sort_by, db_path=db_path)
    pr = apply_priorities(res.table, priorities, method=method, reference=db)  # type: ignore[arg-type]
    keep = ["rank"] + compact_columns(pr.kept, study.targets.keys) + [
        f"{d}_level" for d in DIMENSIONS] + ["cluster", "score"]
    rec = pr.to_json_dict()
    rec["architectures"] = _records(pr.kept[keep])
    rec["columns"] = keep
    rec["top3"] = {c: [bool(x) for x in pr.top3[c]] for c in keep if c in pr.top3.columns and pr.top3[c].any()}
    rec["time"] = _now()
    study.priorities = rec
    pd_ = priorities.as_dict()
    study.add_log("priorities", f"performance {pd_['performance']}, range {pd_['range']}, price {pd_['price']} "
                  f"({method}): {len(pr.kept)} of {len(pr.table)} kept")
    study.save()
    return pr


def shortlist_codes(study: Study) -> list[str]:
    """Codes of the priority shortlist, best score first ([] before ``prioritize``)."""
    if not study.priorities:
        return []
    return [str(r["code"]) for r in study.priorities.get("architectures", [])]


def choose_architecture(study: Study, code: str | None = None, rank: int | None = None,
                        out: str | Path | None = None, force: bool = False) -> Path:
    """Stage 3: write the chosen architecture's vehicle definition folder and record the choice.

    Parameters
    ----------
    study : Study
    code : str, optional
        Architecture code (any valid code; it need not be on the shortlist, which is noted).
    rank : int, optional
        Instead of a code: the architecture at this rank (1 = best score) of the shortlist.
    out : path, optional
        Where to write the folder (default ``<study>/vehicle``).
    force : bool
        Replace an existing vehicle folder (it may hold the engineer's edits).

    Returns
    -------
    Path
        The vehicle folder.
    """
    from bevtarget.architecture import compose_vehicle, format_code, parse_code
    from bevtarget.io.vehicle_folder import write_vehicle_folder
    from bevtarget.vehicle.schema import Vehicle

    codes = shortlist_codes(study)
    if (code is None) == (rank is None):
        raise InputError(["choose: give an architecture code or a shortlist rank (one of them)"])
    if rank is not None:
        if not codes:
            raise InputError(["choose: no shortlist yet; run the priorities stage first, or give a code"])
        if not 1 <= int(rank) <= len(codes):
            raise InputError([f"choose: rank {rank} is not on the shortlist (1 to {len(codes)})"])
        code = codes[int(rank) - 1]
    arch = parse_code(str(code))
    code = format_code(arch)
    v = compose_vehicle(arch)
    data = v.model_dump(mode="python")
    data["name"] = f"{study.name} ({code})"
    data["description"] = (f"Architecture {code} chosen in study {study.name}. " + (v.description or "")).strip()
    v = Vehicle.model_validate(data)
    dest = Path(out) if out is not None else study.folder / "vehicle"
    write_vehicle_folder(v, dest, force=force)
    in_short = code in codes
    try:
        rel: str | Path = dest.resolve().relative_to(study.folder.resolve())
    except ValueError:
        rel = dest.resolve()
    study.choice = {"code": code, "rank": codes.index(code) + 1 if in_short else None, "in_shortlist": in_short,
                    "vehicle_folder": str(rel), "vehicle_name": v.name, "time": _now()}
    study.add_log("choose", f"architecture {code} -> {dest}" + ("" if in_short else " (not on the shortlist)"))
    study.save()
    return dest


@dataclass(frozen=True)
class StudyReplay:
    """A saved study's stages recomputed with the same workflow calls (``replay_study``).

    ``research`` is None when the study has no research stage yet; ``priorities``,
    ``method`` and ``priority_result`` when it has no priorities stage; ``code`` and
    ``vehicle`` when no architecture was chosen (or its vehicle folder is gone).
    """

    study: Study
    research: ResearchResult | None = None
    priorities: Priorities | None = None
    method: str = "equal"
    priority_result: PriorityResult | None = None
    code: str | None = None
    vehicle: Any = None


def replay_study(study: Study, db: pd.DataFrame | Callable[[], pd.DataFrame],
                 db_path: str | Path | None = None) -> StudyReplay:
    """Replay the stages a saved study went through on the current database.

    The research (the study's targets against ``db``), the priorities (the saved
    priorities and method, through :func:`prioritize`, which records them again), and the
    chosen vehicle (read back from the study's vehicle folder, the engineer's edits
    included).

    Parameters
    ----------
    study : Study
        An opened study (``Study.open``).
    db : DataFrame or callable
        The architectures table, or a function returning it (called only when the study
        has a research stage, so a study without one needs no database).
    db_path : str or Path, optional
        The database file, recorded with the priorities.

    Returns
    -------
    StudyReplay
    """
    from bevtarget.io.vehicle_folder import load_vehicle_folder

    research_result = pri = pr = None
    method = "equal"
    if study.research is not None:
        frame = db() if callable(db) else db
        research_result = find_architectures(frame, study.targets)
        if study.priorities is not None:
            pri = Priorities(**study.priorities["priorities"])
            method = str(study.priorities.get("method", "equal"))
            pr = prioritize(study, frame, pri, method=method, db_path=db_path)
    code = vehicle = None
    if study.choice and study.vehicle_folder is not None and study.vehicle_folder.is_dir():
        vehicle = load_vehicle_folder(study.vehicle_folder)
        code = str(study.choice["code"])
    return StudyReplay(study, research_result, pri, method, pr, code, vehicle)
