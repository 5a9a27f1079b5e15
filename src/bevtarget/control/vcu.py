"""Vehicle control unit (spec §2.11): torque split and regen/friction blending.

Positive demand, by ``control.torque_split`` (docs/MODEL.md §VCU):

* ``fixed``: the front share s at every instant; what an axle cannot deliver is NOT moved
  to the other, so the total is min(F, Ff_max / s, Fr_max / (1 - s)) (s = 0 or 1: one axle);
* ``capability``: in proportion to each axle's capability, the overflow to the other axle;
* ``efficiency``: the split with the least battery power (``sim/kernel.efficiency_split``:
  it needs the loss maps); full throttle: every axle at its limit. Thermal guard: while a
  driven axle's winding is within ``THERMAL_GUARD_K`` of its derating start, the demand is
  shared by the axles' motor torque capability weighted by their thermal headroom
  (:func:`thermal_split`), so the cooler axle takes over before the hot one derates.

An axle given no torque idles de-energized; :func:`compensate_idle` adds its drag to the
other axle's force so the demand is still met.
Negative demand: regen first (each axle's generating envelope x low-speed fade, the regen
power limit, the battery's charge limit plus the auxiliary load it feeds), following the
friction-brake balance with the remainder shifted to the other axle; friction brakes
take the rest.
"""

from __future__ import annotations

from numba import njit

from bevtarget.components.drive import SPEED_FADE, speed_limit_rad_s
from bevtarget.sim.layout import (
    A_DISC,
    A_DRIVE,
    A_DSTART,
    A_ETA,
    A_GEAR,
    A_NMOT,
    A_R,
    A_TPK,
    AX_F,
    AX_R,
    BRAKE_SHARE_F,
    FRONT_SHARE,
    REGEN_FADE,
    REGEN_PMAX,
    SPLIT_CAP,
    SPLIT_EFF,
)


@njit(cache=True, fastmath=True, _nrt=False, error_model="numpy")
def _share_out(total, share, cap_a, cap_b):
    a = min(total * share, cap_a)
    b = min(total * (1.0 - share), cap_b)
    rest = total - a - b
    if rest > 0:
        add = min(rest, cap_a - a)
        a += add
        rest -= add
        b += min(rest, cap_b - b)
    return a, b


@njit(cache=True, fastmath=True, _nrt=False, error_model="numpy")
def fixed_split(total, share, cap_a, cap_b):
    """Fixed share, nothing moved between the axles: (a, b) = (s F, (1 - s) F) with
    F = min(total, cap_a / s, cap_b / (1 - s)); s = 0 or 1 drives one axle only."""
    if share <= 0.0:
        return 0.0, min(total, cap_b)
    if share >= 1.0:
        return min(total, cap_a), 0.0
    f = min(total, cap_a / share, cap_b / (1.0 - share))
    return share * f, (1.0 - share) * f


@njit(cache=True, fastmath=True, _nrt=False, error_model="numpy")
def fixed_share(p, v):
    """The ``fixed`` front share at vehicle speed v [m/s]: an axle at its speed limit (its motor in the
    last ``SPEED_FADE`` below the limit, or above) cannot drive at all and is left out of the share,
    the other axle drives alone (the thesis, §3: "above it only the front drives")."""
    s = p[FRONT_SHARE]
    if 0.0 < s < 1.0:
        if v / p[AX_F + A_R] * p[AX_F + A_GEAR] >= (1.0 - SPEED_FADE) * speed_limit_rad_s(p, AX_F):
            return 0.0
        if v / p[AX_R + A_R] * p[AX_R + A_GEAR] >= (1.0 - SPEED_FADE) * speed_limit_rad_s(p, AX_R):
            return 1.0
    return s


@njit(cache=True, fastmath=True, _nrt=False, error_model="numpy")
def split_drive(p, f_dem, ff_max, fr_max, v):
    """Wheel forces (front, rear) [N] for a positive demand at speed v, ``fixed`` or ``capability``
    split (``efficiency`` is settled in the kernel; here it falls back on ``capability``).

    With a disconnect unit on one axle, the other axle takes the whole demand while it can.
    """
    if p[AX_F + A_DISC] > 0.5 and f_dem <= fr_max:
        return 0.0, f_dem
    if p[AX_R + A_DISC] > 0.5 and f_dem <= ff_max:
        return f_dem, 0.0
    if p[SPLIT_CAP] > 0.5 or p[SPLIT_EFF] > 0.5:
        tot = ff_max + fr_max
        share = ff_max / tot if tot > 0 else 0.0
        return _share_out(f_dem, share, ff_max, fr_max)
    return fixed_split(f_dem, fixed_share(p, v), ff_max, fr_max)


