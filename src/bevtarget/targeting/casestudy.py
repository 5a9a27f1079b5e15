"""The thesis's case study (spec §3.6) end to end: targets -> priorities -> choose -> validate.

Targets: curb mass 2300-2400 kg, 0-100 km/h at most 3.5 s, WLTC range at least 500 km
(research), Cx at most 0.314 (checked at validation, as in the thesis where the chosen
architecture's Cx is the one target missed). Priorities: range 3, performance 1, price 1
(the thesis gives range and performance; price is left at its default, 1). The chosen
architecture is the best-scored one of the shortlist unless ``rank`` picks another (the
thesis's engineer chose its number 4 by judgement).

On embedded defaults: the database is ``bevtarget.paths.default_db_path()`` and is built
(with progress, explicitly by ``load_db``) the first time it is needed.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from bevtarget.targeting.priorities import Priorities, PriorityResult
from bevtarget.targeting.study import Study, choose_architecture, prioritize, research
from bevtarget.targeting.targets import ResearchResult, Target, Targets
from bevtarget.targeting.validate import ValidationResult, validate_study

CASE_STUDY_NAME = "CS_Veh_01"
CASE_STUDY_TARGETS = Targets((
    Target("curb_mass_kg", 2300.0, 2400.0),
    Target("t_0_100kmh_s", None, 3.5),
    Target("wltc_range_km", 500.0, None),
    Target("drag_coefficient", None, 0.314, stage="validation"),
))
CASE_STUDY_PRIORITIES = Priorities(performance=1, range=3, price=1)


def load_db(db: pd.DataFrame | str | Path | None = None, progress: bool | None = None,
            console: Any | None = None) -> tuple[pd.DataFrame, str | None]:
    """(database DataFrame, its path or None): a DataFrame as is, else the file read by ``open_database``.

    A file that holds no architectures yet is built first, explicitly
    (``bevtarget.database.ensure_database``; ``progress`` default: when stderr is a
    terminal). Notes and the progress bar go to ``console`` (a rich Console) when given,
    else the notes are ``DatabaseWarning`` warnings.
    """
    if isinstance(db, pd.DataFrame):
        return db, None
    from bevtarget.database import ensure_database, open_database

    path = ensure_database(db, progress=progress, console=console)
    return open_database(path, console=console), str(path)


@dataclass(frozen=True)
class CaseStudyResult:
    study: Study
    research: ResearchResult
    priorities: PriorityResult
    vehicle_folder: Path | None
    validation: ValidationResult | None

    def summary(self) -> list[str]:
        lines = [f"Study {self.study.name} ({self.study.folder})"]
        lines += ["1. " + self.research.summary()[0], *self.research.summary()[1:]]
        lines += ["2. " + self.priorities.summary()[-1]]
        if self.vehicle_folder is not None and self.study.choice:
            lines.append(f"3. Chosen {self.study.choice['code']} -> {self.vehicle_folder}")
        if self.validation is not None:
            lines += ["4. " + self.validation.summary()[0], *self.validation.summary()[1:]]
        return lines

    def to_json_dict(self) -> dict[str, Any]:
        return {"study": self.study.name, "folder": str(self.study.folder), "summary": self.summary(),
                "research": self.research.to_json_dict(rows=False),
                "priorities": self.priorities.to_json_dict(),
                "choice": self.study.choice,
                "validation": None if self.validation is None else self.validation.to_json_dict()}


def run_case_study(name: str = CASE_STUDY_NAME, db: pd.DataFrame | str | Path | None = None,
                   folder: str | Path | None = None, force: bool = False, rank: int = 1,
                   method: str = "equal", targets: Targets = CASE_STUDY_TARGETS,
                   priorities: Priorities = CASE_STUDY_PRIORITIES, progress: bool | None = None,
                   console: Any | None = None) -> CaseStudyResult:
    """Run the four stages into a new study ``name`` and return every stage's result.

    If the research or the priorities leave nothing, the stages stop there (the study
    records why: exclusion counts and nearest misses) and ``vehicle_folder`` and
    ``validation`` are None. The database is built first when it holds nothing yet
    (``load_db``; ``progress`` and ``console`` as there).
    """
    frame, db_path = load_db(db, progress, console)
    study = Study.create(name, folder=folder, force=force, targets=targets)
    res = research(study, frame, db_path=db_path)
    pr = prioritize(study, frame, priorities, method=method, db_path=db_path)
    if res.count == 0 or len(pr.kept) == 0:
        return CaseStudyResult(study, res, pr, None, None)
    vf = choose_architecture(study, rank=rank)
    val = validate_study(study)
    return CaseStudyResult(study, res, pr, vf, val)
