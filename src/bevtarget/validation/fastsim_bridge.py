"""FASTSim 3.1 vehicles and cycles as bevtarget ones, for a side-by-side comparison.

FASTSim (NREL/NLR, https://github.com/NatLabRockies/fastsim, BSD-3) is an optional
dependency: ``pip install -e .[compare]`` pulls ``fastsim==3.1.0``. It is imported
only inside the functions here, so bevtarget works without it.

Mapping (also the table in ``docs/VALIDATION.md`` §1). FASTSim field -> bevtarget:

==========================================  ==============================================
``mass_kilograms`` (test mass)              ``body.curb_mass_kg`` = mass - 75, driver 75 kg
``chassis.drag_coef``                       ``body.drag_coefficient``
``chassis.frontal_area_square_meters``      ``body.frontal_area_m2``
``chassis.wheel_radius_meters``             ``tire.rolling_radius_m`` (both axles)
``chassis.wheel_rr_coef``                   ``tire.rolling_resistance_kg_per_t`` x 1000
``chassis.wheel_inertia_kilogram_square_m`` ``body.wheel_inertia_kgm2`` (per wheel)
``chassis.wheel_fric_coef``                 ``tire.friction_coefficient``
``chassis.cg_height_meters`` (sign = axle)  ``body.cg_height_m`` = abs(value)
``chassis.drive_type``                      driven axle (FWD -> front, RWD -> rear)
``chassis.drive_axle_weight_frac``          ``body.front_weight_fraction`` (1 - f for RWD)
``chassis.wheel_base_meters``               ``body.wheelbase_m``
``em.pwr_out_max_watts``                    ``motor.peak_power_w``
``em.eff_interp_achieved`` (peak)           ``inverter x motor peak efficiency`` = peak
                                            (FASTSim's machine lumps motor and inverter:
                                            inverter 98 %, or peak/0.99 if higher; motor
                                            the rest)
``transmission.eff_interp``                 ``transmission.efficiency``
``res.energy_capacity_joules x (max-min)``  usable energy, in bevtarget's default window
                                            3-97 % (FASTSim's window is a voltage-free
                                            bucket; the Bolt's goes to 100 %, where an OCV
                                            model at 4.2 V accepts no regen)
``res.pwr_out_max_watts``                   BMS pulse discharge power at full charge
``pwr_aux_base_watts``                      ``auxiliaries.hv_load_w`` (a DC-bus load, as in
                                            FASTSim); ``lv_load_w`` = 0, ``pump_power_w`` = 0
air density (drag) 1.1728 kg/m³             ``body.air_density_kg_per_m3`` (see constant)
cycle ambient 295.15 K                      ``body.ambient_temp_c`` = 22
==========================================  ==============================================

What FASTSim does not have comes from public data (``PUBLIC_DATA``, with sources) or
from the validation defaults (``bevtarget.validation.realcars.DEFAULTS``): motor peak
torque, gear ratio, motor speed limit, tire size, cell chemistry and voltage class,
cell resistance, the generated motor loss / inverter efficiency maps, transmission
drag torque and rotor inertia (bevtarget defaults, FASTSim has neither).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from bevtarget.data.cycles import Cycle, from_arrays
from bevtarget.validation.realcars import CarSpec, car_to_vehicle
from bevtarget.vehicle.load import with_overrides
from bevtarget.vehicle.schema import Vehicle

FASTSIM_VERSION = "3.1.0"
# The density FASTSim 3.1 uses for aerodynamic drag: its standard air, 99 346.3 Pa at 22 °C
# with R = 287 J/(kg K) (fastsim-core air properties, "STD_DENSITY" 1.172); its records
# show 1.2 kg/m³ (f2_const_air_density) but the drag power it reports is exactly
# 0.5 x 1.1728 x CdA x v³ (checked against its per-step pwr_drag_watts).
FASTSIM_AIR_DENSITY_KG_PER_M3 = 99346.3 / (287.0 * 295.15)
RPM_TO_RAD_S = 2.0 * math.pi / 60.0


@dataclass(frozen=True)
class PublicData:
    """What a FASTSim vehicle file lacks, from public specifications."""

    key: str
    torque_nm: float
    gear_ratio: float | None
    motor_max_speed_rpm: float | None
    tire: str
    chemistry: str
    voltage_class_v: int
    top_speed_kmh: float
    width_m: float
    height_m: float
    motor_type: str
    source: str


# FASTSim resource name -> public data (values recalled from the named public sources; see
# src/bevtarget/validation/data/real_cars_sources.md for the caveat on recalled values).
PUBLIC_DATA: dict[str, PublicData] = {
    "2022 Tesla Model 3 RWD thrml.yaml": PublicData(
        "tesla_model3_rwd_2022", 420.0, 9.04, None, "235/45R18", "LFP", 400, 225.0, 1.849, 1.443, "PMSM",
        "torque: EV-database; gear 9.04: public rear-drive-unit teardowns; LFP (CATL) for the 2022 RWD; "
        "motor speed: validation default 16 000 rpm; 225 km/h: Tesla spec page"),
    "2020 Chevrolet Bolt EV thrml.yaml": PublicData(
        "chevrolet_bolt_2020", 360.0, 7.05, 8810.0, "215/50R17", "NMC", 400, 146.0, 1.765, 1.595, "PMSM",
        "GM Bolt EV press kit / SAE 2016-01-1228 (360 N·m, 7.05:1, 8 810 rpm); LG Chem NMC 96s3p 350 V; "
        "146 km/h (91 mph): GM"),
    "2016 Nissan Leaf 30 kWh thrml.yaml": PublicData(
        "nissan_leaf_30_2016", 254.0, 8.19, 10390.0, "205/55R16", "NMC", 400, 144.0, 1.770, 1.550, "PMSM",
        "Nissan press kit (EM57 80 kW 254 N·m, 10 390 rpm, reduction 8.19); AESC 96s2p 360 V; 144 km/h: Nissan"),
    "2022_Renault_Zoe_ZE50_R135.yaml": PublicData(
        "renault_zoe_r135_2022", 245.0, None, None, "195/55R16", "NMC", 400, 140.0, 1.730, 1.562, "EESM",
        "Renault press kit (R135: 245 N·m, wound-rotor motor, 140 km/h); LG Chem NMC 400 V; gear ratio "
        "not published: validation default rule"),
}
FASTSIM_BEVS = list(PUBLIC_DATA)
FASTSIM_CYCLES = ["udds.csv", "hwfet.csv"]


def fastsim_available() -> bool:
    try:
        import fastsim  # noqa: F401
    except ImportError:
        return False
    return True


def _fastsim():
    try:
        import fastsim
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("FASTSim is an optional extra: pip install -e .[compare]  (fastsim==3.1.0)") from exc
    return fastsim


def _unwrap(x: Any) -> Any:
    """FASTSim serialises arrays as {'v': 1, 'dim': [...], 'data': [...]}; return the data."""
    if isinstance(x, dict) and "data" in x and "dim" in x:
        return x["data"]
    return x


def em_efficiency_curve(em: dict) -> tuple[np.ndarray, np.ndarray, str]:
    """(output power fraction, efficiency, strategy 'linear'|'step_lower') of a FASTSim machine."""
    interp = em["eff_interp_achieved"]
    data = interp["data"]
    grid = np.asarray(_unwrap(data["grid"][0]), float)
    values = np.asarray(_unwrap(data["values"]), float)
    strat = interp.get("strategy")
    kind = "step_lower" if isinstance(strat, dict) and strat.get("Step") == "Lower" else "linear"
    return grid, values, kind


def eval_curve(grid: np.ndarray, values: np.ndarray, kind: str, x: np.ndarray) -> np.ndarray:
    """Evaluate a FASTSim 1-D efficiency curve (clamped at the ends)."""
    x = np.clip(np.asarray(x, float), grid[0], grid[-1])
    if kind == "step_lower":
        i = np.clip(np.searchsorted(grid, x, side="right") - 1, 0, grid.size - 1)
        return values[i]
    return np.interp(x, grid, values)


def _constant(x: Any) -> float:
    if isinstance(x, int | float):
        return float(x)
    if isinstance(x, dict) and "Constant" in x:
        return float(x["Constant"])
    raise ValueError(f"expected a constant FASTSim efficiency, got {str(x)[:80]}")


def fastsim_vehicle_dict(resource: str) -> dict:
    fs = _fastsim()
    return fs.Vehicle.from_resource(resource).to_dict()


def spec_from_fastsim(resource: str, fsv: dict | None = None) -> CarSpec:
    """The ``CarSpec`` of a shipped FASTSim BEV (mapping in the module docstring)."""
    pub = PUBLIC_DATA[resource]
    d = fsv if fsv is not None else fastsim_vehicle_dict(resource)
    ch = d["chassis"]
    bev = d["pt_type"]["BEV"]
    res, em, trans = bev["res"], bev["em"], bev["transmission"]
    _, eff, _ = em_efficiency_curve(em)
    peak = float(eff.max())
    inv = max(0.98, peak / 0.99)
    mot = peak / inv
    drive = {"FWD": "FWD", "RWD": "RWD"}[ch["drive_type"]]
    f_drive = float(ch["drive_axle_weight_frac"])
    e_wh = float(res["energy_capacity_joules"]) / 3600.0
    soc_min, soc_max = float(res["min_soc"]), float(res["max_soc"])
    return CarSpec(
        key=pub.key, name=f"{d['name']} (FASTSim {FASTSIM_VERSION} file)", drive=drive,
        mass_kg=float(d["mass_kilograms"]), mass_basis="EU",
        drag_coefficient=float(ch["drag_coef"]), frontal_area_m2=float(ch["frontal_area_square_meters"]),
        width_m=pub.width_m, height_m=pub.height_m, wheelbase_m=float(ch["wheel_base_meters"]),
        tire_front=pub.tire, motor_type=pub.motor_type, motor_power_w=float(em["pwr_out_max_watts"]),
        motor_torque_nm=pub.torque_nm, chemistry=pub.chemistry, voltage_class_v=pub.voltage_class_v,
        usable_energy_wh=e_wh * (soc_max - soc_min), top_speed_kmh=pub.top_speed_kmh, top_speed_governed="unknown",
        gear_ratio=pub.gear_ratio, motor_max_speed_rpm=pub.motor_max_speed_rpm,
        sources={"fastsim": f"FASTSim {FASTSIM_VERSION} resource '{resource}'", "public": pub.source},
        rolling_radius_m=float(ch["wheel_radius_meters"]),
        rolling_resistance_kg_per_t=float(ch["wheel_rr_coef"]) * 1000.0,
        friction_coefficient=float(ch["wheel_fric_coef"]),
        wheel_inertia_kgm2=float(ch["wheel_inertia_kilogram_square_meters"]),
        cg_height_m=abs(float(ch["cg_height_meters"])),
        front_weight_fraction=f_drive if drive == "FWD" else 1.0 - f_drive,
        motor_peak_efficiency=mot, inverter_peak_efficiency=inv,
        transmission_efficiency=_constant(trans["eff_interp"]),
        battery_power_w=float(res["pwr_out_max_watts"]) if res.get("pwr_out_max_watts") else None,
    )


def vehicle_from_fastsim(resource: str, fsv: dict | None = None) -> Vehicle:
    """bevtarget ``Vehicle`` of a shipped FASTSim BEV, test mass = FASTSim's mass."""
    d = fsv if fsv is not None else fastsim_vehicle_dict(resource)
    spec = spec_from_fastsim(resource, d)
    v = car_to_vehicle(spec, governor=False)
    return with_overrides(v, {
        "name": spec.key,
        "sources": {"mapping": f"bevtarget.validation.fastsim_bridge from FASTSim {FASTSIM_VERSION} '{resource}'",
                    "public data": spec.sources["public"], "defaults": "bevtarget.validation.realcars.DEFAULTS"},
        "auxiliaries.hv_load_w": float(d["pwr_aux_base_watts"]),
        "auxiliaries.lv_load_w": 0.0,
        "thermal.pump_power_w": 0.0,
        "body.air_density_kg_per_m3": FASTSIM_AIR_DENSITY_KG_PER_M3,
        "body.ambient_temp_c": 22.0,
    })


