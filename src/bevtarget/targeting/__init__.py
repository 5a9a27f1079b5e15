"""Target setting (thesis §3.1-3.3, §3.6): targets, priorities, the study file, validation.

UI-agnostic: the CLI (``bevtarget targets|priorities|choose|validate|casestudy``) and the
web app call these same functions. Method and file layouts: ``docs/TARGETING.md``.
"""

from bevtarget.targeting.priorities import (
    DIMENSIONS,
    Priorities,
    PriorityResult,
    apply_priorities,
    top3_flags,
)
from bevtarget.targeting.study import Study, choose_architecture, prioritize, research, safe_study_name
from bevtarget.targeting.targets import DEFAULT_TARGETS, ResearchResult, Target, Targets, find_architectures
from bevtarget.targeting.validate import TargetCheck, ValidationResult, validate_study, validate_vehicle

__all__ = [
    "DEFAULT_TARGETS", "DIMENSIONS", "Priorities", "PriorityResult", "ResearchResult", "Study", "Target",
    "TargetCheck", "Targets", "ValidationResult", "apply_priorities", "choose_architecture",
    "find_architectures", "prioritize", "research", "safe_study_name", "top3_flags", "validate_study",
    "validate_vehicle",
]
