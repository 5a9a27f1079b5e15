"""EPA label range and consumption of a BEV: the multi-cycle test (MCT) and the 2-cycle label.

Procedure (40 CFR 600.116-12(a), which applies SAE J1634 §8, the "multi-cycle range and
energy consumption test"), driven from a full battery to the break-off:

    UDDS1, HWFET1, UDDS2  ->  CSC_M  ->  UDDS3, HWFET2, UDDS4  ->  CSC_E until break-off

* Test mass: the loaded vehicle weight, curb weight + 300 lb (40 CFR 86.1803-01; the
  inertia class of 40 CFR 86.129 is not rounded to).
* UDDS and HWFET: the EPA city and highway cycles of 40 CFR 86 Appendix I (``data/``).
* CSC_M, CSC_E: constant speed 65 mph (SAE J1634 §8.3.3); CSC_M ends, as the STP's CSSM,
  when one more dynamic block plus ``Settings.csc_reserve_fraction`` of the usable window is
  left. The key-on pause (15 s) and key-off soaks (10-30 min) of 40 CFR 600.116-12(a)(2) are
  not simulated beyond resetting the battery's RC polarisation.
* UBE_MCT = the DC energy at the terminals over the sequence up to the break-off. City and
  highway DC consumptions are the energy-weighted means over the two dynamic blocks (the
  weighting of the WLTP STP, K1 = ΔE_1 / UBE, applied to the MCT's blocks; each block's city
  figure is the mean of its two UDDS).
* Unadjusted ranges R = UBE_MCT / EC_DC; label ("adjusted") values by the 2-cycle method with
  the default 0.7 factor of 40 CFR 600.116-12(a)(8) / SAE J1634 Appendix (ranges x 0.7,
  consumptions / 0.7); combined label range = 0.55 R_city + 0.45 R_highway (40 CFR 600.210-12:
  55 % city, 45 % highway).
* Grid: the mains energy E_AC of the AC recharge after the break-off (as in ``wltp``); the
  grid consumption of a cycle = its DC consumption x E_AC / UBE_MCT / 0.7 (label, adjusted).
"""

from __future__ import annotations

from dataclasses import dataclass

from bevtarget.data.cycles import MPH_TO_MPS, concatenate, hwfet, udds
from bevtarget.procedures.base import Result, VehicleLike, as_compiled, procedure_doc
from bevtarget.procedures.depletion import HOLD_DT_S, RECHARGE_DT_S, at_test_mass, deplete, recharge_grid_wh

ADJUSTMENT_FACTOR = 0.7  # 2-cycle default adjustment of BEV range and consumption, 40 CFR 600.116-12(a)(8)
LOADED_VEHICLE_EXTRA_KG = 300 * 0.45359237  # "loaded vehicle weight" = curb weight + 300 lb, 40 CFR 86.1803-01
CITY_WEIGHT = 0.55  # combined = 55 % city + 45 % highway, 40 CFR 600.210-12 / 600.114-12


@dataclass(frozen=True)
class Settings:
    """Settings of the EPA multi-cycle test.

    Attributes
    ----------
    constant_speed_mph : float
        Speed of CSC_M and CSC_E [mph] (SAE J1634 §8.3.3: 65 mph).
    csc_reserve_fraction : float
        Share of the usable window left for CSC_E after the second dynamic block [-].
    speed_tolerance_kmh : float
        Largest speed error of the dynamic cycles for a valid test [km/h] (the ±2 mph = ±3.2 km/h
        band of 40 CFR 86.115-78(b)).
    """

    constant_speed_mph: float = 65.0
    csc_reserve_fraction: float = 0.10
    speed_tolerance_kmh: float = 2.0 * MPH_TO_MPS * 3.6


# the figures this procedure gives (procedures.status.figure_keys)
FIGURE_KEYS = ("epa_city_consumption_grid_wh_per_km", "epa_highway_consumption_grid_wh_per_km", "epa_range_km",
               "epa_city_range_km", "epa_highway_range_km")


