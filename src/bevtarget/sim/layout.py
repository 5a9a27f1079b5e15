"""Index layout of the flat parameter vector, the trace channels and the energy audit.

Numba treats these module-level ints as compile-time constants. Names carry units.
"""

from __future__ import annotations

from bevtarget import units

# ----------------------------------------------------------------- parameter vector
_P = [
    "mass_test_kg", "mass_eq_kg", "cda_m2", "air_density_kg_per_m3", "roll_coef", "cg_height_m", "wheelbase_m",
    "front_weight_fraction", "ambient_temp_c",
    # battery (cell level unless noted)
    "n_series", "n_parallel", "cell_capacity_ah", "cell_v_min", "cell_v_max", "i_dis_cont_a", "i_dis_pulse_a",
    "i_chg_cont_a", "i_chg_pulse_a", "pulse_s", "soc_min", "soc_max", "pack_heat_capacity_j_per_k",
    "pack_r_th_k_per_w", "cell_t_derate_c", "cell_t_max_c", "cell_t_min_c",
    # auxiliaries, thermal, control
    "hv_load_w", "lv_load_w", "dcdc_eff", "pump_w", "bat_setpoint_c", "bat_cool_max_w", "chiller_cop",
    "edu_coolant_c", "split_capability", "front_share", "regen_p_max_w", "regen_fade_mps", "brake_share_front",
    "tc_on", "slip_target", "governor_mps", "driver_kp", "driver_ki",
    # charger
    "ac_p_max_w", "ac_eff", "dc_p_max_w", "dc_eff",
]
_AXLE = [
    "r_wheel_m", "mu", "has_drive", "n_motor", "gear", "eta_tr", "t_drag_nm", "t_max_in_nm", "w_max_rad_s",
    "t_peak_nm", "p_peak_w", "regen_frac", "mot_c_j_per_k", "mot_r_k_per_w", "derate_start_c", "derate_end_c",
    "derate_min", "brake_t_max_nm", "tc_force_ratio", "disconnect",
]
PARAM_NAMES: list[str] = list(_P)
for _ax in ("f", "r"):
    PARAM_NAMES += [f"{n}_{_ax}" for n in _AXLE]
N_PARAMS = len(PARAM_NAMES)
IDX = {n: i for i, n in enumerate(PARAM_NAMES)}
N_AXLE_PARAMS = len(_AXLE)
AXLE_BASE = (len(_P), len(_P) + N_AXLE_PARAMS)

(MASS_TEST, MASS_EQ, CDA, RHO, ROLL, CGH, WB, WF, T_AMB,
 NS, NP, CAP_AH, V_MIN, V_MAX, I_DIS_C, I_DIS_P, I_CHG_C, I_CHG_P, PULSE_S, SOC_MIN, SOC_MAX, PACK_C, PACK_RTH,
 T_DERATE, T_MAXC, T_MINC,
 HV_LOAD, LV_LOAD, DCDC_EFF, PUMP_W, BAT_SET, BAT_COOL_MAX, COP, EDU_T, SPLIT_CAP, FRONT_SHARE, REGEN_PMAX,
 REGEN_FADE, BRAKE_SHARE_F, TC_ON, SLIP_TGT, GOV_V, KP, KI,
 AC_PMAX, AC_EFF, DC_PMAX, DC_EFF) = range(len(_P))
(A_R, A_MU, A_DRIVE, A_NMOT, A_GEAR, A_ETA, A_TDRAG, A_TMAXIN, A_WMAX, A_TPK, A_PPK, A_REGEN, A_MC, A_MR,
 A_DSTART, A_DEND, A_DMIN, A_BRAKE, A_TCR, A_DISC) = range(N_AXLE_PARAMS)
AX_F = len(_P)
AX_R = len(_P) + N_AXLE_PARAMS

# ----------------------------------------------------------------- trace channels
# (name, display label) in record order; the labels are the registry's (bevtarget.units)
CHANNELS = [(n, units.label(n)) for n in (
    "time_s", "speed_mps", "distance_m", "accel_mps2", "speed_ref_mps", "force_demand_n", "wheel_force_front_n",
    "wheel_force_rear_n", "slip_front", "slip_rear", "normal_load_front_n", "normal_load_rear_n",
    "motor_torque_front_nm", "motor_torque_rear_nm", "motor_speed_front_rpm", "motor_speed_rear_rpm",
    "motor_loss_front_w", "motor_loss_rear_w", "inverter_loss_front_w", "inverter_loss_rear_w",
    "transmission_loss_front_w", "transmission_loss_rear_w", "slip_loss_w", "mech_power_front_w",
    "mech_power_rear_w", "battery_current_a", "battery_voltage_v", "soc", "cell_temp_c", "motor_temp_front_c",
    "motor_temp_rear_c", "battery_power_w", "battery_loss_w", "aux_power_w", "dcdc_loss_w", "brake_power_w",
    "discharge_limit_w", "charge_limit_w", "limiter",
)]
N_CH = len(CHANNELS)
CH = {n: i for i, (n, _) in enumerate(CHANNELS)}
(C_T, C_V, C_X, C_A, C_VREF, C_FDEM, C_FXF, C_FXR, C_SF, C_SR, C_FZF, C_FZR, C_TMF, C_TMR, C_WMF, C_WMR,
 C_LMF, C_LMR, C_LIF, C_LIR, C_LTF, C_LTR, C_LSLIP, C_PMF, C_PMR, C_I, C_VB, C_SOC, C_TC, C_TMOTF, C_TMOTR,
 C_PB, C_PBL, C_PAUX, C_DCDC, C_PBRK, C_PDMAX, C_PCMAX, C_LIM) = range(N_CH)

LIMITERS = {0: "none", 1: "traction", 2: "motor torque/power", 3: "battery power", 4: "speed limit", 5: "driver demand"}

# ----------------------------------------------------------------- energy audit [J]
ENERGY_NAMES = [
    "battery_chemical", "battery_terminal", "battery_loss", "inverter_loss", "motor_loss", "transmission_loss",
    "slip_loss", "friction_brake", "aero_drag", "rolling_resistance", "grade", "auxiliaries", "kinetic_change",
    "wheel_positive", "wheel_negative", "inverter_in_positive", "torque_time_front", "torque_time_rear",
    "dcdc_loss", "chiller_electric",
]
(E_CHEM, E_TERM, E_BLOSS, E_INV, E_MOT, E_TR, E_SLIP, E_BRK, E_DRAG, E_ROLL, E_GRADE, E_AUX, E_KE, E_WPOS,
 E_WNEG, E_INVPOS, E_TQF, E_TQR, E_DCDC, E_CHIL) = range(len(ENERGY_NAMES))
N_E = len(ENERGY_NAMES)

# counters
(K_CLAMP, K_VLIM, K_ILIM) = range(3)
N_K = 3
