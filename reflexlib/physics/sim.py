"""The closed loop of model, reflex controller and energy, one control step at a time.

A control step (docs/controller.md "When each quantity is read"): flags and stimulation from the
recorded history → (noise) → clip → set the controls → ``mj_step`` four times → record the
observation as MuJoCo leaves it → the step's metabolic rate (docs/objective.md).

The whole step is compiled with numba, and so are the loops of :mod:`reflexlib.physics.trial` and
:mod:`reflexlib.modulator.gait` that call it: MuJoCo's C ``mj_step`` is called from compiled code through
its C entry point, on the very ``MjModel``/``MjData`` the Python bindings hold, and every quantity
is read through numpy views of ``MjData``, with indices resolved once. That keeps the
controller's overhead small next to MuJoCo's own stepping (see ``benchmarks/``).

The compiled functions take the simulation as one named tuple of plain arrays and numbers,
:class:`Sim` (:attr:`Walker.sim`): MjData's views, the model's indices by name (:class:`Ids`), the
muscles' constants, the observation history and the controller's state, each a named field
(``sim.qpos``, ``sim.ids.qpos_rootx``, ``sim.phases.touch``, ``sim.delays.long``), in the spirit
of dm_control's ``physics.named.data``. The controller's own state and delays are named tuples of
:mod:`reflexlib.physics.controller` (:class:`~reflexlib.physics.controller.Phases`,
:class:`~reflexlib.physics.controller.Delays`), passed to its ``stimulation`` as they are; the
energy model's are of :mod:`reflexlib.physics.energy` (the sensors' views
:class:`~reflexlib.physics.energy.MuscleSensors`, the muscles' constants
:class:`~reflexlib.physics.energy.MuscleConstants`), passed to its ``metabolic_rate``.
"""
from __future__ import annotations

import glob
import math
import os

import mujoco
import numpy as np
import llvmlite.binding as llvm
from numba import njit, types

from typing import NamedTuple

from . import controller as C
from . import trace as TR
from .energy import MuscleConstants, MuscleSensors, metabolic_rate, muscle_masses
from .model import (FOOT_DIM, HIP, KNEE, LEG_JOINTS, N_FALL, N_SENSOR, SENSOR_FALL, SENSOR_FOOT,
                    SENSOR_FORCE, SENSOR_LENGTH, SENSOR_VELOCITY, BODIES, Body, Ids, build_model,
                    initial_state)
from .muscles import F_MAX, LAMBDA, LEGS, N_MUSCLES
from .params import check_params

__all__ = ["Walker", "Sim", "FALL_REASONS", "CONTROL_DT", "PHYSICS_PER_CONTROL", "N_MUSCLES",
           "mj_step", "control_step", "stopped", "record_vx", "write_trace", "STOP_WINDOW",
           "STOP_SPEED", "FALL_NONE", "FALL_CONTACT", "FALL_PELVIS_LOW", "FALL_UNSTABLE",
           "FALL_STOPPED"]

CONTROL_DT = 0.005          # s, one control step
PHYSICS_PER_CONTROL = 4     # mj_step calls per control step (0.00125 s each)
N_LEGS = len(LEGS)

#: Fall codes of the compiled loops and their names in results (None: walking).
FALL_NONE, FALL_CONTACT, FALL_PELVIS_LOW, FALL_UNSTABLE, FALL_STOPPED = range(5)
FALL_REASONS = {FALL_NONE: None, FALL_CONTACT: "contact", FALL_PELVIS_LOW: "pelvis_low",
                FALL_UNSTABLE: "unstable", FALL_STOPPED: "stopped"}
PELVIS_LOW = -0.9           # rootz threshold of the normal body (docs/objective.md), scaled with the body


def pelvis_low(body: Body) -> float:
    """The ``rootz`` at or below which ``body`` has fallen (docs/objective.md, "One evaluation
    trial"): the normal threshold times the body's scale, or -inf for a body without the test
    (the published short body falls by contact only)."""
    return PELVIS_LOW * body.scale if body.pelvis_fall else -math.inf
#: The stop rule of docs/objective.md: from control step STOP_WINDOW + 1 on, |mean of the previous
#: STOP_WINDOW v_x| below STOP_SPEED (m/s) ends a trial (:func:`stopped`).
STOP_WINDOW, STOP_SPEED = 700, 0.05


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


#: ``mj_step(model address, data address)`` callable from compiled code.
mj_step = _mj_step_c()

# Warnings that mean the simulation went unstable (MuJoCo resets the data and carries on).
_UNSTABLE_WARNINGS = (int(mujoco.mjtWarning.mjWARN_BADQPOS), int(mujoco.mjtWarning.mjWARN_BADQVEL),
                      int(mujoco.mjtWarning.mjWARN_BADQACC))
W0, W1, W2 = _UNSTABLE_WARNINGS


