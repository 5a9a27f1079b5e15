"""Values made JSON-safe: NaN/inf -> null, numpy scalars -> Python numbers, keys -> str, paths -> str.

JSON has no NaN, so a non-finite number becomes null. A status never reaches this with a
NaN figure: the result gate (``procedures.gate``) turns it into None with a reason in
``reasons`` first. For other objects, pass ``nulled=[]`` to learn which paths were nulled
(e.g. to report them), so no value disappears without a word.
"""

from __future__ import annotations

import math
from pathlib import PurePath
from typing import Any


def json_safe(o: Any, nulled: list[str] | None = None, _path: str = "") -> Any:
    """``o`` with every value JSON can hold; ``nulled`` (if given) collects the paths of the
    non-finite numbers written as null (``a.b[3]``)."""
    if isinstance(o, float) and (math.isnan(o) or math.isinf(o)):
        if nulled is not None:
            nulled.append(_path or "<value>")
        return None
    if isinstance(o, dict):
        return {str(k): json_safe(v, nulled, f"{_path}.{k}" if _path else str(k)) for k, v in o.items()}
    if isinstance(o, list | tuple):
        return [json_safe(v, nulled, f"{_path}[{i}]") for i, v in enumerate(o)]
    if isinstance(o, PurePath):
        return str(o)
    if hasattr(o, "item") and callable(o.item):  # numpy scalars
        return json_safe(o.item(), nulled, _path)
    return o
