"""The reflex controller: phases and flags, SIMBICON, and the stance and swing laws (docs/controller.md).

Everything per leg is written once and applied to the right leg, then the left. The functions are
compiled with numba and work on plain arrays:

* an *observation* is a float64 row of length :data:`NOBS` laid out by :data:`LEG_OBSERVATION`
  and :data:`SHARED_OBSERVATION`: for each leg (right block at 0, left at :data:`LEG`) the
  normalised forces F (8), the muscle-tendon lengths l (8), θ_h, θ̇_h, θ_k, θ̇_k; then the shared
  θ_t, θ̇_t, d and v_x;
* the *history* is a ring buffer ``hist`` of shape (H, NOBS) with the newest observation at row
  ``head``; ``X[k]`` of the spec, the value k control steps before the newest, is
  ``hist[(head - k) % H]``;
* ``p`` is the 56-vector of parameters in :data:`reflexlib.physics.params.NAMES` order.

Delays are the setting ``(l, m, s)`` = (4, 2, 1) control steps: long for the ankle muscles
(SOL, GAS, TA) and SIMBICON, medium for the knee (VAS) and the swing-preparation hip terms, short for
the hip muscles and the torso.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from .muscles import LEGS, MUSCLES, N_LEG_MUSCLES
from .params import NAMES

# ---- parameter indices (published order; checked against params.NAMES below) -----------------
(p_SOL, p_TA, p_GAS, p_VAS, p_HAM, p_RF, p_GLU, p_HFL,
 q_SOL, q_TA, q_GAS, q_VAS, q_HAM, q_RF, q_GLU, q_HFL,
 G_SOL, G_TA_stance, G_TA_swing, G_SOL_TA, G_GAS, G_VAS, G_HAM, G_GLU, G_HFL, G_HAMHFL,
 l_off_TA_stance, l_off_TA_swing, l_off_HFL, l_off_HAM,
 phi_k_off, theta_ref, k_phi, k_lean,
 kp_HAM, kp_GLU, kp_HFL, kd_HAM, kd_GLU, kd_HFL,
 delta_S_GLU, delta_S_HFL, delta_S_RF, delta_S_VAS,
 d_DS, d_SP,
 kp_SP_VAS, kp_SP_GLU, kp_SP_HFL, kd_SP_VAS, kd_SP_GLU, kd_SP_HFL,
 phi_k_off_SP, phi_h_off_SP, c_d, c_v) = range(56)
_local = dict(locals())
assert all(_local[n] == i for i, n in enumerate(NAMES)), "controller indices out of spec order"
del _local

# ---- observation layout -----------------------------------------------------------------------
#: Muscle order within a leg (the actuator order of reflexlib.physics.muscles).
HFL, GLU, VAS, SOL, GAS, TA, HAM, RF = (MUSCLES.index(m) for m in ("HFL", "GLU", "VAS", "SOL", "GAS",
                                                                   "TA", "HAM", "RF"))
NMUS = N_LEG_MUSCLES
#: One leg's block of the observation, (entry, number of values) in order: the normalised forces
#: F_m and the muscle-tendon lengths l_m of its muscles, θ_h, θ̇_h, the mapped knee angle θ_k
#: (π = straight) and the knee velocity θ̇_k (raw qvel). The legs' blocks come first (right leg at
#: 0, left at LEG), then the shared entries θ_t, θ̇_t, the SIMBICON distance d and the pelvis v_x.
LEG_OBSERVATION = (("F", NMUS), ("l", NMUS), ("theta_h", 1), ("dtheta_h", 1), ("theta_k", 1),
                   ("dtheta_k", 1))
SHARED_OBSERVATION = (("theta_t", 1), ("dtheta_t", 1), ("d", 1), ("v_x", 1))


def _offsets(entries, start=0):
    out, k = {}, start
    for name, n in entries:
        out[name] = k
        k += n
    return out, k


_leg, LEG = _offsets(LEG_OBSERVATION)                     # LEG: size of one leg's block
OF, OL, OTH, ODH, OTK, ODK = (_leg[n] for n, _ in LEG_OBSERVATION)
_shared, NOBS = _offsets(SHARED_OBSERVATION, len(LEGS) * LEG)
OTT, ODT, OD, OVX = (_shared[n] for n, _ in SHARED_OBSERVATION)
del _leg, _shared

#: Default delays in control steps (long, medium, short): 20, 10 and 5 ms.
DELAYS = (4, 2, 1)


class Delays(NamedTuple):
    """The controller's delays in control steps (docs/controller.md "Time delays"), by name:
    ``long`` for the ankle muscles (SOL, GAS, TA) and SIMBICON's d and v_x, ``medium`` for the knee
    (VAS) and the stance-preparation terms, ``short`` for the hip muscles and the torso."""

    long: int
    medium: int
    short: int


class Phases(NamedTuple):
    """The controller's state from one control step to the next (docs/controller.md "Phases and
    flags"), each an int64 array per leg (right first) updated in place, except ``theta_tar``.

    ``touch``: the foot is on the ground (stance), written by the observation; ``si``, ``sp``:
    the swing-initiation and stance-preparation flags; ``sp_prev``: the SP flags of the previous
    step (an SP onset sets SIMBICON's target); ``theta_tar``: (1,) float, SIMBICON's target hip
    angle θ_h_tar^S.
    """

    touch: np.ndarray
    si: np.ndarray
    sp: np.ndarray
    sp_prev: np.ndarray
    theta_tar: np.ndarray


def delays_of(factor) -> tuple:
    """The delays of a delay factor (a whole number): each of :data:`DELAYS` times it; the one
    place a factor becomes delays (the double-delay preset, a condition's ``delay_factor``)."""
    return tuple(int(factor) * k for k in DELAYS)


def delay_factor(delays) -> float:
    """The delay factor of ``delays``: the mean one over the three, sum(delays) / sum(DELAYS)."""
    return float(np.sum(delays)) / float(np.sum(DELAYS))

KNEE_SCALE = (3.0 * np.pi / 4.0) / 2.36   # θ_k = KNEE_SCALE · q_knee + π  (docs/controller.md)


@njit(cache=True, inline="always")
def _x(hist, head, k, i):
    """X[k] of observation entry i: the value k control steps before the newest."""
    return hist[(head - k) % hist.shape[0], i]


@njit(cache=True, inline="always")
def _pos(x):
    return x if x > 0.0 else 0.0


@njit(cache=True)
def stance_law(p, hist, head, o, si, delays, out):
    """Stance stimulation of one leg (docs/controller.md "Stance law").

    ``o`` is the offset of the leg's block in the observation, ``si`` its swing-initiation flag,
    ``delays`` the controller's (:class:`Delays`), ``out`` the leg's 8 stimulations in muscle order.
    """
    dl, dm, ds = delays
    F_SOL = _x(hist, head, dl, o + OF + SOL)
    F_GAS = _x(hist, head, dl, o + OF + GAS)
    l_TA = _x(hist, head, dl, o + OL + TA)
    F_VAS = _x(hist, head, dm, o + OF + VAS)
    th_k = _x(hist, head, dm, o + OTK)
    th_t = _x(hist, head, ds, OTT)
    dth_t = _x(hist, head, ds, ODT)

    out[SOL] = p[p_SOL] + p[G_SOL] * F_SOL
    out[TA] = p[p_TA] + _pos(p[G_TA_stance] * (l_TA - p[l_off_TA_stance])) - p[G_SOL_TA] * F_SOL
    out[GAS] = p[p_GAS] + p[G_GAS] * F_GAS
    out[VAS] = p[p_VAS] + p[G_VAS] * F_VAS
    if th_k > p[phi_k_off]:
        out[VAS] -= p[k_phi] * (th_k - p[phi_k_off])
    out[HAM] = p[p_HAM] + _pos(p[kp_HAM] * (th_t - p[theta_ref]) + p[kd_HAM] * dth_t)
    out[RF] = p[p_RF]
    out[GLU] = p[p_GLU] + _pos(p[kp_GLU] * (th_t - p[theta_ref]) + p[kd_GLU] * dth_t)
    out[HFL] = p[p_HFL] + _pos(p[kp_HFL] * (p[theta_ref] - th_t) + p[kd_HFL] * dth_t)
    if si:
        out[VAS] -= p[delta_S_VAS]
        out[RF] += p[delta_S_RF]
        out[GLU] -= p[delta_S_GLU]
        out[HFL] += p[delta_S_HFL]


@njit(cache=True)
def swing_law(p, hist, head, o, sp, theta_tar, delays, out):
    """Swing stimulation of one leg (docs/controller.md "Swing law").

    ``o``, ``delays`` and ``out`` as in :func:`stance_law`; ``sp`` is the leg's
    stance-preparation flag and ``theta_tar`` the SIMBICON target hip angle. The two HFL length
    terms are the paper's reflex circuits 1 (G_HFL, l_off_HFL) and 2 (G_HAMHFL, l_off_HAM).
    """
    dl, dm, ds = delays
    l_TA = _x(hist, head, dl, o + OL + TA)
    F_HAM = _x(hist, head, ds, o + OF + HAM)
    F_GLU = _x(hist, head, ds, o + OF + GLU)
    l_HFL = _x(hist, head, ds, o + OL + HFL)
    l_HAM = _x(hist, head, ds, o + OL + HAM)
    th_t = _x(hist, head, ds, OTT)

    out[SOL] = p[q_SOL]
    out[GAS] = p[q_GAS]
    out[VAS] = p[q_VAS]
    out[RF] = p[q_RF]
    out[TA] = p[q_TA] + _pos(p[G_TA_swing] * (l_TA - p[l_off_TA_swing]))
    out[HAM] = p[q_HAM] + p[G_HAM] * F_HAM
    out[GLU] = p[q_GLU] + p[G_GLU] * F_GLU
    out[HFL] = (p[q_HFL] + _pos(p[G_HFL] * (l_HFL - p[l_off_HFL]))
                - _pos(p[G_HAMHFL] * (l_HAM - p[l_off_HAM]))
                + p[k_lean] * (th_t - p[theta_ref]))
    if sp:
        th_k = _x(hist, head, dm, o + OTK)
        dth_k = _x(hist, head, dm, o + ODK)
        th_h = _x(hist, head, dm, o + OTH)
        dth_h = _x(hist, head, dm, o + ODH)
        out[VAS] += _pos(p[kp_SP_VAS] * (p[phi_k_off_SP] - th_k) - p[kd_SP_VAS] * dth_k)
        out[GLU] += _pos(p[kp_SP_GLU] * (th_h - theta_tar) + p[kd_SP_GLU] * dth_h)
        out[HFL] += _pos(p[kp_SP_HFL] * (theta_tar - th_h) - p[kd_SP_HFL] * dth_h)


@njit(cache=True)
def flags(p, obs, touch, si, sp):
    """Swing-initiation and stance-preparation flags from the newest observation.

    SI: a stance leg behind ``d_DS``; evaluated right leg first, only one leg holds it.
    SP: a swing leg ahead of ``d_SP``, each leg on its own. Writes ``si`` and ``sp`` (2 each).
    """
    for j in range(2):
        th_h = obs[j * LEG + OTH]
        si[j] = touch[j] and th_h < p[d_DS] and not (j == 1 and si[0])
        sp[j] = (not touch[j]) and th_h > p[d_SP]


@njit(cache=True)
def simbicon_target(p, hist, head, dl):
    """SIMBICON target hip angle θ_h_tar^S = phi_h_off_SP − c_d·d[l] + c_v·v_x[l]."""
    return p[phi_h_off_SP] - p[c_d] * _x(hist, head, dl, OD) + p[c_v] * _x(hist, head, dl, OVX)


@njit(cache=True)
def stimulation(p, hist, head, phases, delays, u):
    """One control step of both legs: flags, SIMBICON update, and the 16 stimulations
    (docs/controller.md "Phases and flags", "Stance law", "Swing law").

    ``phases`` is the controller's state (:class:`Phases`): the flags are left in its ``si`` and
    ``sp``, its ``sp_prev`` is updated, and its ``theta_tar`` is set anew on an SP onset.
    ``delays`` are the delays in control steps (:class:`Delays`). ``u`` receives right then left
    leg, unclipped. Returns nothing.
    """
    touch, si, sp, sp_prev, theta_tar = phases
    obs = hist[head]
    flags(p, obs, touch, si, sp)
    for j in range(2):
        if sp[j] and not sp_prev[j]:
            theta_tar[0] = simbicon_target(p, hist, head, delays.long)
        sp_prev[j] = sp[j]
    for j in range(2):
        o = j * LEG
        out = u[j * NMUS:(j + 1) * NMUS]
        if touch[j]:
            stance_law(p, hist, head, o, si[j], delays, out)
        else:
            swing_law(p, hist, head, o, sp[j], theta_tar[0], delays, out)


@njit(cache=True)
def clip_stimulation(u):
    """Clip to [0, 1] in place, NaN -> 0 (docs/controller.md "Output")."""
    for i in range(u.shape[0]):
        x = u[i]
        if not (x > 0.0):      # also catches NaN
            u[i] = 0.0
        elif x > 1.0:
            u[i] = 1.0
