"""AC and DC charging from 5 % to 85 % displayed SoC.

Displayed SoC is the usable window: 0 % = soc_min, 100 % = soc_max. Power at the
battery = min(charger or station limit x efficiency - auxiliary load, BMS charge limit
(current with temperature derating, voltage ceiling through the RC circuit)); for DC
also the vehicle's DC power curve over SoC when the file gives one. The auxiliaries
(12 V loads through the DCDC, pumps, chiller) run during charging. Energy audit:
grid energy = chemical energy stored + charger loss + battery loss + auxiliaries.
"""

from __future__ import annotations

from dataclasses import dataclass

from bevtarget.procedures.base import Result, VehicleLike, as_compiled, procedure_doc
from bevtarget.sim import kernel as K
from bevtarget.sim import layout as L
from bevtarget.sim.compile import CompiledVehicle
from bevtarget.sim.run import EnergyAudit, Trace, initial_soc


@dataclass(frozen=True)
class Settings:
    """Settings of the AC and DC charges.

    Attributes
    ----------
    soc_from : float
        Displayed state of charge at the start [-] (0 = ``soc_min``, 1 = ``soc_max``).
    soc_to : float
        Displayed state of charge at the end [-].
    dt_s : float
        Time step [s].
    """
    soc_from: float = 0.05
    soc_to: float = 0.85
    dt_s: float = 5.0


def _charge(cv: CompiledVehicle, dc: int, s: Settings, p=None) -> K.ChargeRun:
    pp = cv.p if p is None else p
    s0, s1 = initial_soc(cv, s.soc_from), initial_soc(cv, s.soc_to)
    t0 = cv.vehicle.charger.charge_temp_c
    return K.charge(pp, cv.maps, dc, s0, s1, t0, s.dt_s, int(48 * 3600 / s.dt_s))  # 48 h cap


_AC_EFF_CACHE: dict[tuple[bytes, int], float] = {}


def ac_charge_efficiency(cv: CompiledVehicle) -> float | None:
    """Chemical energy stored / grid energy over an AC 5-85 % charge (cached per parameter vector);
    None when the charge stores nothing (the auxiliaries take the whole charger power)."""
    key = (cv.p.tobytes(), id(cv.maps))
    if key not in _AC_EFF_CACHE:
        if len(_AC_EFF_CACHE) > 256:
            _AC_EFF_CACHE.clear()
        c = _charge(cv, 0, Settings())
        _AC_EFF_CACHE[key] = c.chemical_j / c.grid_j if c.grid_j > 0 and c.chemical_j > 0 else None
    return _AC_EFF_CACHE[key]


@procedure_doc(settings="Displayed SoC window [-] and time step [s].")
def run(vehicle: VehicleLike, *, settings: Settings = Settings()) -> Result:
    """AC (on-board charger) and DC (station) charge from ``soc_from`` to ``soc_to``.

    Returns the ``Result``:
    Figures ``charge_ac_5_85_min``, ``charge_dc_5_85_min`` [min] (None if the BMS limit
    reaches zero first), ``charge_ac_grid_energy_kwh``, ``charge_dc_grid_energy_kwh``,
    ``charge_ac_loss_kwh``, ``charge_dc_loss_kwh`` [kWh], ``charge_dc_peak_power_kw``,
    ``charge_dc_mean_power_kw`` [kW] at the battery. ``info``: the sampled charge traces
    (``ac_trace``, ``dc_trace``), what limited each charge, efficiencies [-]. No ``Trace``.
    """
    cv = as_compiled(vehicle)
    figures: dict = {}
    reasons: dict = {}
    audits = {}
    info = {}
    for tag, dc in (("ac", 0), ("dc", 1)):
        c = _charge(cv, dc, settings)
        t, e_grid, e_chem, e_chg, e_bl = c.time_s, c.grid_j, c.chemical_j, c.charger_loss_j, c.battery_loss_j
        tr = Trace(f"{tag} charge", c.trace, channels=tuple(L.CHARGE_CHANNEL_NAMES))
        if tr.final("soc") < initial_soc(cv, settings.soc_to) - 1e-6:
            figures[f"charge_{tag}_5_85_min"] = None
            reasons[f"charge_{tag}_5_85_min"] = "charging stopped before 85 % (BMS charge limit reached zero)"
        else:
            figures[f"charge_{tag}_5_85_min"] = t / 60.0
        figures[f"charge_{tag}_grid_energy_kwh"] = e_grid / 3.6e6
        figures[f"charge_{tag}_loss_kwh"] = (e_chg + e_bl) / 3.6e6
        if tag == "dc":
            p = tr.steps("battery_power_w")
            figures["charge_dc_peak_power_kw"] = float(p.max() / 1000.0) if p.size else 0.0
            figures["charge_dc_mean_power_kw"] = float(e_chem / max(t, 1e-9) / 1000.0)
        terms = {"stored": e_chem / 3600, "charger_loss": e_chg / 3600, "battery_loss": e_bl / 3600,
                 "auxiliaries": c.aux_j / 3600}
        audits[f"charge_{tag}"] = EnergyAudit(terms, e_grid / 3600, sum(terms.values()))
        info[f"{tag}_trace"] = c.trace  # the array (columns layout.CHARGE_CHANNEL_NAMES)
        bms_share = float(tr.steps("bms_limited").mean()) if tr.n_steps > 0 else 0.0
        info[f"{tag}_limited_by"] = (f"BMS charge limit {bms_share:.0%} of the time, "
                                     f"{'station' if dc else 'on-board charger'} {1 - bms_share:.0%}")
        info[f"{tag}_efficiency"] = e_chem / e_grid if e_grid > 0 else None
    return Result("charging", figures, reasons, audits=audits, info=info)
