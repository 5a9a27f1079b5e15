"""High-voltage battery: 2RC equivalent circuit with BMS limits and a lumped thermal node.

Sign convention: current and power are positive when discharging.

    V_cell = OCV(SoC) - V1 - V2 - R0 I                               (Kirchhoff, thesis §2.3)
    V_k(t+dt) = V_k e^{-dt/tau_k} + R_k I (1 - e^{-dt/tau_k})         (exact for constant I)
    SoC(t+dt) = SoC - I dt / (3600 C)                                 (coulomb counting)
    C_pack dT/dt = (OCV - V) I N_cells - Q_cool                       (lumped, thesis §2.3)

Given a terminal power request P (pack), the cell current solves
R0 I^2 - (OCV - V1 - V2) I + P/N_cells = 0 (smaller root). BMS limits: current
(pulse while the pulse budget lasts, then continuous), temperature derating, the
usable SoC window, and the voltage window through the circuit.
"""

from __future__ import annotations

import math

from numba import njit

from bevtarget.components.maps import interp1, interp2
from bevtarget.sim.layout import (
    I_CHG_C,
    I_CHG_P,
    I_DIS_C,
    I_DIS_P,
    NP,
    NS,
    SOC_MAX,
    SOC_MIN,
    T_DERATE,
    T_MAXC,
    T_MINC,
    V_MAX,
    V_MIN,
)


@njit(cache=True, fastmath=True)
def cell_state(maps, soc, temp_c, clamp):
    ocv = interp1(maps.ocv_soc, maps.ocv_v, soc, clamp)
    r0 = interp2(maps.r_soc, maps.r_temp, maps.r0, soc, temp_c, clamp)
    r1 = interp2(maps.r_soc, maps.r_temp, maps.r1, soc, temp_c, clamp)
    tau1 = interp2(maps.tau_soc, maps.tau_temp, maps.tau1, soc, temp_c, clamp)
    r2 = interp2(maps.r2_soc, maps.r2_temp, maps.r2, soc, temp_c, clamp)
    tau2 = interp2(maps.tau2_soc, maps.tau2_temp, maps.tau2, soc, temp_c, clamp)
    return ocv, r0, r1, tau1, r2, tau2


@njit(cache=True, fastmath=True)
def current_limits(p, soc, temp_c, pulse_used_s, pulse_s):
    """(max discharge, max charge) cell current [A], both >= 0, before voltage limits."""
    if temp_c >= p[T_MAXC] or temp_c <= p[T_MINC]:
        tf = 0.0
    elif temp_c > p[T_DERATE]:
        tf = (p[T_MAXC] - temp_c) / (p[T_MAXC] - p[T_DERATE])
    else:
        tf = 1.0
    if pulse_used_s < pulse_s:
        i_dis = p[I_DIS_P]
        i_chg = p[I_CHG_P]
    else:
        i_dis = p[I_DIS_C]
        i_chg = p[I_CHG_C]
    i_dis *= tf
    i_chg *= tf
    if soc <= p[SOC_MIN]:
        i_dis = 0.0
    if soc >= p[SOC_MAX]:
        i_chg = 0.0
    return i_dis, i_chg


@njit(cache=True, fastmath=True)
def power_limits(p, ocv, vrc, r0, i_dis, i_chg):
    """Pack terminal power limits (discharge >= 0, charge >= 0) and the cell currents that give them."""
    e = ocv - vrc
    # discharge: voltage floor and maximum-power point
    i_v = (e - p[V_MIN]) / r0
    i_pmax = e / (2.0 * r0)
    i_d = min(i_dis, max(i_v, 0.0), i_pmax)
    p_dis = (e - r0 * i_d) * i_d * p[NS] * p[NP]
    # charge: voltage ceiling
    i_cv = (p[V_MAX] - e) / r0
    i_c = min(i_chg, max(i_cv, 0.0))
    p_chg = (e + r0 * i_c) * i_c * p[NS] * p[NP]
    return p_dis, p_chg, i_d, i_c


@njit(cache=True, fastmath=True)
def solve_current(p, ocv, vrc, r0, power_w):
    """Cell current for a pack terminal power (positive = discharge); flag if beyond the max-power point."""
    e = ocv - vrc
    pc = power_w / (p[NS] * p[NP])
    disc = e * e - 4.0 * r0 * pc
    if disc < 0.0:
        return e / (2.0 * r0), True
    return (e - math.sqrt(disc)) / (2.0 * r0), False


@njit(cache=True, fastmath=True)
def rc_update(v, r, tau, i, dt):
    if r <= 0.0:
        return 0.0
    k = math.exp(-dt / tau)
    return v * k + r * i * (1.0 - k)


@njit(cache=True, fastmath=True)
def pulse_update(used, i_abs, i_cont, pulse_s, dt):
    """Pulse budget: time spent above the continuous current, recovering below it."""
    if i_abs > i_cont:
        used += dt
    else:
        used -= dt * (i_cont - i_abs) / max(i_cont, 1e-9)
    return min(max(used, 0.0), 2.0 * pulse_s)
