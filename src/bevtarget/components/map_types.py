"""Map types: a table over one or two named, unit-suffixed axes.

These are the data records the one interpolator (``bevtarget.components.maps``) reads and
the vehicle schema embeds; they sit at the bottom of the package and import nothing of it.
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator
from pydantic_core import PydanticCustomError

#: most points on one axis (generated maps use 15-40; a 1000 x 1000 grid is a million values)
MAX_AXIS_POINTS = 1000
#: magnitude cap on every axis and value [SI]: far above any vehicle quantity (speeds <= 4e4 rpm,
#: torques <= 5e3 N m, powers <= 2e6 W); the schema bounds each map's values physically
MAX_MAP_MAGNITUDE = 1e9


def _no_bool(v: Any) -> Any:
    """Refuse true/false anywhere in a list of numbers (pydantic would read them as 1 and 0)."""
    stack = [v]
    while stack:
        item = stack.pop()
        if isinstance(item, bool):
            raise PydanticCustomError("bool_not_number", "a number is expected, not true/false")
        if isinstance(item, list | tuple):
            stack.extend(item)
    return v


def _check_axis(name: str, ax: list[float]) -> None:
    if len(ax) > MAX_AXIS_POINTS:
        raise ValueError(f"axis {name} has {len(ax)} points, at most {MAX_AXIS_POINTS} allowed")
    # written as "not b > a" so that a NaN (if one ever got here) fails too
    if any(not b > a for a, b in zip(ax, ax[1:], strict=False)):
        raise ValueError(f"axis {name} must be strictly increasing")


def _check_magnitude(what: str, values: list[float]) -> None:
    for v in values:
        if not abs(v) <= MAX_MAP_MAGNITUDE:
            raise ValueError(f"{what}: {v!r} is beyond the +-{MAX_MAP_MAGNITUDE:g} allowed in a map")


class _MapBase(BaseModel):
    """Finite numbers only (no NaN, no inf, no true/false), axes strictly increasing."""

    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=True, allow_inf_nan=False)

    @field_validator("x", "y", "z", mode="before", check_fields=False)
    @classmethod
    def _numbers_not_bools(cls, v: Any) -> Any:
        return _no_bool(v)


class Map1D(_MapBase):
    """y(x) on a strictly increasing axis; lookups clamp to the axis ends."""

    x_name: str = Field(description="axis name with unit suffix, e.g. soc")
    y_name: str
    x: list[float] = Field(min_length=2)
    y: list[float] = Field(min_length=2)

    @model_validator(mode="after")
    def _check(self) -> Map1D:
        if len(self.x) != len(self.y):
            raise ValueError(f"x has {len(self.x)} points but y has {len(self.y)}")
        _check_axis(self.x_name, self.x)
        _check_magnitude(f"axis {self.x_name}", self.x)
        _check_magnitude(f"values {self.y_name}", self.y)
        return self

    def values(self) -> list[float]:
        """The map's values (``y``)."""
        return list(self.y)


class Map2D(_MapBase):
    """z(x, y) on a rectangular grid; ``z[i][j]`` belongs to ``x[i]``, ``y[j]``."""

    x_name: str
    y_name: str
    z_name: str
    x: list[float] = Field(min_length=2)
    y: list[float] = Field(min_length=2)
    z: list[list[float]]

    @model_validator(mode="after")
    def _check(self) -> Map2D:
        if len(self.z) != len(self.x) or any(len(r) != len(self.y) for r in self.z):
            raise ValueError(
                f"z must have {len(self.x)} rows ({self.x_name}) of {len(self.y)} values ({self.y_name})"
            )
        for name, ax in ((self.x_name, self.x), (self.y_name, self.y)):
            _check_axis(name, ax)
            _check_magnitude(f"axis {name}", ax)
        _check_magnitude(f"values {self.z_name}", self.values())
        return self

    def values(self) -> list[float]:
        """The map's values (``z``), flattened row by row."""
        return [v for row in self.z for v in row]
