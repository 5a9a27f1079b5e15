"""What every procedure returns."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import pandas as pd

from bevtarget.sim.run import EnergyAudit, Trace

Figure = float | None


@dataclass(frozen=True)
class Result:
    """Figures (unit-suffixed keys; None = not reached, with a reason), traces and audits."""

    procedure: str
    figures: dict[str, Figure]
    reasons: dict[str, str] = field(default_factory=dict)
    traces: dict[str, Trace] = field(default_factory=dict)
    audits: dict[str, EnergyAudit] = field(default_factory=dict)
    info: dict[str, Any] = field(default_factory=dict)

    def to_frame(self) -> pd.DataFrame:
        rows = [{"figure": k, "value": v, "reason": self.reasons.get(k, "")} for k, v in self.figures.items()]
        return pd.DataFrame(rows)

    @property
    def max_audit_error(self) -> float:
        return max((a.rel_error for a in self.audits.values()), default=0.0)


def not_reached(figures: dict[str, Figure], reasons: dict[str, str], key: str, why: str) -> None:
    figures[key] = None
    reasons[key] = why