def fastsim_like(v: Vehicle, resource: str, fsv: dict | None = None, *, level: int = 2) -> Vehicle:
    """Ablation variants that remove, step by step, physics FASTSim does not model.

    level 1: rotor inertia 0 and transmission drag torque 0 (FASTSim has neither);
    level 2: also the motor loss map built from FASTSim's efficiency-vs-output-power curve
    (loss = P (1/eta(P/P_max) - 1)) with a lossless inverter, so the drive unit's
    efficiency is FASTSim's.
    """
    d = fsv if fsv is not None else fastsim_vehicle_dict(resource)
    axle = "front" if v.front.drive is not None else "rear"
    ov: dict[str, Any] = {f"{axle}.drive.motor.rotor_inertia_kgm2": 0.0, f"{axle}.drive.transmission.drag_torque_nm": 0.0}
    if level >= 2:
        m = getattr(v, axle).drive.motor
        grid, eff, kind = em_efficiency_curve(d["pt_type"]["BEV"]["em"])
        speeds = np.linspace(0.0, m.max_speed_rpm, 41)
        torques = np.linspace(0.0, m.peak_torque_nm, 31)
        w, t = np.meshgrid(speeds * RPM_TO_RAD_S, torques, indexing="ij")
        p = w * t
        e = eval_curve(grid, eff, kind, p / m.peak_power_w)
        loss = p * (1.0 / e - 1.0)
        ov[f"{axle}.drive.motor.loss_map"] = {"x_name": "speed_rpm", "y_name": "torque_nm", "z_name": "loss_w",
                                              "x": speeds.tolist(), "y": torques.tolist(), "z": loss.tolist()}
        ov[f"{axle}.drive.inverter.efficiency_map"] = {
            "x_name": "speed_rpm", "y_name": "torque_nm", "z_name": "efficiency", "x": [0.0, m.max_speed_rpm],
            "y": [0.0, m.peak_torque_nm], "z": [[1.0, 1.0], [1.0, 1.0]]}
    return with_overrides(v, ov)


