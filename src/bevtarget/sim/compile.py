"""Turn a validated ``Vehicle`` into the numeric form the kernels take.

``CompiledVehicle.p`` is the flat float64 parameter vector (layout in ``layout.py``),
``CompiledVehicle.maps`` a namedtuple of arrays (numba reads namedtuples natively).
Derived quantities (test mass, equivalent mass, radii, speed limits, thermal
defaults, usable energy) are computed here once, so nothing in the kernel derives.
"""

from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass

import numpy as np

from bevtarget.components.battery import pack_mass_kg, usable_energy_wh
from bevtarget.components.maps import (
    RPM_TO_RAD_S,
    cell_ocv_map,
    cell_resistance_maps,
    inverter_efficiency_map,
    map2d_arrays,
    motor_loss_map,
)
from bevtarget.components.tire import force_ratio_at, rolling_radius_m, slip_table
from bevtarget.sim import layout as L
from bevtarget.vehicle.schema import Axle, Motor, Vehicle

G = 9.80665  # standard gravity [m/s²]
MOTOR_ACTIVE_HEAT_J_PER_KG_K = 180.0  # 40 % of the mass (windings, stator) at 450 J/(kg K): estimate

Maps = namedtuple(
    "Maps",
    [
        "loss_x_f", "loss_y_f", "loss_z_f", "inv_x_f", "inv_y_f", "inv_z_f",
        "loss_x_r", "loss_y_r", "loss_z_r", "inv_x_r", "inv_y_r", "inv_z_r",
        "ocv_soc", "ocv_v", "r_soc", "r_temp", "r0", "r1", "tau_soc", "tau_temp", "tau1",
        "r2_soc", "r2_temp", "r2", "tau2_soc", "tau2_temp", "tau2",
        "slip_ratio_f", "slip_f", "slip_ratio_r", "slip_r", "dc_soc", "dc_power_w",
    ],
)


@dataclass(frozen=True)
class CompiledVehicle:
    """A vehicle in the numeric form the kernels take (``compile_vehicle``).

    Attributes
    ----------
    vehicle : Vehicle
        The validated vehicle it was compiled from.
    p : numpy.ndarray
        Flat float64 parameter vector, SI (indices in ``sim/layout.py``).
    maps : Maps
        The maps as arrays (namedtuple; numba reads it natively).
    usable_energy_wh : float
        Usable battery energy (UBE) [Wh]: chemical energy of the usable SoC window.
    pack_mass_kg : float
        Battery pack mass [kg].
    nominal_energy_wh : float
        Cells x capacity x nominal voltage [Wh].
    """

    vehicle: Vehicle
    p: np.ndarray
    maps: tuple
    usable_energy_wh: float
    pack_mass_kg: float
    nominal_energy_wh: float

    @property
    def name(self) -> str:
        return self.vehicle.name

    def with_params(self, **changes: float) -> CompiledVehicle:
        p = self.p.copy()
        for k, v in changes.items():
            p[L.IDX[k]] = v
        return CompiledVehicle(self.vehicle, p, self.maps, self.usable_energy_wh, self.pack_mass_kg, self.nominal_energy_wh)


def motor_thermal(m: Motor, coolant_c: float) -> tuple[float, float]:
    """Heat capacity [J/K] and winding-to-coolant resistance [K/W] (defaults documented in MODEL.md)."""
    c = m.heat_capacity_j_per_k or MOTOR_ACTIVE_HEAT_J_PER_KG_K * m.mass_kg
    if m.thermal_resistance_k_per_w is not None:
        return c, m.thermal_resistance_k_per_w
    # steady state at the continuous power (base speed) sits at the derating threshold
    p_cont = m.continuous_power_w or 0.5 * m.peak_power_w
    loss_cont = p_cont * (1.0 / m.peak_efficiency - 1.0) * 1.6  # off-peak point: ~1.6x the best-point loss
    return c, max(m.derate_start_c - coolant_c, 10.0) / loss_cont


