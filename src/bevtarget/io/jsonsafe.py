"""Values made JSON-safe: NaN/inf -> null, numpy scalars -> Python numbers, keys -> str, paths -> str."""

from __future__ import annotations

import math
from pathlib import PurePath
from typing import Any


def json_safe(o: Any) -> Any:
    if isinstance(o, float) and (math.isnan(o) or math.isinf(o)):
        return None
    if isinstance(o, dict):
        return {str(k): json_safe(v) for k, v in o.items()}
    if isinstance(o, list | tuple):
        return [json_safe(v) for v in o]
    if isinstance(o, PurePath):
        return str(o)
    if hasattr(o, "item") and callable(o.item):  # numpy scalars
        return json_safe(o.item())
    return o
