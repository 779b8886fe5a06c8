"""One evaluation trial of a parameter set at a target speed (docs/objective.md "One evaluation trial").

``evaluate(params, v_tar, setup=Setup.normal(), noise_seed=None) -> TrialResult``: reset, up to T
control steps with fixed parameters, the per-step cost c_t and the end term, the fall and stop
rules. With ``noise_seed`` the optimisation noise is on: from control step j = 1001 (0-based; the
published code tests ``j > 1000``) each stimulation is multiplied by (1 + ε), ε ~ N(0, σ²), drawn
from ``numpy.random.default_rng(seed)`` (docs/controller.md "Output"). The stop rule is docs/objective.md's:
at control step j ≥ 701, after the step and before its v_x is recorded, |mean of the previous 700
v_x| < 0.05 m/s ends the trial (the step's energy and cost count; :func:`reflexlib.physics.sim.stopped`).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace
from functools import lru_cache
from typing import NamedTuple

import numpy as np
from numba import njit

from . import params as P
from .controller import DELAYS, delays_of
from .energy import cost_of_transport
from .model import BODIES, Body
from .paramfile import read_start
from .sim import (CONTROL_DT, FALL_NONE, FALL_REASONS, FALL_STOPPED, FALL_UNSTABLE, N_MUSCLES,
                  STOP_SPEED, STOP_WINDOW, Walker, control_step, record_vx, stopped)

__all__ = ["Setup", "TrialResult", "evaluate", "walker_for", "SETUPS", "PRESETS", "START_VECTORS",
           "REFERENCE_VECTORS", "STARTS", "PaperStart", "TrialTerms", "Noise", "run_trial"]


@dataclass(frozen=True)
class Setup:
    """Everything about a trial that is not the parameters or the target speed.

    Defaults are the paper's: normal body, delays (4, 2, 1) control steps, cost weights
    α_c = 5000, α_v = 5, α_t = 1, T = 5000 control steps, optimisation noise σ = 0.1 from control
    step ``noise_start`` = 1001 on (0-based, the first noisy step).
    ``start`` names the parameter vector used as start mean and reference gait ("normal",
    "short_body" or "double_delay", docs/controller.md), or is the path of a parameter CSV
    (``parameter,value`` rows, e.g. a start found by :mod:`reflexlib.search.start`): that vector is then
    both the start mean and the reference gait (docs/protocol.md §3). The file is read when the vector
    is first needed, so a Setup can name a start that a workflow rule has still to write.
    """

    name: str = "normal"
    body: str | Body = "normal"     # a name in reflexlib.physics.model.BODIES or a Body
    delays: tuple = DELAYS
    alpha_c: float = 5000.0
    alpha_v: float = 5.0
    alpha_t: float = 1.0
    T: int = 5000
    noise: float = 0.1
    noise_start: int = 1001
    start: str = "normal"
    #: Cost terms (docs/objective.md): fall penalty while t < fall_window, end term around cot_offset,
    #: cap, and the stop rule (from step stop_window + 1 on, |mean of the previous stop_window v_x|
    #: below stop_speed).
    fall_penalty: float = 5000.0
    fall_window: int = 702
    cot_offset: float = 0.3
    cost_cap: float = 10000.0
    stop_window: int = STOP_WINDOW
    stop_speed: float = STOP_SPEED

    def __post_init__(self):
        if not isinstance(self.body, Body) and self.body not in BODIES:
            raise ValueError(f"unknown body {self.body!r}; known: {sorted(BODIES)} or a reflexlib.physics.model.Body")
        if not isinstance(self.start, str) or (self.start not in START_VECTORS
                                               and not self.start.endswith(".csv")):
            raise ValueError(f"unknown start vector {self.start!r}; known: {sorted(START_VECTORS)} "
                             "or the path of a parameter CSV file (parameter,value)")
        d = tuple(int(k) for k in self.delays)
        if len(d) != 3 or min(d) < 0:
            raise ValueError(f"delays must be three non-negative step counts, got {self.delays}")
        object.__setattr__(self, "delays", d)
        for k in ("alpha_c", "alpha_v", "alpha_t", "noise"):
            v = getattr(self, k)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"Setup.{k} must be a finite number >= 0, got {v}")
        if self.T < 1:
            raise ValueError(f"Setup.T must be >= 1 control step, got {self.T}")

    @classmethod
    def named(cls, preset: str, /, **kw) -> "Setup":
        """The preset ``preset`` of :data:`PRESETS`: its fields, then ``kw`` (the name is the
        preset's unless ``kw`` gives one)."""
        if preset not in PRESETS:
            raise ValueError(f"unknown setup {preset!r}; known: {sorted(PRESETS)}")
        return cls(**{"name": preset, **PRESETS[preset], **kw})

    @property
    def start_file(self) -> str | None:
        """The parameter CSV ``start`` names, or None for a named start vector."""
        return None if self.start in START_VECTORS else self.start

    @property
    def start_mean(self) -> np.ndarray:
        """The start mean of the searches (for a named start; a start file is also the
        reference gait)."""
        if self.start_file is None:
            return START_VECTORS[self.start]
        if "_start_vector" not in self.__dict__:      # read once per Setup, read-only
            object.__setattr__(self, "_start_vector", read_start(self.start_file))
        return self.__dict__["_start_vector"]

    @property
    def reference_gait(self) -> np.ndarray:
        """The reference gait of the generated gaits (docs/protocol.md §3): the named start's
        published reference vector, or the start file's vector."""
        return REFERENCE_VECTORS[self.start] if self.start_file is None else self.start_mean

    def replace(self, **kw) -> "Setup":
        return replace(self, **kw)

    def to_dict(self) -> dict:
        d = asdict(self)
        d["delays"] = list(self.delays)
        if isinstance(self.body, Body):
            d["body"] = {**asdict(self.body), "l0": list(self.body.l0)}
        return d


@dataclass(frozen=True, eq=False)
class PaperStart:
    """One of the paper's start gaits (docs/controller.md): the body (a name in
    :data:`reflexlib.physics.model.BODIES`) and the delay factor it walks under, the start mean of
    the searches and the reference gait of the generated gaits."""

    body: str
    delay_factor: int
    start_mean: np.ndarray
    reference_gait: np.ndarray

    @property
    def delays(self) -> tuple:
        return delays_of(self.delay_factor)


#: The one registry of the paper's start gaits, by name. The start vectors, the reference
#: gaits, the presets' starts, the config's ``start: auto`` (reflexlib.study.PAPER_STARTS) and
#: the start search's known starts (reflexlib.search.start.known_starts) are read from it.
STARTS = {
    "normal": PaperStart("normal", 1, P.START_MEAN, P.REFERENCE_GAIT),
    "short_body": PaperStart("short", 1, P.SHORT_BODY_GAIT, P.SHORT_BODY_GAIT),
    "double_delay": PaperStart("normal", 2, P.DOUBLE_DELAY_GAIT, P.DOUBLE_DELAY_GAIT),
}
#: The start vectors by name: the start mean of the searches ...
START_VECTORS = {name: s.start_mean for name, s in STARTS.items()}
#: ... and the reference gait of the generated gaits under the same name.
REFERENCE_VECTORS = {name: s.reference_gait for name, s in STARTS.items()}

#: The one registry of the paper's conditions (docs/protocol.md §4, Fig 18): each preset is the Setup
#: fields that differ from the defaults. ``Setup.named(name)`` and ``Setup.<name>()`` build them,
#: the config's conditions name one as ``setup:`` (:func:`reflexlib.study.condition`) and the
#: CLI's ``--setup`` offers them; a new condition is one entry here.
PRESETS = {
    "normal": {},
    "short_body": {"body": "short", "start": "short_body"},
    "double_delay": {"delays": STARTS["double_delay"].delays, "start": "double_delay"},
    "other_cost": {"alpha_c": 2500.0, "alpha_v": 5.0, "alpha_t": 0.0},
}
SETUPS = tuple(PRESETS)


def _preset_constructor(name: str):
    def make(cls, **kw) -> Setup:
        return cls.named(name, **kw)
    make.__name__ = make.__qualname__ = name
    make.__doc__ = f"The {name!r} preset of :data:`PRESETS` ({PRESETS[name] or 'the defaults'}), then ``kw``."
    return classmethod(make)


for _name in PRESETS:           # Setup.normal(), Setup.short_body(), ...
    setattr(Setup, _name, _preset_constructor(_name))
del _name


@dataclass(frozen=True)
class TrialResult:
    """Outcome of one trial. ``speed`` is the mean v_x over the trial, ``cot`` uses the energy from
    t = 0 and x at the end, ``cost`` is f. ``fell_reason`` is None, "contact", "pelvis_low",
    "unstable" or "stopped"."""

    walked: bool
    steps: int
    distance: float
    speed: float
    cot: float
    cost: float
    fell_reason: str | None
    energy: float = field(default=0.0, repr=False)


@lru_cache(maxsize=8)
def walker_for(body: str | Body, delays: tuple) -> Walker:
    """One :class:`Walker` per (body, delays) and process, reused across trials."""
    return Walker(body, delays)


class TrialTerms(NamedTuple):
    """The constants of one trial's loop (docs/objective.md "One evaluation trial", "When a trial
    ends: falls and the stop rule", "Cost function f"), as :func:`run_trial` takes them.

    ``T``: control steps at most; ``alpha_t``, ``alpha_v``: the weights of the per-step cost c_t;
    ``fall_penalty``: added at a fall while t < ``fall_window``; the stop rule: from step
    ``stop_window`` + 1 on, |mean of the previous ``stop_window`` v_x| below ``stop_speed``
    (m/s). The end term α_c · (CoT − 0.3) and the cap are :func:`evaluate`'s.
    """

    T: int
    alpha_t: float
    alpha_v: float
    fall_penalty: float
    fall_window: int
    stop_window: int
    stop_speed: float

    @classmethod
    def of(cls, setup: "Setup") -> "TrialTerms":
        """The terms of ``setup``."""
        return cls(T=int(setup.T), alpha_t=float(setup.alpha_t), alpha_v=float(setup.alpha_v),
                   fall_penalty=float(setup.fall_penalty), fall_window=int(setup.fall_window),
                   stop_window=int(setup.stop_window), stop_speed=float(setup.stop_speed))


class Noise(NamedTuple):
    """The optimisation noise of a trial (docs/controller.md "Optimisation noise"): from control
    step ``start`` (0-based) on, step t multiplies its stimulations by (1 + ``eps[t − start]``);
    ``eps`` of shape (steps, N_MUSCLES), zero rows for a trial without noise."""

    eps: np.ndarray
    start: int


@njit(cache=True)
def run_trial(sim, p, v_tar, terms, noise):
    """The trial loop of docs/objective.md "One evaluation trial": parameters ``p`` at target
    ``v_tar`` (m/s) under ``terms`` (:class:`TrialTerms`) with ``noise`` (:class:`Noise`).
    Returns (steps, fall code (:data:`reflexlib.physics.sim.FALL_REASONS`), energy, running cost
    without the end term, sum of v_x, x at the end)."""
    T, alpha_t, alpha_v, fall_penalty, fall_window, stop_window, stop_speed = terms
    eps, noise_start = noise
    vx_ring = np.zeros(stop_window)
    qpos, qvel, ids = sim.qpos, sim.qvel, sim.ids
    energy = 0.0
    cost = 0.0
    sum_vx = 0.0
    window_sum = 0.0
    fall = FALL_NONE
    steps = 0
    x_last = qpos[ids.qpos_rootx]
    no_eps = np.zeros(N_MUSCLES)
    for t in range(T):
        noisy = t >= noise_start and eps.shape[0] > 0
        row = eps[t - noise_start] if noisy else no_eps
        rate, fall = control_step(sim, p, row, noisy)
        steps = t + 1
        if fall == FALL_UNSTABLE:   # the state is not to be trusted; x is the last good one
            cost += fall_penalty if t < fall_window else 0.0
            break
        x_last = qpos[ids.qpos_rootx]
        energy += rate * CONTROL_DT
        vx = qvel[ids.dof_rootx]
        th = qpos[ids.qpos_torso]
        dv = vx - v_tar
        c = -1.0 + alpha_t * th * th + min(1.0, alpha_v * dv * dv)
        if fall != FALL_NONE and t < fall_window:
            c += fall_penalty
        cost += c
        sum_vx += vx
        if fall != FALL_NONE:
            break
        if stopped(t, window_sum, stop_window, stop_speed):
            fall = FALL_STOPPED
            break
        window_sum = record_vx(vx_ring, window_sum, t, vx)
    return steps, fall, energy, cost, sum_vx, x_last


def noise_draws(setup: Setup, seed) -> np.ndarray:
    """The trial's noise ε, shape (T − noise_start, N_MUSCLES), from ``default_rng(seed)``."""
    n = max(setup.T - setup.noise_start, 0)
    return np.random.default_rng(seed).normal(0.0, setup.noise, size=(n, N_MUSCLES))


def evaluate(params, v_tar: float, *, setup: Setup | None = None, noise_seed=None) -> TrialResult:
    """Run one trial of ``params`` (56 values) at target speed ``v_tar`` (m/s).

    ``noise_seed`` (an int or a ``numpy.random.SeedSequence``) turns on the optimisation noise;
    ``None`` runs without noise. Raises ``ValueError`` for bad parameters, speeds or setups.
    """
    setup = Setup() if setup is None else setup
    if not isinstance(setup, Setup):
        raise TypeError(f"setup must be a reflexlib.physics.trial.Setup, got {type(setup).__name__}")
    p = P.check_params(params)
    v = P.check_number(v_tar, "v_tar", 0, unit=" m/s")
    w = walker_for(setup.body, setup.delays)
    w.reset(p)
    eps = noise_draws(setup, noise_seed) if noise_seed is not None else np.zeros((0, N_MUSCLES))
    steps, fall, energy, cost, sum_vx, x = run_trial(
        w.sim, p, v, TrialTerms.of(setup), Noise(eps, int(setup.noise_start)))
    cot = cost_of_transport(energy, x, w.body.mass)
    f = cost + setup.alpha_c * (cot - setup.cot_offset)
    if not (f < setup.cost_cap):      # also NaN or inf
        f = setup.cost_cap
    reason = FALL_REASONS[fall]
    return TrialResult(walked=fall == FALL_NONE, steps=int(steps), distance=float(x),
                       speed=float(sum_vx / steps) if steps else 0.0, cot=float(cot), cost=float(f),
                       fell_reason=reason, energy=float(energy))