class Sim(NamedTuple):
    """What the compiled loop reads and writes, by name (numba types it as a named tuple).

    Arrays are views or state that the loop updates in place; numbers are constants of the walker.
    """

    model: int                  # MjModel address (for mj_step)
    data: int                   # MjData address
    qpos: np.ndarray            # MjData views
    qvel: np.ndarray
    site_xpos: np.ndarray
    sensordata: np.ndarray
    ctrl: np.ndarray
    warning: np.ndarray         # MjData.warning.number: warning counters
    ids: Ids                    # MjModel indices by name
    muscle_sensors: MuscleSensors  # views of sensordata: actuator force, tendon length, velocity
    muscles: MuscleConstants    # per actuator (both legs): F_max, l0, muscle mass, λ
    hist: np.ndarray            # (max delay + 1, NOBS) ring of observations
    head: np.ndarray            # (1,) the newest row of hist
    phases: C.Phases            # the controller's state: touch, SI, SP, previous SP, SIMBICON's target
    d_last: np.ndarray          # (1,) the last SIMBICON distance d with a foot down
    warnings: np.ndarray        # (1,) unstable-warning count at reset
    u: np.ndarray               # (actuators,) stimulations applied
    rates: np.ndarray           # (actuators,) metabolic rate per muscle (W, without basal)
    delays: C.Delays            # long, medium, short, in control steps (docs/controller.md)
    pelvis_low: float           # rootz at or below which the walker has fallen (m)
    body_mass: float            # M_body of the energy model (kg)
    weight: float               # the model's weight (N), unit of the ground reaction in traces


@njit(cache=True)
def _warnings(warn):
    return warn[W0] + warn[W1] + warn[W2]


@njit(cache=True)
def observe(sim, row):
    """Write the observation of the current MjData into history row ``row``; update touch and d."""
    obs = sim.hist[row]
    sens, qpos, qvel, ids = sim.sensordata, sim.qpos, sim.qvel, sim.ids
    for j in range(N_LEGS):
        o = j * C.LEG
        for i in range(C.NMUS):
            k = j * C.NMUS + i
            obs[o + C.OF + i] = abs(sens[SENSOR_FORCE + k]) / sim.muscles.f_max[k]
            obs[o + C.OL + i] = sens[SENSOR_LENGTH + k]
        obs[o + C.OTH] = qpos[ids.qpos_leg[j, HIP]]
        obs[o + C.ODH] = qvel[ids.dof_leg[j, HIP]]
        obs[o + C.OTK] = C.KNEE_SCALE * qpos[ids.qpos_leg[j, KNEE]] + np.pi
        obs[o + C.ODK] = qvel[ids.dof_leg[j, KNEE]]
        sim.phases.touch[j] = 1 if sens[SENSOR_FOOT + FOOT_DIM * j] > 0.0 else 0
    obs[C.OTT] = qpos[ids.qpos_torso]
    obs[C.ODT] = qvel[ids.dof_torso]
    obs[C.OVX] = qvel[ids.dof_rootx]
    # SIMBICON distance: pelvis site minus the stance ankle (the further forward in double
    # support); with no foot down the last value is kept.
    xpos = sim.site_xpos
    x_hip = xpos[ids.site_hip, 0]
    x_r = xpos[ids.site_ankle[0], 0]
    x_l = xpos[ids.site_ankle[1], 0]
    touch, d_last = sim.phases.touch, sim.d_last
    if touch[0] and touch[1]:
        d_last[0] = x_hip - max(x_r, x_l)
    elif touch[0]:
        d_last[0] = x_hip - x_r
    elif touch[1]:
        d_last[0] = x_hip - x_l
    obs[C.OD] = d_last[0]


@njit(cache=True)
def start(sim, p):
    """After reset and ``mj_forward``: fill the history with the first observation, set the SP
    flags' previous values from the state at reset and SIMBICON's target to ``phi_h_off_SP``."""
    hist = sim.hist
    sim.d_last[0] = 0.0
    observe(sim, 0)
    for r in range(1, hist.shape[0]):
        hist[r, :] = hist[0, :]
    sim.head[0] = 0
    ph = sim.phases
    C.flags(p, hist[0], ph.touch, ph.si, ph.sp_prev)
    ph.theta_tar[0] = p[C.phi_h_off_SP]
    sim.warnings[0] = _warnings(sim.warning)


@njit(cache=True)
def control_step(sim, p, eps, noisy):
    """One control step with parameters ``p``; ``eps`` (N_MUSCLES) multiplies the stimulations by
    (1 + eps) when ``noisy``. Returns (metabolic rate in W, fall code) with the stimulations
    applied left in ``u`` and the per-muscle rates in ``rates``."""
    hist, u, qpos, qvel = sim.hist, sim.u, sim.qpos, sim.qvel
    head = sim.head[0]
    C.stimulation(p, hist, head, sim.phases, sim.delays, u)
    if noisy:
        for i in range(u.shape[0]):
            u[i] *= 1.0 + eps[i]
    C.clip_stimulation(u)
    ctrl = sim.ctrl
    for i in range(u.shape[0]):
        ctrl[i] = u[i]
    for _ in range(PHYSICS_PER_CONTROL):
        mj_step(sim.model, sim.data)
    # MuJoCo resets the data on bad accelerations and only counts a warning: check the counters.
    if _warnings(sim.warning) != sim.warnings[0]:
        return 0.0, FALL_UNSTABLE
    for i in range(qpos.shape[0]):
        if not np.isfinite(qpos[i]) or not np.isfinite(qvel[i]):
            return 0.0, FALL_UNSTABLE
    head = (head + 1) % hist.shape[0]
    sim.head[0] = head
    observe(sim, head)
    rate = energy_rate(sim)
    fall = FALL_NONE
    sens = sim.sensordata
    for i in range(N_FALL):
        if sens[SENSOR_FALL + i] > 0:
            fall = FALL_CONTACT
            break
    if fall == FALL_NONE and qpos[sim.ids.qpos_rootz] <= sim.pelvis_low:
        fall = FALL_PELVIS_LOW
    return rate, fall


