"""The one schema-introspection helper: models, kinds and constraints of pydantic fields.

Used wherever a field of the vehicle schema (or any pydantic model) is looked up by its
path: the validation-error messages (the allowed range of a bad value), the vehicle
folder (the "allowed range" column and the cell types), the app's edit widgets (their
bounds). Bottom layer: imports pydantic only, nothing of bevtarget.
"""

from __future__ import annotations

import types
import typing
from collections.abc import Iterable
from typing import Any

from pydantic import BaseModel
from pydantic.fields import FieldInfo

#: The numeric and length constraints a field's metadata may hold, in display order.
CONSTRAINTS: tuple[str, ...] = ("gt", "ge", "lt", "le", "min_length", "max_length")


def model_of(annotation: Any) -> type[BaseModel] | None:
    """The pydantic model in an annotation (``Motor``, ``Motor | None``), None when there is none."""
    for cand in typing.get_args(annotation) or (annotation,):
        if isinstance(cand, type) and issubclass(cand, BaseModel):
            return cand
    return None


def model_at(root: type[BaseModel], path: str | Iterable[Any]) -> type[BaseModel] | None:
    """The model a dotted path (or a pydantic ``loc``) leads to; list indices are skipped.

    ``model_at(Vehicle, "front.drive.motor")`` is ``Motor``; None when a part is not a
    field of a model.
    """
    parts = path.split(".") if isinstance(path, str) else list(path)
    cur: type[BaseModel] | None = root
    for part in parts:
        if isinstance(part, int):
            continue
        if cur is None or part not in cur.model_fields:
            return None
        cur = model_of(cur.model_fields[part].annotation)
    return cur


def owner_model(root: type[BaseModel], path: str | Iterable[Any]) -> type[BaseModel] | None:
    """The model that owns the last part of a dotted path or ``loc`` (``body.curb_mass_kg`` -> ``Body``)."""
    parts = path.split(".") if isinstance(path, str) else list(path)
    return model_at(root, parts[:-1])


def field_info(root: type[BaseModel], path: str) -> FieldInfo | None:
    """The pydantic ``FieldInfo`` of a dotted path (None when there is no such field)."""
    owner = owner_model(root, path)
    name = path.rsplit(".", 1)[-1]
    return owner.model_fields.get(name) if owner is not None else None


def constraints(field: FieldInfo) -> dict[str, Any]:
    """The constraints set on a field: ``{"gt": 0, "le": 5000}`` (keys from :data:`CONSTRAINTS`)."""
    out: dict[str, Any] = {}
    for m in field.metadata:
        for attr in CONSTRAINTS:
            v = getattr(m, attr, None)
            if v is not None:
                out[attr] = v
    return out


def leaf_kind(annotation: Any) -> tuple[str, tuple[Any, ...]]:
    """("float" | "int" | "bool" | "str" | "literal", literal choices) of a leaf; Optional stripped."""
    args = typing.get_args(annotation)
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        inner = [a for a in args if a is not type(None)]
        annotation = inner[0] if len(inner) == 1 else annotation
    if typing.get_origin(annotation) is typing.Literal:
        return "literal", typing.get_args(annotation)
    if annotation is bool:
        return "bool", ()
    if annotation is int:
        return "int", ()
    if annotation is float:
        return "float", ()
    return "str", ()


__all__ = ["CONSTRAINTS", "constraints", "field_info", "leaf_kind", "model_at", "model_of", "owner_model"]