def _axle_params(v: Vehicle, ax: Axle) -> tuple[list[float], tuple]:
    r = rolling_radius_m(ax.tire)
    vals = dict.fromkeys(L._AXLE, 0.0)
    tc = v.control.slip_target if v.control.traction_control else 1.0
    vals.update(r_wheel_m=r, mu=ax.tire.friction_coefficient, brake_t_max_nm=ax.brake_max_torque_nm, eta_tr=1.0,
                gear=1.0, n_motor=1.0, derate_end_c=1.0,
                tc_force_ratio=force_ratio_at(tc, ax.tire.slip_curve) if v.control.traction_control else 1.0,
                disconnect=1.0 if ax is (v.front if v.control.disconnect_axle == "front" else
                                         v.rear if v.control.disconnect_axle == "rear" else None) else 0.0)
    dummy = (np.array([0.0, 1.0]), np.array([0.0, 1.0]), np.zeros((2, 2)))
    maps: tuple = dummy + (np.array([0.0, 1.0]), np.array([0.0, 1.0]), np.ones((2, 2)))
    if ax.drive is not None:
        d = ax.drive
        m, t = d.motor, d.transmission
        c, rth = motor_thermal(m, v.thermal.edu_coolant_temp_c)
        vals.update(
            has_drive=1.0, n_motor=float(d.motor_count), gear=t.ratio, eta_tr=t.efficiency, t_drag_nm=t.drag_torque_nm,
            t_max_in_nm=t.max_input_torque_nm,
            w_max_rad_s=min(m.max_speed_rpm, t.max_input_speed_rpm) * RPM_TO_RAD_S,
            t_peak_nm=m.peak_torque_nm, p_peak_w=m.peak_power_w, regen_frac=m.regen_torque_fraction,
            mot_c_j_per_k=c, mot_r_k_per_w=rth, derate_start_c=m.derate_start_c, derate_end_c=m.derate_end_c,
            derate_min=m.derate_min_fraction,
        )
        lx, ly, lz = map2d_arrays(motor_loss_map(m))
        ix, iy, iz = map2d_arrays(inverter_efficiency_map(d.inverter, m))
        maps = (lx * RPM_TO_RAD_S, ly, lz, ix * RPM_TO_RAD_S, iy, iz)
    return [vals[n] for n in L._AXLE], maps