@njit(cache=True)
def stopped(j, window_sum, window, speed):
    """The stop rule of docs/objective.md at control step j (0-based), after the step and before its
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
    """Metabolic rate of the step just taken (docs/objective.md), per muscle left in ``rates``."""
    return metabolic_rate(sim.u, sim.muscle_sensors, sim.muscles, sim.body_mass, sim.rates)


@njit(cache=True)
def write_trace(sim, out, time, target, rate):
    """One row of the per-step trace (columns :data:`reflexlib.physics.trace.TRACE_COLUMNS`), after a
    control step."""
    qpos, sens, ids = sim.qpos, sim.sensordata, sim.ids
    out[TR.TIME] = time
    out[TR.TARGET] = target
    out[TR.VX] = sim.qvel[ids.dof_rootx]
    out[TR.X] = qpos[ids.qpos_rootx]
    out[TR.Z] = qpos[ids.qpos_rootz]
    out[TR.TORSO] = qpos[ids.qpos_torso]
    nj = ids.qpos_leg.shape[1]
    for j in range(N_LEGS):
        for k in range(nj):
            out[TR.JOINTS + j * nj + k] = qpos[ids.qpos_leg[j, k]]
    for j in range(N_LEGS):   # the sensor gives the force on the floor: the ground reaction is minus it
        out[TR.GRF + 2 * j] = -sens[SENSOR_FOOT + FOOT_DIM * j + 1] / sim.weight
        out[TR.GRF + 2 * j + 1] = -sens[SENSOR_FOOT + FOOT_DIM * j + 3] / sim.weight
        out[TR.STANCE + j] = sim.phases.touch[j]
    for i in range(N_MUSCLES):
        out[TR.STIMULATION + i] = sim.u[i]
        out[TR.FORCE + i] = abs(sens[SENSOR_FORCE + i]) / sim.muscles.f_max[i]
        out[TR.POWER + i] = sim.rates[i]
    out[TR.POWER_TOTAL] = rate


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
        assert m.nu == N_MUSCLES, "actuators out of step with reflexlib.physics.muscles"
        self.ids = Ids.of(m)
        assert self.ids.qpos_leg.shape == (N_LEGS, len(LEG_JOINTS))
        l0 = np.tile(np.asarray(self.body.l0, float), N_LEGS)
        H = max(delays) + 1

        def ints(n):
            return np.zeros(n, np.int64)

        self.sim = Sim(
            model=m._address, data=d._address, qpos=d.qpos, qvel=d.qvel, site_xpos=d.site_xpos,
            sensordata=d.sensordata, ctrl=d.ctrl, warning=d.warning.number, ids=self.ids,
            muscle_sensors=MuscleSensors(*(d.sensordata[k:k + N_MUSCLES] for k in
                                           (SENSOR_FORCE, SENSOR_LENGTH, SENSOR_VELOCITY))),
            muscles=MuscleConstants(f_max=np.tile(F_MAX, N_LEGS), l0=l0, mass=muscle_masses(l0),
                                    lam=np.tile(LAMBDA, N_LEGS)),
            hist=np.zeros((H, C.NOBS)), head=ints(1),
            phases=C.Phases(touch=ints(N_LEGS), si=ints(N_LEGS), sp=ints(N_LEGS),
                            sp_prev=ints(N_LEGS), theta_tar=np.zeros(1)),
            d_last=np.zeros(1), warnings=ints(1), u=np.zeros(N_MUSCLES),
            rates=np.zeros(N_MUSCLES), delays=C.Delays(*delays), pelvis_low=pelvis_low(self.body),
            body_mass=float(self.body.mass),
            weight=float(m.body_mass.sum()) * float(-m.opt.gravity[2]))
        self._no_eps = np.zeros(N_MUSCLES)

    def reset(self, params) -> None:
        """Initial state (docs/model.md), activations 0, history filled with the first observation."""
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
    def u(self) -> np.ndarray:
        """The stimulations of the last control step (both legs, actuator order)."""
        return self.sim.u

    @property
    def touch(self) -> tuple[bool, ...]:
        """Foot on the ground, per leg (right first)."""
        return tuple(bool(t) for t in self.sim.phases.touch)