def dynamic_block():
    """UDDS + HWFET + UDDS joined, with the parts' time windows [s] (city = both UDDS)."""
    u, h = udds(), hwfet()
    tu, th = u.duration_s, h.duration_s
    block = concatenate("UDDS + HWFET + UDDS", u, h, u)
    return block, {"udds_a": (0.0, tu), "highway": (tu, tu + th), "udds_b": (tu + th, 2 * tu + th)}


@procedure_doc(settings="See the fields of ``Settings``.")
def run(vehicle: VehicleLike, *, settings: Settings = Settings()) -> Result:
    """Run the MCT (see the module docstring) and the recharge after it.

    Returns the ``Result``:
    ``epa_city_consumption_grid_wh_per_km`` and ``epa_highway_consumption_grid_wh_per_km``
    [Wh/km] (label values, adjusted), ``epa_range_km`` [km] (combined label range),
    ``epa_city_range_km`` and ``epa_highway_range_km`` [km] (label, adjusted); None with a
    reason when the car does not follow the cycles or the test does not reach the break-off.
    """
    cv = as_compiled(vehicle)
    cv = at_test_mass(cv, cv.vehicle.body.curb_mass_kg + LOADED_VEHICLE_EXTRA_KG)
    block, parts = dynamic_block()
    seq = deplete(cv, [block, block], parts, constant_speed_mps=settings.constant_speed_mph * MPH_TO_MPS,
                  reserve_fraction=settings.csc_reserve_fraction, dt_constant_s=HOLD_DT_S,
                  names=("UDDS1-HWFET1-UDDS2", "CSC_M", "UDDS3-HWFET2-UDDS4", "CSC_E"))
    keys = ("epa_city_consumption_grid_wh_per_km", "epa_highway_consumption_grid_wh_per_km", "epa_range_km",
            "epa_city_range_km", "epa_highway_range_km")
    info: dict = {"segments": seq.summary()}
    why = seq.invalid_reason(settings.speed_tolerance_kmh, "UDDS/HWFET")
    if why:
        return Result("epa", dict.fromkeys(keys), dict.fromkeys(keys, why), audits=seq.audits("epa"), info=info)
    ube = seq.usable_wh
    ec_a, _ = seq.weighted_consumption("udds_a")
    ec_b, _ = seq.weighted_consumption("udds_b")
    ec_city = 0.5 * (ec_a + ec_b)  # Wh/m, DC
    ec_hwy, k1 = seq.weighted_consumption("highway")
    r_city = ube / ec_city / 1000.0 * ADJUSTMENT_FACTOR
    r_hwy = ube / ec_hwy / 1000.0 * ADJUSTMENT_FACTOR
    e_ac, audit, full = recharge_grid_wh(cv, seq.end.soc, RECHARGE_DT_S)
    ac_per_dc = e_ac / ube
    figures = {
        "epa_city_consumption_grid_wh_per_km": ec_city * 1000.0 * ac_per_dc / ADJUSTMENT_FACTOR if full else None,
        "epa_highway_consumption_grid_wh_per_km": ec_hwy * 1000.0 * ac_per_dc / ADJUSTMENT_FACTOR if full else None,
        "epa_range_km": CITY_WEIGHT * r_city + (1.0 - CITY_WEIGHT) * r_hwy,
        "epa_city_range_km": r_city,
        "epa_highway_range_km": r_hwy,
    }
    reasons = {} if full else dict.fromkeys(keys[:2], "not reached: the recharge after the MCT stopped before full (the charger cannot fill the battery)")
    info.update({"usable_energy_kwh": ube / 1000.0, "k1": k1, "recharge_grid_energy_kwh": e_ac / 1000.0,
                 "unadjusted_city_range_km": r_city / ADJUSTMENT_FACTOR,
                 "unadjusted_highway_range_km": r_hwy / ADJUSTMENT_FACTOR})
    return Result("epa", figures, reasons, audits={**seq.audits("epa"), "epa_recharge": audit}, info=info)
