"""The closed loop of model, reflex controller and energy, one control step at a time.

A control step (controller.md "When each quantity is read"): flags and stimulation from the
recorded history → (noise) → clip → set the controls → ``mj_step`` four times → record the
observation as MuJoCo leaves it → the step's metabolic rate (objective.md).

The whole step is compiled with numba, and so are the loops of :mod:`reflexlib.trial` and
:mod:`reflexlib.gait` that call it: MuJoCo's C ``mj_step`` is called from compiled code through
its C entry point, on the very ``MjModel``/``MjData`` the Python bindings hold, and every quantity
is read through numpy views of ``MjData``, with indices resolved once. That keeps the
controller's overhead small next to MuJoCo's own stepping (see ``benchmarks/``).

The compiled functions take the simulation as one tuple of plain arrays, :attr:`Walker.sim`.
"""
from __future__ import annotations

import glob
import os

import mujoco
import numpy as np
import llvmlite.binding as llvm
from numba import njit, types

from . import controller as C
from .energy import LAMBDA, metabolic_rate, muscle_masses
from .model import (F_MAX, N_SENSOR, SENSOR_FALL, SENSOR_FOOT, SENSOR_FORCE, SENSOR_LENGTH,
                    SENSOR_VELOCITY, BODIES, Body, Ids, build_model, initial_state)
from .params import check_params

__all__ = ["Walker", "FALL_REASONS", "CONTROL_DT", "PHYSICS_PER_CONTROL"]

CONTROL_DT = 0.005          # s, one control step
PHYSICS_PER_CONTROL = 4     # mj_step calls per control step (0.00125 s each)

#: Fall codes returned by :func:`control_step` and their names in results.
FALL_REASONS = {0: None, 1: "contact", 2: "pelvis_low", 3: "unstable"}
PELVIS_LOW = -0.9           # rootz threshold of the normal body (objective.md), scaled with the body


def _mj_step_c():
    """MuJoCo's C ``mj_step(const mjModel*, mjData*)`` for compiled code, from the library the
    bindings loaded. Bound by symbol name (not by address), so numba can cache what calls it."""
    here = os.path.dirname(mujoco.__file__)
    libs = sorted(glob.glob(os.path.join(here, "libmujoco.so*")) + glob.glob(os.path.join(here, "libmujoco*.dylib"))
                  + glob.glob(os.path.join(here, "mujoco*.dll")))
    if not libs:
        raise ImportError(f"cannot find MuJoCo's shared library next to {mujoco.__file__}")
    llvm.load_library_permanently(libs[0])
    # The two pointers are passed as 64-bit integers (MjModel._address, MjData._address).
    return types.ExternalFunction("mj_step", types.void(types.uint64, types.uint64))


_mj_step = _mj_step_c()

# ---- layout of the integer index array ``ids`` ------------------------------------------------
ID_HIP_Q, ID_HIP_V, ID_KNEE_Q, ID_KNEE_V, ID_ANKLE_Q = 0, 2, 4, 6, 8   # two entries each (r, l)
ID_TORSO_Q, ID_TORSO_V, ID_ROOTX_Q, ID_ROOTZ_Q, ID_ROOTX_V, ID_SITE_HIP = 10, 11, 12, 13, 14, 15
ID_SITE_ANKLE, ID_TOE_Q = 16, 18                                       # two entries each (r, l)
N_IDS = 20
# ---- layout of the integer state ``ist`` ------------------------------------------------------
S_HEAD, S_TOUCH, S_SP_PREV, S_SI, S_SP, S_WARN = 0, 1, 3, 5, 7, 9     # TOUCH..SP: two entries
N_IST = 10
# ---- layout of the float state ``fst`` --------------------------------------------------------
F_THETA_TAR, F_D_LAST, F_PELVIS_LOW, F_BODY_MASS, F_WEIGHT = 0, 1, 2, 3, 4
N_FST = 5
# Warnings that mean the simulation went unstable (MuJoCo resets the data and carries on).
_UNSTABLE_WARNINGS = (int(mujoco.mjtWarning.mjWARN_BADQPOS), int(mujoco.mjtWarning.mjWARN_BADQVEL),
                      int(mujoco.mjtWarning.mjWARN_BADQACC))
W0, W1, W2 = _UNSTABLE_WARNINGS


@njit(cache=True)
def _warnings(warn):
    return warn[W0] + warn[W1] + warn[W2]


