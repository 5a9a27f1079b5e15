"""Turn a validated ``Vehicle`` into the numeric form the kernels take.

``CompiledVehicle.p`` is the flat float64 parameter vector (layout in ``layout.py``),
``CompiledVehicle.maps`` a namedtuple of arrays (numba reads namedtuples natively).
Derived quantities (test mass, equivalent mass, radii, speed limits, thermal
defaults, usable energy) are computed here once, so nothing in the kernel derives;
hence a changed vehicle is compiled again from its ``Vehicle`` (``with_overrides``,
then :func:`compile_vehicle`), never patched in ``p``.

Cell maps: the kernel looks R0 and R1 up on one pair of axes (``Maps.r_soc``,
``Maps.r_temp``). When a vehicle's R0 and R1 maps (either given by the user, or one given
and the other generated) have different axes, both are resampled with the one
interpolator (``components.maps.interp2``) onto the union of their axes: every R0 and R1
lookup inside a map gives the same value as before (a piecewise-bilinear map is exact on a
refinement of its grid, and its edge values hold outside it, as the lookups clamp); only
the range outside which a lookup counts as clamped becomes the union's.
"""

from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass

import numpy as np

from bevtarget.components.battery import nominal_energy_wh, pack_mass_kg, usable_energy_wh
from bevtarget.components.map_types import Map2D
from bevtarget.components.maps import (
    RPM_TO_RAD_S,
    cell_ocv_map,
    cell_resistance_maps,
    interp2,
    inverter_efficiency_map,
    map2d_arrays,
    motor_loss_map,
)
from bevtarget.components.tire import force_ratio_at, rolling_radius_m, slip_table
from bevtarget.sim import layout as L
from bevtarget.vehicle.schema import Axle, Body, Motor, Vehicle

G = 9.80665  # standard gravity [m/s²]
MOTOR_ACTIVE_HEAT_J_PER_KG_K = 180.0  # 40 % of the mass (windings, stator) at 450 J/(kg K): estimate

Maps = namedtuple(
    "Maps",
    [
        # per axle (_f front, _r rear): motor loss [W] over (speed [rad/s], torque [N·m]), inverter efficiency
        "loss_x_f", "loss_y_f", "loss_z_f", "inv_x_f", "inv_y_f", "inv_z_f",
        "loss_x_r", "loss_y_r", "loss_z_r", "inv_x_r", "inv_y_r", "inv_z_r",
        # cell: OCV [V] over SoC; R0, R1 [Ω] on shared axes (SoC, temperature [°C]); tau1, R2, tau2 on their own
        "ocv_soc", "ocv_v", "r_soc", "r_temp", "r0", "r1", "tau_soc", "tau_temp", "tau1",
        "r2_soc", "r2_temp", "r2", "tau2_soc", "tau2_temp", "tau2",
        # tire force ratio over slip, per axle; DC charging power [W] over SoC
        "slip_ratio_f", "slip_f", "slip_ratio_r", "slip_r", "dc_soc", "dc_power_w",
    ],
)
"""The kernels' map arrays, built by keyword in :func:`compile_vehicle`."""

AxleMaps = namedtuple("AxleMaps", ["loss_x", "loss_y", "loss_z", "inv_x", "inv_y", "inv_z"])
"""One axle's motor-loss and inverter-efficiency arrays (speeds in rad/s)."""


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


def motor_thermal(m: Motor, coolant_c: float) -> tuple[float, float]:
    """Heat capacity [J/K] and winding-to-coolant resistance [K/W] (defaults documented in MODEL.md)."""
    c = m.heat_capacity_j_per_k or MOTOR_ACTIVE_HEAT_J_PER_KG_K * m.mass_kg
    if m.thermal_resistance_k_per_w is not None:
        return c, m.thermal_resistance_k_per_w
    # steady state at the continuous power (base speed) sits at the derating threshold
    p_cont = m.continuous_power_w or 0.5 * m.peak_power_w
    loss_cont = p_cont * (1.0 / m.peak_efficiency - 1.0) * 1.6  # off-peak point: ~1.6x the best-point loss
    return c, max(m.derate_start_c - coolant_c, 10.0) / loss_cont