# ------------------------------------------------------------------------------- cycles
def cycle_to_fastsim(cycle: Cycle):
    """A FASTSim ``Cycle`` from a bevtarget one (1 Hz or any step; grade kept)."""
    fs = _fastsim()
    return fs.Cycle.from_dict({
        "name": cycle.name, "time_seconds": [float(t) for t in cycle.time_s - cycle.time_s[0]],
        "speed_meters_per_second": [float(v) for v in cycle.speed_mps],
        "grade": [float(g) for g in cycle.grade],
    })


def cycle_from_fastsim(resource: str) -> Cycle:
    """A bevtarget ``Cycle`` from a FASTSim cycle resource (e.g. ``udds.csv``)."""
    fs = _fastsim()
    d = fs.Cycle.from_resource(resource).to_dict()
    return from_arrays(resource.removesuffix(".csv").upper(), d["time_seconds"], d["speed_meters_per_second"],
                       d.get("grade") or None)


# ------------------------------------------------------------------------------- runs
def run_fastsim(resource: str, fcyc) -> dict[str, Any]:
    """Run FASTSim on one cycle; energies at the battery per km.

    ``battery_chemical`` = ``res.energy_out_chemical_joules`` (battery loss included),
    ``battery_terminal`` = ``res.energy_out_electrical_joules``.
    """
    fs = _fastsim()
    sd = fs.SimDrive(fs.Vehicle.from_resource(resource), fcyc)
    sd.run()
    d = sd.to_dict()
    st = d["veh"]["state"]
    bev = d["veh"]["pt_type"]["BEV"]
    rs = bev["res"]["state"]
    km = st["dist_meters"] / 1000.0

    def per_km(j: float) -> float:
        return j / 3600.0 / km

    return {"distance_km": km, "chemical_wh_per_km": per_km(rs["energy_out_chemical_joules"]),
            "terminal_wh_per_km": per_km(rs["energy_out_electrical_joules"]),
            "aux_wh_per_km": per_km(st["energy_aux_joules"]),
            "breakdown_wh_per_km": {
                "aero_drag": per_km(st["energy_drag_joules"]), "rolling_resistance": per_km(st["energy_rr_joules"]),
                "friction_brake": per_km(st["energy_brake_joules"]),
                "drive_unit_loss": per_km(bev["em"]["state"]["energy_loss_joules"]),
                "transmission_loss": per_km(bev["transmission"]["state"]["energy_loss_joules"]),
                "battery_loss": per_km(rs["energy_loss_joules"]), "auxiliaries": per_km(st["energy_aux_joules"])}}