@njit(cache=True)
def observe(sim, row):
    """Write the observation of the current MjData into history row ``row``; update touch and d."""
    (mptr, dptr, qpos, qvel, xpos, sens, ctrl, warn, ids, mus, hist, ist, fst, u, rates, delays) = sim
    obs = hist[row]
    fmax = mus[0]
    for j in range(2):
        o = j * C.LEG
        for i in range(C.NMUS):
            k = j * C.NMUS + i
            obs[o + C.OF + i] = abs(sens[SENSOR_FORCE + k]) / fmax[k]
            obs[o + C.OL + i] = sens[SENSOR_LENGTH + k]
        obs[o + C.OTH] = qpos[ids[ID_HIP_Q + j]]
        obs[o + C.ODH] = qvel[ids[ID_HIP_V + j]]
        obs[o + C.OTK] = C.KNEE_SCALE * qpos[ids[ID_KNEE_Q + j]] + np.pi
        obs[o + C.ODK] = qvel[ids[ID_KNEE_V + j]]
        ist[S_TOUCH + j] = 1 if sens[SENSOR_FOOT + 4 * j] > 0.0 else 0
    obs[C.OTT] = qpos[ids[ID_TORSO_Q]]
    obs[C.ODT] = qvel[ids[ID_TORSO_V]]
    obs[C.OVX] = qvel[ids[ID_ROOTX_V]]
    # SIMBICON distance: pelvis site minus the stance ankle (the further forward in double
    # support); with no foot down the last value is kept.
    x_hip = xpos[ids[ID_SITE_HIP], 0]
    x_r = xpos[ids[ID_SITE_ANKLE], 0]
    x_l = xpos[ids[ID_SITE_ANKLE + 1], 0]
    if ist[S_TOUCH] and ist[S_TOUCH + 1]:
        fst[F_D_LAST] = x_hip - max(x_r, x_l)
    elif ist[S_TOUCH]:
        fst[F_D_LAST] = x_hip - x_r
    elif ist[S_TOUCH + 1]:
        fst[F_D_LAST] = x_hip - x_l
    obs[C.OD] = fst[F_D_LAST]


@njit(cache=True)
def start(sim, p):
    """After reset and ``mj_forward``: fill the history with the first observation, set the SP
    flags' previous values from the state at reset and SIMBICON's target to ``phi_h_off_SP``."""
    (mptr, dptr, qpos, qvel, xpos, sens, ctrl, warn, ids, mus, hist, ist, fst, u, rates, delays) = sim
    fst[F_D_LAST] = 0.0
    observe(sim, 0)
    for r in range(1, hist.shape[0]):
        hist[r, :] = hist[0, :]
    ist[S_HEAD] = 0
    touch = ist[S_TOUCH:S_TOUCH + 2]
    C.flags(p, hist[0], touch, ist[S_SI:S_SI + 2], ist[S_SP_PREV:S_SP_PREV + 2])
    fst[F_THETA_TAR] = p[C.phi_h_off_SP]
    ist[S_WARN] = _warnings(warn)


@njit(cache=True)
def control_step(sim, p, eps, noisy):
    """One control step with parameters ``p``; ``eps`` (16) multiplies the stimulations by
    (1 + eps) when ``noisy``. Returns (metabolic rate in W, fall code) with the stimulations
    applied left in ``u`` and the per-muscle rates in ``rates``."""
    (mptr, dptr, qpos, qvel, xpos, sens, ctrl, warn, ids, mus, hist, ist, fst, u, rates, delays) = sim
    head = ist[S_HEAD]
    theta_tar = fst[F_THETA_TAR:F_THETA_TAR + 1]
    C.stimulation(p, hist, head, ist[S_TOUCH:S_TOUCH + 2], ist[S_SI:S_SI + 2], ist[S_SP:S_SP + 2],
                  ist[S_SP_PREV:S_SP_PREV + 2], theta_tar, delays[0], delays[1], delays[2], u)
    if noisy:
        for i in range(u.shape[0]):
            u[i] *= 1.0 + eps[i]
    C.clip_stimulation(u)
    for i in range(u.shape[0]):
        ctrl[i] = u[i]
    for _ in range(PHYSICS_PER_CONTROL):
        _mj_step(mptr, dptr)
    # MuJoCo resets the data on bad accelerations and only counts a warning: check the counters.
    if _warnings(warn) != ist[S_WARN]:
        return 0.0, 3
    for i in range(qpos.shape[0]):
        if not np.isfinite(qpos[i]) or not np.isfinite(qvel[i]):
            return 0.0, 3
    head = (head + 1) % hist.shape[0]
    ist[S_HEAD] = head
    observe(sim, head)
    rate = energy_rate(sim)
    fall = 0
    if sens[SENSOR_FALL] > 0 or sens[SENSOR_FALL + 1] > 0 or sens[SENSOR_FALL + 2] > 0:
        fall = 1
    elif qpos[ids[ID_ROOTZ_Q]] <= fst[F_PELVIS_LOW]:
        fall = 2
    return rate, fall


