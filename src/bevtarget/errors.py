"""Errors for user mistakes: shown as plain messages, never as tracebacks.

``InputError`` holds one line per problem. ``format_validation_error`` turns a pydantic
``ValidationError`` into such lines (file/source, field path, what is wrong, the allowed
range or type and, for an unknown key, the closest valid key). It lives here, at the
bottom of the package, so that every layer (the schema, the loader, the catalog) can use
it without importing the layer above; pydantic is imported only when it is called.
"""

from __future__ import annotations

import difflib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from pydantic import BaseModel, ValidationError


class InputError(ValueError):
    """Bad input from a user: a file, a field, an argument. Holds one line per problem."""

    def __init__(self, problems: list[str] | str):
        self.problems = [problems] if isinstance(problems, str) else list(problems)
        super().__init__("\n".join(self.problems))


def _field_model(model: type[BaseModel], loc: tuple[Any, ...]) -> type[BaseModel] | None:
    """The pydantic model that owns the last element of ``loc``."""
    from bevtarget import schema_info

    return schema_info.owner_model(model, loc)


def _range_text(model: type[BaseModel] | None, name: str) -> str:
    from bevtarget import schema_info

    if model is None or name not in model.model_fields:
        return ""
    f = model.model_fields[name]
    syms = {"gt": ">", "ge": ">=", "lt": "<", "le": "<="}
    parts = [f"{syms[a]} {v}" for a, v in schema_info.constraints(f).items() if a in syms]
    ann = getattr(f.annotation, "__name__", str(f.annotation))
    txt = f"type {ann}"
    if parts:
        txt += ", allowed " + " and ".join(parts)
    if f.description:
        txt += f" ({f.description})"
    return txt


def format_validation_error(err: ValidationError, source: str, model: type[BaseModel]) -> list[str]:
    """One line per problem of a pydantic validation error.

    Parameters
    ----------
    err : pydantic.ValidationError
        The error raised by ``model.model_validate``.
    source : str
        What was validated (a file name, "example 'sedan'", "sedan with overrides"); starts every line.
    model : type[pydantic.BaseModel]
        The model that was validated (gives allowed ranges, descriptions and valid keys).

    Returns
    -------
    list[str]
        ``"<source>: <field.path>: <problem>; <type, allowed range (description)>"`` per problem.
    """
    lines = []
    for e in err.errors():
        loc = tuple(e["loc"])
        path = ".".join(str(p) for p in loc) or "(top level)"
        owner = _field_model(model, loc) if loc else model
        name = str(loc[-1]) if loc else ""
        if e["type"] == "extra_forbidden":
            valid = list(owner.model_fields) if owner else []
            close = difflib.get_close_matches(name, valid, n=1, cutoff=0.5)
            hint = f"; did you mean '{close[0]}'?" if close else (f"; valid keys: {', '.join(valid)}" if valid else "")
            lines.append(f"{source}: {path}: unknown key{hint}")
        elif e["type"] == "missing":
            lines.append(f"{source}: {path}: required field is missing ({_range_text(owner, name)})")
        else:
            got = e.get("input")
            got_txt = f" (got {got!r})" if not isinstance(got, dict | list) else ""
            rng = _range_text(owner, name)
            lines.append(f"{source}: {path}: {e['msg']}{got_txt}" + (f"; {rng}" if rng else ""))
    return lines
