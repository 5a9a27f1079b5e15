"""What the component models read from a component description (structural types).

The component layer sits below the vehicle file schema (``bevtarget.vehicle.schema``)
and must not import it. Its functions take any object that has the attributes listed
here; the schema's pydantic models (``Cell``, ``Pack``, ``Battery``, ``Motor``,
``Inverter``, ``Tire``, ``SlipCurve``) satisfy these protocols as they are. Names and
units are the schema's (SI, unit suffix in every name).
"""

from __future__ import annotations

from typing import Protocol

from bevtarget.components.map_types import Map1D, Map2D


class CellSpec(Protocol):
    """A battery cell: capacity, voltage window, mass, resistance and optional maps."""

    @property
    def capacity_ah(self) -> float: ...
    @property
    def min_voltage_v(self) -> float: ...
    @property
    def max_voltage_v(self) -> float: ...
    @property
    def mass_kg(self) -> float: ...
    @property
    def dc_resistance_ohm(self) -> float: ...
    @property
    def r1_fraction(self) -> float: ...
    @property
    def tau1_s(self) -> float: ...
    @property
    def ocv(self) -> Map1D | None: ...
    @property
    def r0(self) -> Map2D | None: ...
    @property
    def r1(self) -> Map2D | None: ...
    @property
    def tau1(self) -> Map2D | None: ...
    @property
    def r2(self) -> Map2D | None: ...
    @property
    def tau2(self) -> Map2D | None: ...


class PackSpec(Protocol):
    """A pack of identical cells: arrangement, usable SoC window, mass overhead."""

    @property
    def cells_series(self) -> int: ...
    @property
    def cells_parallel(self) -> int: ...
    @property
    def soc_min(self) -> float: ...
    @property
    def soc_max(self) -> float: ...
    @property
    def overhead_mass_fraction(self) -> float: ...


class BatterySpec(Protocol):
    """A battery: one cell type and its pack."""

    @property
    def cell(self) -> CellSpec: ...
    @property
    def pack(self) -> PackSpec: ...


class MotorSpec(Protocol):
    """A traction motor's datasheet numbers (map generation)."""

    @property
    def peak_torque_nm(self) -> float: ...
    @property
    def peak_power_w(self) -> float: ...
    @property
    def max_speed_rpm(self) -> float: ...
    @property
    def peak_efficiency(self) -> float: ...
    @property
    def no_load_loss_fraction(self) -> float: ...
    @property
    def loss_map(self) -> Map2D | None: ...


class InverterSpec(Protocol):
    """An inverter's rated efficiency and optional measured map."""

    @property
    def peak_efficiency(self) -> float: ...
    @property
    def efficiency_map(self) -> Map2D | None: ...


class SlipCurveSpec(Protocol):
    """Magic-formula factors B, C, E [-]."""

    @property
    def b(self) -> float: ...
    @property
    def c(self) -> float: ...
    @property
    def e(self) -> float: ...


class TireSpec(Protocol):
    """A tire: ISO size code and optional radius override [m]."""

    @property
    def size(self) -> str: ...
    @property
    def rolling_radius_m(self) -> float | None: ...