@njit(cache=True, fastmath=True, _nrt=False, error_model="numpy")
def compensate_idle(ff, fr, fif, fir, ff_max, fr_max):
    """Forces with the drag of an idle axle: an axle given zero force carries its idle drag
    (fif, fir <= 0, zero for an open disconnect unit) and a driving other axle adds as much,
    within its limit."""
    if ff == 0.0 and fif < 0.0:
        ff = fif
        if fr > 0.0:
            fr = min(fr - fif, max(fr_max, fr))
    if fr == 0.0 and fir < 0.0:
        fr = fir
        if ff > 0.0:
            ff = min(ff - fir, max(ff_max, ff))
    return ff, fr


@njit(cache=True, fastmath=True, _nrt=False, error_model="numpy")
def blend_brakes(p, need, v, regen_cap_f, regen_cap_r, p_charge_max, p_aux):
    """(regen force front, regen force rear, friction force) [N], all >= 0, for a braking need [N]."""
    fade = 1.0
    if v < p[REGEN_FADE]:
        fade = v / max(p[REGEN_FADE], 1e-9)
    cf = regen_cap_f * fade
    cr = regen_cap_r * fade
    reg_max = cf + cr
    if v > 1e-3:
        reg_max = min(reg_max, p[REGEN_PMAX] / v, (p_charge_max + p_aux) / v)
    reg = min(need, max(reg_max, 0.0))
    share = p[BRAKE_SHARE_F]
    if p[AX_F + A_DISC] > 0.5 and reg <= cr:
        share = 0.0  # the rear alone regenerates while it can; the front stays open
    elif p[AX_R + A_DISC] > 0.5 and reg <= cf:
        share = 1.0
    rf, rr = _share_out(reg, share, cf, cr)
    return rf, rr, need - rf - rr


# ---- thermal guard of the efficiency split (issue 11) --------------------------------------------
# Within this many kelvin below an axle's derating start the VCU stops loading one axle for efficiency.
# Engineering estimate: a warning band ahead of the hard limit, two thirds of the 30 K derating ramp of
# the schema's default motor (150 -> 180 °C), so the redistribution is complete before any torque is
# lost; not fitted to a figure. Cycles do not reach it (windings stay below ~100 °C).
THERMAL_GUARD_K = 20.0


@njit(cache=True, fastmath=True, _nrt=False, error_model="numpy")
def thermally_guarded(p, t_mot_f, t_mot_r):
    """True when a driven axle's winding [°C] is within ``THERMAL_GUARD_K`` of its derating start."""
    hot_f = p[AX_F + A_DRIVE] > 0.5 and t_mot_f >= p[AX_F + A_DSTART] - THERMAL_GUARD_K
    hot_r = p[AX_R + A_DRIVE] > 0.5 and t_mot_r >= p[AX_R + A_DSTART] - THERMAL_GUARD_K
    return hot_f or hot_r


@njit(cache=True, fastmath=True, _nrt=False, error_model="numpy")
def thermal_split(p, f_dem, ff_max, fr_max, t_mot_f, t_mot_r):
    """(front, rear) wheel forces [N] of the thermal guard: the demand shared in proportion to each
    axle's motor torque capability at the wheel (n T_peak G eta / r: equal shares of their peak torque
    per motor, so equal copper-loss fractions) times its thermal headroom (derating start minus winding
    temperature, >= 0), the overflow to the other axle within its limit (as ``capability``)."""
    cf = p[AX_F + A_NMOT] * p[AX_F + A_TPK] * p[AX_F + A_GEAR] * p[AX_F + A_ETA] / p[AX_F + A_R]
    cr = p[AX_R + A_NMOT] * p[AX_R + A_TPK] * p[AX_R + A_GEAR] * p[AX_R + A_ETA] / p[AX_R + A_R]
    wf = cf * max(p[AX_F + A_DSTART] - t_mot_f, 0.0)
    wr = cr * max(p[AX_R + A_DSTART] - t_mot_r, 0.0)
    if wf + wr <= 0.0:  # both at or past their derating start: by capability alone
        wf = cf
        wr = cr
    return _share_out(f_dem, wf / (wf + wr), ff_max, fr_max)