@njit(cache=True)
def stopped(j, window_sum, window, speed):
    """The stop rule of objective.md at control step j (0-based), after the step and before its
    v_x is recorded: j ≥ window + 1 and |mean of the previous ``window`` v_x| < ``speed`` (the
    published code: ``num > 700 and abs(mean(vel[-700:])) < 0.05``). ``window_sum`` is the sum
    of the ring :func:`record_vx` keeps."""
    return j > window and abs(window_sum / window) < speed


@njit(cache=True)
def record_vx(ring, window_sum, j, vx):
    """Record step j's v_x in the ring of the last ``len(ring)`` values; returns the new sum."""
    k = j % ring.shape[0]
    if j >= ring.shape[0]:
        window_sum -= ring[k]
    ring[k] = vx
    return window_sum + vx


@njit(cache=True)
def energy_rate(sim):
    """Metabolic rate of the step just taken (objective.md), per muscle left in ``rates``."""
    (mptr, dptr, qpos, qvel, xpos, sens, ctrl, warn, ids, mus, hist, ist, fst, u, rates, delays) = sim
    return metabolic_rate(u, sens[SENSOR_FORCE:SENSOR_FORCE + 16], sens[SENSOR_LENGTH:SENSOR_LENGTH + 16],
                          sens[SENSOR_VELOCITY:SENSOR_VELOCITY + 16], mus[0], mus[1], mus[2], mus[3],
                          fst[F_BODY_MASS], rates)


# ---- per-step traces ----------------------------------------------------------------------------
#: Trace columns that together are the full qpos, in qpos order (for rendering a trace).
QPOS_COLUMNS = ("x", "z", "torso", "hip_r", "knee_r", "ankle_r", "toe_r", "hip_l", "knee_l",
                "ankle_l", "toe_l")


def _trace_columns():
    from .model import MUSCLES
    legs = ("r", "l")
    return tuple(
        ["time", "target", "vx", "x", "z", "torso"]
        + [f"{j}_{s}" for s in legs for j in ("hip", "knee", "ankle", "toe")]
        + [f"grf_{a}_{s}" for s in legs for a in ("x", "z")]   # ground reaction, body weights
        + [f"stance_{s}" for s in legs]
        + [f"u_{m}_{s}" for s in legs for m in MUSCLES]
        + [f"F_{m}_{s}" for s in legs for m in MUSCLES]
        + [f"power_{m}_{s}" for s in legs for m in MUSCLES]
        + ["power_total"])


TRACE_COLUMNS = _trace_columns()
N_TRACE = len(TRACE_COLUMNS)


@njit(cache=True)
def write_trace(sim, out, time, target, rate):
    """One row of the per-step trace (columns :data:`TRACE_COLUMNS`), after a control step."""
    (mptr, dptr, qpos, qvel, xpos, sens, ctrl, warn, ids, mus, hist, ist, fst, u, rates, delays) = sim
    out[0] = time
    out[1] = target
    out[2] = qvel[ids[ID_ROOTX_V]]
    out[3] = qpos[ids[ID_ROOTX_Q]]
    out[4] = qpos[ids[ID_ROOTZ_Q]]
    out[5] = qpos[ids[ID_TORSO_Q]]
    k = 6
    for j in range(2):
        out[k] = qpos[ids[ID_HIP_Q + j]]
        out[k + 1] = qpos[ids[ID_KNEE_Q + j]]
        out[k + 2] = qpos[ids[ID_ANKLE_Q + j]]
        out[k + 3] = qpos[ids[ID_TOE_Q + j]]
        k += 4
    for j in range(2):   # the sensor gives the force on the floor: the ground reaction is minus it
        out[k] = -sens[SENSOR_FOOT + 4 * j + 1] / fst[F_WEIGHT]
        out[k + 1] = -sens[SENSOR_FOOT + 4 * j + 3] / fst[F_WEIGHT]
        k += 2
    out[k] = ist[S_TOUCH]
    out[k + 1] = ist[S_TOUCH + 1]
    k += 2
    for i in range(16):
        out[k + i] = u[i]
        out[k + 16 + i] = abs(sens[SENSOR_FORCE + i]) / mus[0][i]
        out[k + 32 + i] = rates[i]
    out[k + 48] = rate