def compile_vehicle(v: Vehicle) -> CompiledVehicle:
    """The numeric form of a vehicle that the kernels take; derived quantities computed once.

    Parameters
    ----------
    v : Vehicle
        A validated vehicle (``load_vehicle``); to compile a reference string use
        ``bevtarget.procedures.base.as_compiled``.

    Returns
    -------
    CompiledVehicle
        ``.p`` (flat float64 parameter vector, SI; layout in ``sim/layout.py``), ``.maps``
        (the maps as arrays), ``.usable_energy_wh`` [Wh], ``.nominal_energy_wh`` [Wh],
        ``.pack_mass_kg`` [kg], ``.vehicle`` (the source ``Vehicle``).
    """
    b, cell, pack = v.body, v.battery.cell, v.battery.pack
    m_test = b.curb_mass_kg + b.driver_mass_kg + b.payload_kg
    pf, mf = _axle_params(v, v.front)
    pr, mr = _axle_params(v, v.rear)
    inertia = 0.0
    for ax, vals in ((v.front, pf), (v.rear, pr)):
        r = vals[L.A_R]
        inertia += 2 * b.wheel_inertia_kgm2 / r**2
        if ax.drive is not None:
            inertia += ax.drive.motor_count * ax.drive.motor.rotor_inertia_kgm2 * ax.drive.transmission.ratio**2 / r**2
    n_cells = pack.cells_series * pack.cells_parallel
    pack_mass = pack_mass_kg(n_cells, cell.mass_kg, pack.overhead_mass_fraction)
    ctl = v.control
    gov = ctl.speed_governor_kmh / 3.6 if ctl.speed_governor_kmh else 1e9
    base = dict(
        mass_test_kg=m_test, mass_eq_kg=m_test + inertia, cda_m2=b.drag_coefficient * b.frontal_area_m2,
        air_density_kg_per_m3=b.air_density_kg_per_m3,
        roll_coef=0.5 * (v.front.tire.rolling_resistance_kg_per_t + v.rear.tire.rolling_resistance_kg_per_t) / 1000.0,
        cg_height_m=b.cg_height_m, wheelbase_m=b.wheelbase_m, front_weight_fraction=b.front_weight_fraction,
        ambient_temp_c=b.ambient_temp_c,
        n_series=float(pack.cells_series), n_parallel=float(pack.cells_parallel), cell_capacity_ah=cell.capacity_ah,
        cell_v_min=cell.min_voltage_v, cell_v_max=cell.max_voltage_v, i_dis_cont_a=cell.max_continuous_discharge_a,
        i_dis_pulse_a=cell.max_pulse_discharge_a, i_chg_cont_a=cell.max_continuous_charge_a,
        i_chg_pulse_a=cell.max_pulse_charge_a, pulse_s=cell.pulse_duration_s, soc_min=pack.soc_min,
        soc_max=pack.soc_max, pack_heat_capacity_j_per_k=n_cells * cell.mass_kg * cell.specific_heat_j_per_kgk,
        pack_r_th_k_per_w=pack.thermal_resistance_k_per_w, cell_t_derate_c=cell.temp_derate_c,
        cell_t_max_c=cell.temp_max_c, cell_t_min_c=cell.temp_min_c,
        hv_load_w=v.auxiliaries.hv_load_w, lv_load_w=v.auxiliaries.lv_load_w, dcdc_eff=v.auxiliaries.dcdc_efficiency,
        pump_w=v.thermal.pump_power_w, bat_setpoint_c=v.thermal.battery_coolant_setpoint_c,
        bat_cool_max_w=v.thermal.battery_cooling_max_w, chiller_cop=v.thermal.chiller_cop,
        edu_coolant_c=v.thermal.edu_coolant_temp_c, split_capability=1.0 if ctl.torque_split == "capability" else 0.0,
        front_share=ctl.front_torque_share, regen_p_max_w=ctl.regen_max_power_w,
        regen_fade_mps=ctl.regen_fade_speed_mps, brake_share_front=ctl.regen_brake_share_front,
        tc_on=1.0 if ctl.traction_control else 0.0, slip_target=ctl.slip_target, governor_mps=gov,
        driver_kp=ctl.driver_kp, driver_ki=ctl.driver_ki,
        ac_p_max_w=v.charger.ac_power_max_w, ac_eff=v.charger.ac_efficiency, dc_p_max_w=v.charger.dc_power_max_w,
        dc_eff=v.charger.dc_efficiency,
    )
    # an axle without drive keeps a neutral share: all demand goes to the driven axle
    if v.front.drive is None:
        base["front_share"] = 0.0
    if v.rear.drive is None:
        base["front_share"] = 1.0
    p = np.array([base[n] for n in L._P] + pf + pr, dtype=np.float64)
    assert p.shape[0] == L.N_PARAMS

    ocv = cell_ocv_map(cell)
    rm = cell_resistance_maps(cell)
    rf, sf = slip_table(v.front.tire.slip_curve)
    rr, sr = slip_table(v.rear.tire.slip_curve)
    if v.charger.dc_power_curve is not None:
        dcs, dcp = np.asarray(v.charger.dc_power_curve.x, float), np.asarray(v.charger.dc_power_curve.y, float)
    else:
        dcs, dcp = np.array([0.0, 1.0]), np.array([1e9, 1e9])

    def a2(name: str) -> tuple:
        return map2d_arrays(rm[name])

    r0x, r0y, r0z = a2("r0")
    _, _, r1z = a2("r1")
    if rm["r1"].x != rm["r0"].x or rm["r1"].y != rm["r0"].y:
        raise ValueError("r1 map must share the axes of the r0 map")
    maps = Maps(
        *mf, *mr, np.asarray(ocv.x, float), np.asarray(ocv.y, float), r0x, r0y, r0z, r1z, *a2("tau1"),
        *a2("r2"), *a2("tau2"), rf, sf, rr, sr, dcs, dcp,
    )
    return CompiledVehicle(
        vehicle=v, p=p, maps=maps, usable_energy_wh=usable_energy_wh(v.battery), pack_mass_kg=pack_mass,
        nominal_energy_wh=n_cells * cell.capacity_ah * cell.nominal_voltage_v,
    )


def static_axle_loads(cv: CompiledVehicle) -> tuple[float, float]:
    m = cv.p[L.MASS_TEST]
    wf = cv.p[L.WF]
    return m * G * wf, m * G * (1 - wf)