# ---- de-energized (idle) drag of a motor by machine type (task "split", issue 11; docs/MODEL.md §VCU)
# The generated loss map's zero-torque loss at base speed is Motor.no_load_loss_fraction x peak power,
# split into iron loss c_fe (x w^1.5 below, x w above base speed) and bearings/windage c_m w^2 / 5 with
# c_m = c_fe / 4 (components/maps.py). De-energized, a PMSM keeps its magnet flux, hence the iron loss,
# plus bearings/windage; an ASM (no magnets) and an EESM with its field off have no rotor flux: bearings
# and windage only. The field-weakening (d-axis) current term of the map is zero with the inverter off.
IDLE_IRON_SHARE = {"PMSM": 1.0, "ASM": 0.0, "EESM": 0.0}


def _idle_drag(m: Motor) -> dict[str, float]:
    """Idle-drag coefficients of one motor: iron and mechanical loss [W] at base speed, base speed [rad/s]."""
    no_load_w = float(m.no_load_loss_fraction) * m.peak_power_w  # c_fe + c_m / 5 (x peak power)
    iron_w = no_load_w / (1.0 + 1.0 / 20.0)  # c_fe, as in components/maps._motor_shape
    return dict(idle_iron_w=iron_w * IDLE_IRON_SHARE[m.machine_type], idle_mech_w=iron_w / 20.0,
                base_speed_rad_s=m.peak_power_w / m.peak_torque_nm)


def _axle_params(v: Vehicle, ax: Axle) -> tuple[list[float], AxleMaps]:
    r = rolling_radius_m(ax.tire)
    vals = dict.fromkeys(L._AXLE, 0.0)
    tc = v.control.slip_target if v.control.traction_control else 1.0
    vals.update(r_wheel_m=r, mu=ax.tire.friction_coefficient, brake_t_max_nm=ax.brake_max_torque_nm, eta_tr=1.0,
                gear=1.0, n_motor=1.0, derate_end_c=1.0,
                tc_force_ratio=force_ratio_at(tc, ax.tire.slip_curve) if v.control.traction_control else 1.0,
                disconnect=1.0 if ax is (v.front if v.control.disconnect_axle == "front" else
                                         v.rear if v.control.disconnect_axle == "rear" else None) else 0.0)
    unit = np.array([0.0, 1.0])
    maps = AxleMaps(loss_x=unit, loss_y=unit, loss_z=np.zeros((2, 2)), inv_x=unit, inv_y=unit, inv_z=np.ones((2, 2)))
    if ax.drive is not None:
        d = ax.drive
        m, t = d.motor, d.transmission
        c, rth = motor_thermal(m, v.thermal.edu_coolant_temp_c)
        vals.update(
            has_drive=1.0, n_motor=float(d.motor_count), gear=t.ratios[0], eta_tr=t.efficiencies[0],
            t_drag_nm=t.drag_torques_nm[0],
            t_max_in_nm=t.max_input_torque_nm,
            w_max_rad_s=min(m.max_speed_rpm, t.max_input_speed_rpm) * RPM_TO_RAD_S,
            t_peak_nm=m.peak_torque_nm, p_peak_w=m.peak_power_w, regen_frac=m.regen_torque_fraction,
            mot_c_j_per_k=c, mot_r_k_per_w=rth, derate_start_c=m.derate_start_c, derate_end_c=m.derate_end_c,
            derate_min=m.derate_min_fraction,
        )
        # envelope realism (issue 11, task awdcars): rated DC voltage (default: the pack's nominal) and the
        # axle's DC current at rated power, P_peak / (eta_motor eta_inverter U_rated) per motor
        u_rated = m.rated_voltage_v or v.battery.pack.cells_series * v.battery.cell.nominal_voltage_v
        vals.update(u_rated_v=u_rated, i_dc_rated_a=d.motor_count * m.peak_power_w
                    / (m.peak_efficiency * d.inverter.peak_efficiency * u_rated))
        vals.update(_idle_drag(m))  # task "split": de-energized drag by machine type
        lx, ly, lz = map2d_arrays(motor_loss_map(m))
        ix, iy, iz = map2d_arrays(inverter_efficiency_map(d.inverter, m))
        maps = AxleMaps(loss_x=lx * RPM_TO_RAD_S, loss_y=ly, loss_z=lz, inv_x=ix * RPM_TO_RAD_S, inv_y=iy, inv_z=iz)
    vals.update(_gear_table(ax, r))
    return [vals[n] for n in L._AXLE], maps