class Walker:
    """A model, its data and the controller's state: the thing a trial or a gait runs.

    ``Walker(body="normal", delays=(4, 2, 1))``. :meth:`reset` puts it at the initial state with
    a parameter vector; the compiled loops then take :attr:`sim`. :meth:`step` runs one control
    step from Python (for the viewer and for tests).
    """

    def __init__(self, body: Body | str = "normal", delays=C.DELAYS):
        self.body = BODIES[body] if isinstance(body, str) else body
        delays = tuple(int(k) for k in delays)
        if len(delays) != 3 or min(delays) < 0:
            raise ValueError(f"delays must be three non-negative step counts (long, medium, short), got {delays}")
        self.delays = delays
        self.model = build_model(self.body)
        self.data = mujoco.MjData(self.model)
        m, d = self.model, self.data
        assert m.nsensordata == N_SENSOR, "sensor layout out of step with model.mjcf"
        i = Ids.of(m)
        ids = np.zeros(N_IDS, np.int64)
        ids[ID_HIP_Q:ID_HIP_Q + 2] = i.qpos_leg[:, 0]
        ids[ID_HIP_V:ID_HIP_V + 2] = i.dof_leg[:, 0]
        ids[ID_KNEE_Q:ID_KNEE_Q + 2] = i.qpos_leg[:, 1]
        ids[ID_KNEE_V:ID_KNEE_V + 2] = i.dof_leg[:, 1]
        ids[ID_ANKLE_Q:ID_ANKLE_Q + 2] = i.qpos_leg[:, 2]
        ids[ID_TOE_Q:ID_TOE_Q + 2] = i.qpos_leg[:, 3]
        ids[ID_TORSO_Q], ids[ID_TORSO_V] = i.qpos_torso, i.dof_torso
        ids[ID_ROOTX_Q], ids[ID_ROOTZ_Q], ids[ID_ROOTX_V] = i.qpos_rootx, i.qpos_rootz, i.dof_rootx
        ids[ID_SITE_HIP] = i.site_hip
        ids[ID_SITE_ANKLE:ID_SITE_ANKLE + 2] = i.site_ankle
        self.ids = i
        l0 = np.tile(np.asarray(self.body.l0, float), 2)
        self.muscle = np.stack([np.tile(F_MAX, 2), l0, muscle_masses(l0), np.tile(LAMBDA, 2)])
        self.hist = np.zeros((max(delays) + 1, C.NOBS))
        self.ist = np.zeros(N_IST, np.int64)
        self.fst = np.zeros(N_FST)
        self.fst[F_PELVIS_LOW] = PELVIS_LOW * self.body.scale
        self.fst[F_BODY_MASS] = self.body.mass
        self.fst[F_WEIGHT] = float(m.body_mass.sum()) * float(-m.opt.gravity[2])
        self.u = np.zeros(16)
        self.rates = np.zeros(16)
        self.sim = (m._address, d._address, d.qpos, d.qvel, d.site_xpos, d.sensordata, d.ctrl,
                    d.warning.number, ids, self.muscle, self.hist, self.ist, self.fst, self.u,
                    self.rates, np.array(delays, np.int64))
        self._no_eps = np.zeros(16)

    def reset(self, params) -> None:
        """Initial state (model.md), activations 0, history filled with the first observation."""
        p = check_params(params)
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        d.qpos[:], d.qvel[:] = initial_state()
        mujoco.mj_forward(m, d)
        start(self.sim, p)

    def step(self, params, eps=None) -> tuple[float, str | None]:
        """One control step from Python: (metabolic rate in W, fall reason or None)."""
        p = check_params(params)
        e = self._no_eps if eps is None else np.asarray(eps, float)
        rate, fall = control_step(self.sim, p, e, eps is not None)
        return rate, FALL_REASONS[fall]

    @property
    def x(self) -> float:
        return float(self.data.qpos[self.ids.qpos_rootx])

    @property
    def touch(self) -> tuple[bool, bool]:
        return bool(self.ist[S_TOUCH]), bool(self.ist[S_TOUCH + 1])
