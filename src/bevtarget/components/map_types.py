"""Map types: a table over one or two named, unit-suffixed axes.

These are the data records the one interpolator (``bevtarget.components.maps``) reads and
the vehicle schema embeds; they sit at the bottom of the package and import nothing of it.
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field, model_validator


class _MapBase(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=True)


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
        if any(b <= a for a, b in zip(self.x, self.x[1:], strict=False)):
            raise ValueError(f"axis {self.x_name} must be strictly increasing")
        return self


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
            if any(b <= a for a, b in zip(ax, ax[1:], strict=False)):
                raise ValueError(f"axis {name} must be strictly increasing")
        return self