def run_bevtarget(v: Vehicle, cycle: Cycle, *, soc_start: float | None = None) -> dict[str, Any]:
    """Run bevtarget on one cycle (default from a full battery), same quantities as ``run_fastsim``.

    ``soc_start``: displayed SoC at the start (None = full).
    """
    from bevtarget.sim.compile import compile_vehicle
    from bevtarget.sim.run import run_cycle

    r = run_cycle(compile_vehicle(v), cycle, soc_start=soc_start)
    km = r.distance_m / 1000.0

    def per_km(name: str) -> float:
        return r.energy_wh(name) / km

    return {"distance_km": km, "chemical_wh_per_km": per_km("battery_chemical"),
            "terminal_wh_per_km": per_km("battery_terminal"), "aux_wh_per_km": per_km("auxiliaries"),
            "audit_rel_error": r.audit().rel_error,
            "breakdown_wh_per_km": {
                "aero_drag": per_km("aero_drag"), "rolling_resistance": per_km("rolling_resistance"),
                "friction_brake": per_km("friction_brake"),
                "drive_unit_loss": per_km("motor_loss") + per_km("inverter_loss"),
                "transmission_loss": per_km("transmission_loss"), "battery_loss": per_km("battery_loss"),
                "auxiliaries": per_km("auxiliaries"), "tire_slip_loss": per_km("slip_loss")}}