def _gear_table(ax: Axle, r_wheel_m: float) -> dict[str, float]:
    """The gearbox block of one axle (gearbox task): gear table, shift settings, rotor equivalent mass.

    The table is 1st gear first; slots beyond the last gear repeat it. Without a drive unit:
    one gear of ratio 1 (never read).
    """
    out = {"n_gears": 1.0}
    ratios, etas, drags = (1.0,), (1.0,), (0.0,)
    if ax.drive is not None:
        t = ax.drive.transmission
        ratios, etas, drags = t.ratios, t.efficiencies, t.drag_torques_nm
        out.update(n_gears=float(t.n_gears), shift_time_s=t.shift_time_s, shift_hysteresis_w=t.shift_hysteresis_w,
                   min_time_in_gear_s=t.min_time_in_gear_s,
                   rotor_mass_eq_kg=ax.drive.motor_count * ax.drive.motor.rotor_inertia_kgm2 / r_wheel_m**2)
    for i in range(L.MAX_GEARS):
        j = min(i, len(ratios) - 1)
        out[f"gear_{i + 1}"] = ratios[j]
        out[f"eta_tr_{i + 1}"] = etas[j]
        out[f"t_drag_{i + 1}_nm"] = drags[j]
    return out


def shared_axes(a: Map2D, b: Map2D) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Two 2-D maps on one pair of axes: (x, y, z of ``a``, z of ``b``).

    Maps that already share their axes are returned as they are. Otherwise both are
    resampled with the kernel's interpolator (``interp2``, clamping at the edges) onto the
    union of their x and of their y axes; on that refined grid bilinear interpolation gives
    back each map's own values everywhere (see the module docstring).
    """
    ax, ay, az = map2d_arrays(a)
    bx, by, bz = map2d_arrays(b)
    if np.array_equal(ax, bx) and np.array_equal(ay, by):
        return ax, ay, az, bz
    x, y = np.union1d(ax, bx), np.union1d(ay, by)
    not_counted = np.zeros(1, np.int64)  # resampling outside one map's axes is not a kernel lookup

    def on_grid(mx: np.ndarray, my: np.ndarray, mz: np.ndarray) -> np.ndarray:
        return np.array([[interp2(mx, my, mz, float(qx), float(qy), not_counted) for qy in y] for qx in x])

    return x, y, on_grid(ax, ay, az), on_grid(bx, by, bz)


# ----------------------------------------------------------------- task roadload: test mass, road load
MRO_DRIVER_KG = 75.0  # driver in the EU mass in running order (Reg. (EU) 2017/1151 Art. 2; (EU) 1230/2012)
TEST_EXTRA_KG = 25.0  # added to MRO + MO for the test mass (GTR 15 Annex 4 §4.2.1.3.1)
CLASS3_LOAD_SHARE = 0.15  # share of the maximum vehicle load in the test mass, class 3 (same)
# maximum vehicle load LM - MRO - MO - 25 kg when no max laden mass is given [kg]: engineering
# estimate, typical of 5-seat C/D-segment cars (the same default as the real-car validation)
DEFAULT_MAX_LOAD_KG = 450.0
KMH = 3.6  # km/h per m/s


def wltp_test_mass_kg(b: Body, default_max_load_kg: float = DEFAULT_MAX_LOAD_KG) -> tuple[float, str]:
    """WLTP test mass of class 3 [kg] and a note on its basis.

    TM = MRO + MO + 25 kg + 0.15 (LM - MRO - MO - 25 kg) (Reg. (EU) 2017/1151 Sub-Annex 4 §2.5.2,
    GTR 15 Annex 4 §4.2.1.3.1), MRO = curb mass + 75 kg driver, MO = ``optional_equipment_mass_kg``,
    LM = ``max_laden_mass_kg`` (schema: not below MRO + MO + 25 kg); without LM the maximum vehicle
    load is ``default_max_load_kg``.
    """
    mro = b.curb_mass_kg + MRO_DRIVER_KG
    mo = b.optional_equipment_mass_kg
    if b.max_laden_mass_kg is not None:
        load = b.max_laden_mass_kg - mro - mo - TEST_EXTRA_KG
        basis = f"max laden mass {b.max_laden_mass_kg:.0f} kg"
    else:
        load = default_max_load_kg
        basis = f"max laden mass not given: maximum vehicle load taken as {load:.0f} kg (estimate)"
    return mro + mo + TEST_EXTRA_KG + CLASS3_LOAD_SHARE * max(load, 0.0), basis


REFERENCE_SPEEDS_KMH = tuple(float(s) for s in range(20, 131, 10))  # coast-down v_j, GTR 15 Annex 4 §4.3.1.2
DELTA_V_KMH = 5.0  # half width Δv of the coast-down intervals [km/h], GTR 15 Annex 4 §4.3.1.4.2
START_MARGIN_KMH = 10.0  # a coast-down starts 10 km/h above the highest reference speed (Annex 4 §4.3.1.3.1)
_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)


def coastdown_speeds_kmh(top_speed_kmh: float, speeds_kmh=REFERENCE_SPEEDS_KMH, delta_v_kmh: float = DELTA_V_KMH):
    """The reference speeds a car with this top speed can coast down from [km/h]."""
    return np.array([s for s in speeds_kmh if s + delta_v_kmh + START_MARGIN_KMH <= top_speed_kmh + 1e-9], float)


def fit_road_load(speeds_kmh: np.ndarray, forces_n: np.ndarray) -> tuple[float, float, float]:
    """Least-squares fit of F = f0 + f1 v + f2 v² (v in km/h): (f0 [N], f1 [N/(km/h)], f2 [N/(km/h)²])
    (GTR 15 Annex 4 §4.3.1.4.4)."""
    s = np.asarray(speeds_kmh, float)
    c, *_ = np.linalg.lstsq(np.column_stack([np.ones_like(s), s, s * s]), np.asarray(forces_n, float), rcond=None)
    return float(c[0]), float(c[1]), float(c[2])


def quadratic_coastdown_forces_n(c: tuple[float, float, float], speeds_kmh: np.ndarray,
                                 delta_v_kmh: float = DELTA_V_KMH) -> np.ndarray:
    """F_j = 2 Δv / ∫ dv / F(v) over [v_j - Δv, v_j + Δv] of the curve F = c0 + c1 v + c2 v² (v in
    km/h): the forces a coast-down of that curve gives (the mass cancels), Gauss-Legendre quadrature."""
    s = np.asarray(speeds_kmh, float)[:, None] + delta_v_kmh * _GL_X[None, :]
    inv = (_GL_W[None, :] / (c[0] + c[1] * s + c[2] * s * s)).sum(axis=1)  # ∫ dv/F / Δv
    return 2.0 / inv


def dyno_set_coefficients(f: tuple[float, float, float], speeds_kmh: np.ndarray) -> tuple[float, float, float]:
    """The curve c0 + c1 v + c2 v² whose coast-down, fitted like the regulation, gives back ``f``.

    A coast-down's F_j is the harmonic mean of F over each interval, not F(v_j), so the fit of a
    coast-down of the curve f itself is off by about f2 Δv² (0.6-1 N). Certificates state the fit;
    the chassis dynamometer is set by iterating until its coast-down gives the target coefficients
    back (GTR 15 Annex 4 §8.1.3). The kernel takes the curve that iteration converges to
    (fixed point c <- c + f - fit(F_j(c)); c0 is kept >= 0).
    """
    if len(speeds_kmh) < 3:
        return f
    c = np.array(f, float)
    for _ in range(20):
        step = np.array(f) - np.array(fit_road_load(speeds_kmh, quadratic_coastdown_forces_n(tuple(c), speeds_kmh)))
        c = c + step
        c[0] = max(c[0], 0.0)
        if np.all(np.abs(step) <= 1e-12 * (1.0 + np.abs(np.array(f)))):
            break
    return float(c[0]), float(c[1]), float(c[2])


def road_load_equivalents(v: Vehicle) -> tuple[float, float, float]:
    """(c_d A [m²], rolling coefficient [-], f1 [N s/m]) the kernel's road load takes.

    Physical road load: the body's c_d A, the mean tire rolling coefficient and f1 = 0.
    Given coefficients (``v.road_load``), first set like a dynamometer (``dyno_set_coefficients``)
    to c0, c1, c2: c_d A = c2 / (½ ρ) with c2 in N/(m/s)² (so the drag is c2 v² whatever the air
    density), rolling coefficient = c0 / (TM g) with TM the WLTP test mass (so f0 holds at TM and
    scales with the simulated mass, the test-mass correction of f0 in Sub-Annex 4 §4.5.4 /
    GTR 15 Annex 4 §4.5.4), f1 = c1 in N/(m/s).
    """
    b = v.body
    if v.road_load is None:
        roll = 0.5 * (v.front.tire.rolling_resistance_kg_per_t + v.rear.tire.rolling_resistance_kg_per_t) / 1000.0
        return b.drag_coefficient * b.frontal_area_m2, roll, 0.0
    rl = v.road_load
    tm, _ = wltp_test_mass_kg(b)
    top = v.control.speed_governor_kmh or 1e9
    c0, c1, c2 = dyno_set_coefficients((rl.f0_n, rl.f1_n_per_kmh, rl.f2_n_per_kmh2), coastdown_speeds_kmh(top))
    return c2 * KMH**2 / (0.5 * b.air_density_kg_per_m3), c0 / (tm * G), c1 * KMH
# ----------------------------------------------------------------- end task roadload


def _collapse_constant(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A 2-D map with one value everywhere as 1 x 1 (``components.battery.cell_state`` then reads the
    value without a lookup, the same value); any other map unchanged [speed]."""
    if z.size and np.all(z == z.flat[0]):
        return x[:1].copy(), y[:1].copy(), z[:1, :1].copy()
    return x, y, z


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
            # rotors at the start gear (1st); the kernel corrects m_eq for the gear engaged (gearbox task)
            inertia += ax.drive.motor_count * ax.drive.motor.rotor_inertia_kgm2 * ax.drive.transmission.ratios[0]**2 / r**2
    n_cells = pack.cells_series * pack.cells_parallel
    pack_mass = pack_mass_kg(n_cells, cell.mass_kg, pack.overhead_mass_fraction)
    ctl = v.control
    gov = ctl.speed_governor_kmh / 3.6 if ctl.speed_governor_kmh else 1e9
    cda, roll_coef, f1 = road_load_equivalents(v)  # task roadload
    base = dict(
        mass_test_kg=m_test, mass_eq_kg=m_test + inertia, cda_m2=cda,
        air_density_kg_per_m3=b.air_density_kg_per_m3,
        roll_coef=roll_coef,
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
        road_load_f1_n_s_per_m=f1,  # task roadload
        # climate (task coldhot): inactive in the standard tests; procedures/climate.py sets them per run
        bat_heat_min_c=-273.15, bat_heater_w=0.0, pack_ua_w_per_k=0.0,
        torque_rate_nm_per_s=ctl.torque_rise_rate_nm_per_s,  # launch realism (issue 11, task awdcars)
        # task "split": strategy flag and the disconnect unit's engagement time
        split_efficiency=1.0 if ctl.torque_split == "efficiency" else 0.0,
        disconnect_engage_s=ctl.disconnect_engage_time_s,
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

    r_soc, r_temp, r0, r1 = shared_axes(rm["r0"], rm["r1"])
    tau_soc, tau_temp, tau1 = _collapse_constant(*map2d_arrays(rm["tau1"]))
    r2_soc, r2_temp, r2 = _collapse_constant(*map2d_arrays(rm["r2"]))
    tau2_soc, tau2_temp, tau2 = _collapse_constant(*map2d_arrays(rm["tau2"]))
    maps = Maps(
        loss_x_f=mf.loss_x, loss_y_f=mf.loss_y, loss_z_f=mf.loss_z, inv_x_f=mf.inv_x, inv_y_f=mf.inv_y,
        inv_z_f=mf.inv_z,
        loss_x_r=mr.loss_x, loss_y_r=mr.loss_y, loss_z_r=mr.loss_z, inv_x_r=mr.inv_x, inv_y_r=mr.inv_y,
        inv_z_r=mr.inv_z,
        ocv_soc=np.asarray(ocv.x, float), ocv_v=np.asarray(ocv.y, float),
        r_soc=r_soc, r_temp=r_temp, r0=r0, r1=r1, tau_soc=tau_soc, tau_temp=tau_temp, tau1=tau1,
        r2_soc=r2_soc, r2_temp=r2_temp, r2=r2, tau2_soc=tau2_soc, tau2_temp=tau2_temp, tau2=tau2,
        slip_ratio_f=rf, slip_f=sf, slip_ratio_r=rr, slip_r=sr, dc_soc=dcs, dc_power_w=dcp,
    )
    return CompiledVehicle(
        vehicle=v, p=p, maps=maps, usable_energy_wh=usable_energy_wh(v.battery), pack_mass_kg=pack_mass,
        nominal_energy_wh=nominal_energy_wh(v.battery),
    )


def static_axle_loads(cv: CompiledVehicle) -> tuple[float, float]:
    m = cv.p[L.MASS_TEST]
    wf = cv.p[L.WF]
    return m * G * wf, m * G * (1 - wf)

