"""Generated gaits and speed control with a parameter modulator (docs/protocol.md §3).

A *generated gait* walks the reference gait until the pelvis passes x = 5 m, then moves the target
from 1.251 m/s toward v_tar by 0.005 m/s every 10 control steps, re-evaluating all 56 parameters
P(target) at each change, and measures speed and CoT over x = 20 … 50 m. A gait that falls is
re-run with the whole window shifted by one offset r ~ U(−2, 2) m per run (ramp from x > 5 + r,
measurement from 20 + r, steady at 50 + r), up to ``retries`` times, as the published results
were produced (docs/protocol.md §3 "Retry with a shifted window"); each draw is seeded from (the
protocol's seed, v_tar, attempt). Every number of the protocol is a field of :class:`GaitProtocol`.
*Speed control* is the same machinery with a
scheduled target (Fig 9). Both run without noise, in one compiled loop, and can return per-step
traces as a DataFrame (columns :data:`reflexlib.physics.trace.TRACE_COLUMNS`).
"""
from __future__ import annotations

import hashlib
import json
import math
import warnings
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pandas as pd
from numba import njit

from ..physics import params as P
from ..io.parallel import process_pool
from .pwls import SpanWarning, outside_span
from ..physics.energy import cot as cost_of_transport
from ..environment import source_hash
from ..physics.fingerprint import physics_fingerprint
from ..io.storage import write_atomic
from ..physics.sim import (CONTROL_DT, FALL_NONE, FALL_REASONS, FALL_STOPPED, N_MUSCLES, STOP_SPEED,
                  STOP_WINDOW, control_step, record_vx, stopped, write_trace)
from ..physics.trace import N_TRACE, TRACE_COLUMNS
from ..physics.trial import Setup, walker_for

#: A touch-down counts as a heel strike after at least this many control steps of swing (0.05 s,
#: analysis.MIN_PHASE): shorter gaps are the toe scuffs right after toe-off (stance_phases).
STRIKE_MIN_SWING = 10

__all__ = ["GaitProtocol", "GaitResult", "generated_gait", "retry_offset", "speed_control", "Schedule",
           "gait_sweep", "run_gait", "ramp_toward", "modulate", "modulator_coefficients",
           "Modulation", "SpeedSchedule", "Window", "SPEED_CONTROL_A", "SPEED_CONTROL_B"]


@dataclass(frozen=True)
class GaitProtocol:
    """The numbers of docs/protocol.md §3. Defaults are the published ones, the retry included.

    ``retries``: how many shifted re-runs a generated gait that falls gets (0: the single
    deterministic run at r = 0); ``offset_range``: r ~ U(−offset_range, offset_range) m;
    ``seed``: the protocol seed the offsets derive from (:func:`retry_offset`). Speed control
    is retried only when asked (``speed_control(..., retry=True)``, Fig 9's runs).
    """

    start_target: float = 1.251     # m/s, target while the reference gait walks
    ramp_step: float = 0.005        # m/s per change
    ramp_every: int = 10            # control steps between changes
    switch_x: float = 5.0           # m, the modulator takes over past this x
    measure_from: float = 20.0      # m
    measure_to: float = 50.0        # m; reaching it = steady
    max_steps: int = 100_000        # control steps
    retries: int = 20               # shifted re-runs of a gait that falls (published behaviour)
    offset_range: float = 2.0       # m, r ~ U(−offset_range, offset_range)
    seed: int = 0                   # protocol seed of the offsets

    def __post_init__(self):
        if not (0 <= self.switch_x <= self.measure_from < self.measure_to):
            raise ValueError("GaitProtocol needs 0 <= switch_x <= measure_from < measure_to")
        if self.ramp_step <= 0 or self.ramp_every < 1 or self.max_steps < 1:
            raise ValueError("GaitProtocol needs ramp_step > 0, ramp_every >= 1, max_steps >= 1")
        if not (isinstance(self.retries, int) and self.retries >= 0):
            raise ValueError(f"GaitProtocol.retries must be a whole number >= 0, got {self.retries!r}")
        if not (math.isfinite(self.offset_range) and self.offset_range >= 0):
            raise ValueError(f"GaitProtocol.offset_range must be a finite number >= 0 m, got {self.offset_range}")
        if not (isinstance(self.seed, int) and self.seed >= 0):
            raise ValueError(f"GaitProtocol.seed must be a whole number >= 0, got {self.seed!r}")


@dataclass(frozen=True)
class GaitResult:
    """``steady``: reached ``measure_to`` without falling. ``speed`` and ``cot`` are measured over
    measure_from … the end (NaN when the gait never got past measure_from). ``distance`` is x at
    the end, ``steps`` the control steps taken. ``offset`` is the window shift r (m) of the run
    reported (0 unless a retry was needed), ``attempts`` the runs made (1 = steady at r = 0; a
    gait steady at no attempt reports its r = 0 run with attempts = 1 + retries)."""

    v_tar: float
    steady: bool
    speed: float
    cot: float
    distance: float
    steps: int
    fell_reason: str | None
    trace: pd.DataFrame | None = field(default=None, repr=False, compare=False)
    offset: float = 0.0
    attempts: int = 1


@njit(cache=True)
def ramp_toward(target, command, ramp_step):
    """One change of the target under the rate limiter of docs/protocol.md §3: ``ramp_step`` toward
    the command, not past it. Returns (new target, whether it changed). :func:`run_gait` and the
    viewer's :class:`reflexlib.modulator.live.LiveWalker` apply it every ``ramp_every`` control steps."""
    if target < command:
        return min(target + ramp_step, command), True
    if target > command:
        return max(target - ramp_step, command), True
    return target, False


@njit(cache=True)
def modulate(W, v, clip, bounds, out):
    """out = P(v) = Σ_k w_k v^k for every parameter (raw unless ``clip``)."""
    for i in range(W.shape[0]):
        s = 0.0
        for k in range(W.shape[1]):
            s += W[i, k] * v ** k
        if clip:
            s = min(max(s, bounds[i, 0]), bounds[i, 1])
        out[i] = s


class Modulation(NamedTuple):
    """P(v) as :func:`run_gait` evaluates it (docs/protocol.md §2): ``W`` the 56 × (degree + 1)
    coefficients in NAMES order (P_i(v) = Σ_k W[i, k] v^k), clipped to ``bounds`` (56 × 2) when
    ``clip`` (:func:`modulate`)."""

    W: np.ndarray
    clip: bool
    bounds: np.ndarray


class SpeedSchedule(NamedTuple):
    """The gait's speed schedule (docs/protocol.md §3, "Speed control (Fig 9)"): what the target
    does once the modulator has taken over.

    ``cmd``: the commanded speed per control step counted from the switch (its last value holds
    on; one value, v_tar, for a generated gait); ``ends``: the run ends with the schedule (speed
    control) rather than at ``measure_to``; ``start_target``: the target while the reference gait
    walks; the rate limiter: ``ramp_step`` m/s toward the command every ``ramp_every`` control
    steps (:func:`ramp_toward`). The transitions study's options (:mod:`reflexlib.modulator.transitions`,
    docs/transitions.md; off by default): from ``follow_from`` control steps after the switch on
    (``>= 0``) the target is the command itself, and with ``at_strike`` the parameters then
    follow it at heel strikes only.
    """

    cmd: np.ndarray
    ends: bool
    start_target: float
    ramp_step: float
    ramp_every: int
    follow_from: int = -1
    at_strike: bool = False


class Window(NamedTuple):
    """Where along the walk a gait changes and is measured (docs/protocol.md §3), each distance
    already shifted by the run's offset r (§3 "Retry with a shifted window"): the modulator takes
    over past ``switch_x``, speed and CoT are measured from ``measure_from``, a gait past
    ``measure_to`` is steady (m); ``max_steps`` control steps at most."""

    switch_x: float
    measure_from: float
    measure_to: float
    max_steps: int


@njit(cache=True)
def run_gait(sim, p_ref, modulation, schedule, window, trace):
    """The loop of docs/protocol.md §3, written as docs/protocol.md §3 gives it: the reference
    gait ``p_ref`` until the switch, then P(target) of ``modulation`` (:class:`Modulation`), the
    target following ``schedule`` (:class:`SpeedSchedule`) within ``window`` (:class:`Window`);
    energy and CoT with the walker's M_body (``sim.body_mass``). Per-step rows go to ``trace``
    (rows × N_TRACE; no rows, no trace).

    ``schedule.cmd`` is the commanded target per control step counted from the switch (its last
    value holds on; one value for a generated gait). Returns (status, speed, cot, x, steps, fall
    code, trace rows): status 1 = reached measure_to, 2 = schedule finished, 0 = fell, stopped or
    ran out of steps. With a schedule that ends (speed control, which has no distance to reach)
    the trial's stop rule of docs/objective.md also applies (:func:`reflexlib.physics.sim.stopped`,
    the trial's convention): a walker whose previous STOP_WINDOW v_x average below STOP_SPEED in
    magnitude has stopped (fall code 4), so that standing still or sitting is not counted as
    walking.

    Two options of the transitions study (:mod:`reflexlib.modulator.transitions`; off by default,
    and then nothing here differs): from ``follow_from`` control steps after the switch on
    (``>= 0``) the target *is* the command, with no 0.005 m/s per 10 steps limiter; with
    ``at_strike`` the parameters then follow a changed target only at a heel strike (a touch-down
    after at least STRIKE_MIN_SWING steps of swing), stride-synchronised. The trace's ``target``
    column holds the speed the parameters were last evaluated at (without the options always the
    target).
    """
    W, clip, bounds = modulation
    cmd, schedule_ends, start_target, ramp_step, ramp_every, follow_from, at_strike = schedule
    switch_x, measure_from, measure_to, max_steps = window
    body_mass = sim.body_mass
    qpos, qvel, ids = sim.qpos, sim.qvel, sim.ids
    vx_ring = np.zeros(STOP_WINDOW)
    vx_sum = 0.0
    p = p_ref.copy()
    no_eps = np.zeros(N_MUSCLES)
    target = start_target
    energy = 0.0
    j = 0
    j0 = -1
    j_switch = -1
    speed = np.nan
    cot = np.nan
    rows = 0
    every = 1
    if trace.shape[0] > 0:
        every = max(1, (max_steps + trace.shape[0] - 1) // trace.shape[0])
    touch = sim.phases.touch
    swing = np.zeros(touch.shape[0], np.int64)       # control steps each foot has been off the ground
    v_p = start_target                  # the speed the parameters were last evaluated at
    pending = False                     # a target change waiting for a heel strike
    while True:
        x = qpos[ids.qpos_rootx]
        changed = False
        strike = False
        for s in range(touch.shape[0]):
            if touch[s]:
                strike = strike or swing[s] >= STRIKE_MIN_SWING
                swing[s] = 0
            else:
                swing[s] += 1
        following = False
        if x > switch_x:
            if j_switch < 0:
                j_switch = j
            if schedule_ends and j - j_switch >= cmd.shape[0]:
                return 2, speed, cot, x, j, FALL_NONE, rows
            following = follow_from >= 0 and j - j_switch >= follow_from
            if following:
                v_tar = cmd[min(j - j_switch, cmd.shape[0] - 1)]
                if target != v_tar:
                    target = v_tar
                    changed = True
            elif j % ramp_every == 0:
                target, changed = ramp_toward(target, cmd[min(j - j_switch, cmd.shape[0] - 1)],
                                              ramp_step)
        if x > measure_from:
            if j0 < 0:
                j0 = j
            else:
                speed = (x - measure_from) / (CONTROL_DT * (j - j0))
                cot = cost_of_transport(energy, x - measure_from, body_mass)
            if x > measure_to:
                return 1, speed, cot, x, j, FALL_NONE, rows
        else:
            energy = 0.0
        if changed or pending:
            if at_strike and following and not strike:
                pending = True
            else:
                modulate(W, target, clip, bounds, p)
                v_p = target
                pending = False
        rate, fall = control_step(sim, p, no_eps, False)
        energy += rate * CONTROL_DT
        if trace.shape[0] > 0 and j % every == 0 and rows < trace.shape[0]:
            write_trace(sim, trace[rows], (j + 1) * CONTROL_DT, v_p, rate)
            rows += 1
        if fall != FALL_NONE or j > max_steps:
            return 0, speed, cot, qpos[ids.qpos_rootx], j + 1, fall, rows
        if schedule_ends:
            if stopped(j, vx_sum, STOP_WINDOW, STOP_SPEED):
                return 0, speed, cot, qpos[ids.qpos_rootx], j + 1, FALL_STOPPED, rows
            vx_sum = record_vx(vx_ring, vx_sum, j, qvel[ids.dof_rootx])
        j += 1


def modulator_coefficients(modulator) -> tuple[np.ndarray, bool]:
    """(56 × (degree+1) coefficient array in NAMES order, clip flag) of a modulator."""
    df = getattr(modulator, "coefficients", None)
    if df is None:
        raise TypeError("modulator must have a .coefficients table (see reflexlib.modulator.pwls.Modulator)")
    W = np.ascontiguousarray(df.loc[list(P.NAMES)].to_numpy(dtype=np.float64))
    if not np.isfinite(W).all():
        raise ValueError("modulator coefficients contain NaN or inf")
    return W, bool(getattr(modulator, "clip", False))


def _run(modulator, cmd: np.ndarray, schedule_ends: bool, setup: Setup, protocol: GaitProtocol,
         trace_rows: int, reference=None, offset: float = 0.0, follow_from: int = -1,
         at_strike: bool = False):
    W, clip = modulator_coefficients(modulator)
    ref = P.check_params(setup.reference_gait if reference is None else reference,
                         what="reference gait")
    w = walker_for(setup.body, setup.delays)
    w.reset(ref)
    trace = np.zeros((trace_rows, N_TRACE))
    schedule = SpeedSchedule(cmd=np.ascontiguousarray(cmd, dtype=np.float64),
                             ends=bool(schedule_ends), start_target=float(protocol.start_target),
                             ramp_step=float(protocol.ramp_step),
                             ramp_every=int(protocol.ramp_every), follow_from=int(follow_from),
                             at_strike=bool(at_strike))
    window = Window(switch_x=float(protocol.switch_x + offset),
                    measure_from=float(protocol.measure_from + offset),
                    measure_to=float(protocol.measure_to + offset),
                    max_steps=int(protocol.max_steps))
    out = run_gait(w.sim, ref, Modulation(W, bool(clip), P.BOUNDS), schedule, window, trace)
    status, speed, cot, x, steps, fall, rows = out
    df = pd.DataFrame(trace[:rows], columns=TRACE_COLUMNS) if trace_rows else None
    reason = FALL_REASONS[int(fall)]
    return int(status), float(speed), float(cot), float(x), int(steps), reason, df


def _check_speed(v, what="v_tar") -> float:
    return P.check_number(v, what, 0, strict=True, unit=" m/s")


def _warn_outside_span(caller: str, modulator, speeds) -> None:
    """Warn (:class:`reflexlib.modulator.pwls.SpanWarning`, from the caller's caller) for each speed of
    ``speeds`` (m/s, each once) outside the span of ``modulator``'s data; nothing when the span
    is unknown."""
    span = getattr(modulator, "speed_range", None)
    for v in sorted(set(map(float, speeds))):
        note = outside_span(span, v)
        if note:
            warnings.warn(f"{caller}: {note}", SpanWarning, stacklevel=3)


def generated_gait(modulator, v_tar: float, *, setup: Setup | None = None,
                   protocol: GaitProtocol | None = None, trace: bool = False,
                   reference=None) -> GaitResult:
    """The generated gait of ``modulator`` at target ``v_tar`` (docs/protocol.md §3), with the retry.

    Run at r = 0; if it falls, re-run with offsets :func:`retry_offset` (attempt 1 …
    ``protocol.retries``) and report the first steady run. The same call gives the same bits.
    ``setup`` gives the body and delays (noise is never on here); ``reference`` overrides the
    setup's reference gait. With ``trace=True`` the result holds the per-step trace.

    A ``v_tar`` outside the speed span of the modulator's data (its ``speed_range``, when known)
    warns (:class:`reflexlib.modulator.pwls.SpanWarning`): P(v) extrapolates there. The gait is run the same
    (so do :func:`speed_control`, for the schedule's lowest and highest command, and
    :func:`gait_sweep`, once per span for each target outside it).
    """
    setup = Setup() if setup is None else setup
    protocol = GaitProtocol() if protocol is None else protocol
    v = _check_speed(v_tar)
    _warn_outside_span("generated_gait", modulator, [v])
    rows = protocol.max_steps + 2 if trace else 0

    def run_at(r):
        status, speed, cot, x, steps, reason, df = _run(modulator, np.array([v]), False, setup,
                                                        protocol, rows, reference, r)
        return GaitResult(v_tar=v, steady=status == 1, speed=speed, cot=cot, distance=x,
                          steps=steps, fell_reason=reason, trace=df, offset=r)

    return _first_steady(run_at, protocol, v, protocol.retries + 1)


def _first_steady(run_at, protocol: GaitProtocol, v: float, runs: int) -> GaitResult:
    """docs/protocol.md §3's retry: ``run_at(r)`` (a :class:`GaitResult`) at r = 0, then at
    :func:`retry_offset` (``protocol``, ``v``, attempt 1 … ``runs`` − 1) until one is steady.
    Returns the first steady run, else the r = 0 run; ``attempts`` = the runs made."""
    first = None
    for attempt in range(runs):
        g = replace(run_at(retry_offset(protocol, v, attempt)), attempts=attempt + 1)
        if g.steady:
            return g
        first = g if first is None else first
    return replace(first, attempts=runs)


def retry_offset(protocol: GaitProtocol, v_tar: float, attempt: int) -> float:
    """The window shift r (m) of a generated gait's ``attempt`` (0: r = 0, the deterministic run;
    k ≥ 1: U(−offset_range, offset_range) from SeedSequence([seed, round(v_tar·10⁶), k]))."""
    if attempt == 0:
        return 0.0
    rng = np.random.default_rng(np.random.SeedSequence([protocol.seed, int(round(v_tar * 1e6)), attempt]))
    return float(rng.uniform(-protocol.offset_range, protocol.offset_range))


@dataclass(frozen=True)
class Schedule:
    """A target-speed schedule: plateaus joined by ramps (Fig 9).

    ``knots`` are (hold seconds, speed) pairs: hold each speed for its seconds, then ramp to the
    next at ``rate`` m/s per second. Any other schedule is an array of commanded speeds per control
    step (:func:`speed_control` takes both).
    """

    knots: tuple
    rate: float = 0.05

    def __post_init__(self):
        if len(self.knots) < 1:
            raise ValueError("Schedule needs at least one (hold, speed) knot")
        for hold, v in self.knots:
            _check_speed(v, "schedule speed")
            if not hold >= 0:
                raise ValueError(f"schedule hold times must be >= 0 s, got {hold}")
        if not self.rate > 0:
            raise ValueError(f"schedule ramp rate must be > 0 m/s², got {self.rate}")

    def samples(self, dt: float = CONTROL_DT) -> np.ndarray:
        """The commanded speed at every control step."""
        out = []
        for i, (hold, v) in enumerate(self.knots):
            out.append(np.full(int(round(hold / dt)), v))
            if i + 1 < len(self.knots):
                v1 = self.knots[i + 1][1]
                n = int(math.ceil(abs(v1 - v) / (self.rate * dt) - 1e-9))
                out.append(v + (v1 - v) * np.arange(1, n + 1) / max(n, 1))
        return np.concatenate(out) if out else np.zeros(0)

    @property
    def duration(self) -> float:
        return len(self.samples()) * CONTROL_DT


#: Fig 9 (a): 0.75 → 1.6 → 0.75 m/s with 10 s plateaus, ramps of 0.05 m/s per second.
SPEED_CONTROL_A = Schedule(((10, 0.75), (10, 1.6), (10, 0.75)))
#: Fig 9 (b): 1.2 → 0.8 → 1.0 → 1.5 → 1.3 m/s with 8 s plateaus.
SPEED_CONTROL_B = Schedule(((8, 1.2), (8, 0.8), (8, 1.0), (8, 1.5), (8, 1.3)))


def speed_control(modulator, schedule: Schedule | Sequence[float] | np.ndarray, *,
                  setup: Setup | None = None, protocol: GaitProtocol | None = None,
                  reference=None, follow_from: int | None = None,
                  at_strike: bool = False, retry: bool = False) -> GaitResult:
    """Walk a target schedule with ``modulator`` and return the result with its trace.

    The reference gait walks until ``protocol.switch_x``; the schedule's time starts there, its
    commanded speed passes through the same 0.005 m/s per 10 steps ramp as a generated gait, and
    the run ends when the schedule does (``steady`` = it did not fall). ``schedule`` is a
    :class:`Schedule` or the commanded speed per control step.

    ``retry``: a run that falls is re-run with the generated gait's shifted window (docs/protocol.md
    §3's retry, our extension to speed control): the switch at ``switch_x`` + r, r from
    :func:`retry_offset` at the schedule's first speed, attempts 1 … ``protocol.retries``; the
    first run that finishes the schedule is reported (``offset``, ``attempts``), else the r = 0
    run. The published Fig 9 walks both schedules; with the paper's own normal-1 modulator
    schedule (a), which starts at 0.75 m/s (where the published gaits too needed the retry),
    falls at r = 0 and walks on the third run (attempts = 3, r = +1.73 m). Off by default, so
    the transitions study, which counts falls, is unchanged.

    ``follow_from`` (control steps after the switch) and ``at_strike`` are the transitions
    study's options of :func:`run_gait`: from that step on the target is the command itself (no
    limiter), and with ``at_strike`` the parameters change only at heel strikes. Without them
    nothing differs.
    """
    setup = Setup() if setup is None else setup
    protocol = GaitProtocol() if protocol is None else protocol
    cmd = schedule.samples() if isinstance(schedule, Schedule) else np.asarray(schedule, float)
    if cmd.ndim != 1 or len(cmd) == 0:
        raise ValueError("schedule must give at least one commanded speed")
    _warn_outside_span("speed_control", modulator, [cmd.min(), cmd.max()])   # the extremes
    # enough steps to walk to switch_x at a slow pace, then the whole schedule
    steps_to_switch = int(protocol.switch_x / (0.3 * CONTROL_DT))
    prot = replace(protocol, measure_to=math.inf, max_steps=steps_to_switch + len(cmd))
    if follow_from is None:
        if at_strike:
            raise ValueError("at_strike needs follow_from (the step from which the target follows "
                             "the command)")
        follow_from = -1
    elif not 0 <= follow_from < len(cmd):
        raise ValueError(f"follow_from must be a control step of the schedule (0 … {len(cmd) - 1}), "
                         f"got {follow_from}")

    def run_at(r):
        status, speed, cot, x, steps, reason, df = _run(modulator, cmd, True, setup, prot,
                                                        prot.max_steps + 2, reference, r,
                                                        follow_from=follow_from, at_strike=at_strike)
        return GaitResult(v_tar=float(cmd[-1]), steady=status == 2, speed=speed, cot=cot,
                          distance=x, steps=steps, fell_reason=reason, trace=df, offset=r)

    return _first_steady(run_at, protocol, float(cmd[0]), protocol.retries + 1 if retry else 1)


# ---- sweeps of many gaits, in parallel, with a cache ----------------------------------------------

SWEEP_COLUMNS = ["variant", "target", "steady", "speed", "cot", "distance", "steps", "fell_reason",
                 "offset", "attempts"]


def _code_key(setup: Setup) -> str:
    """What a cached gait depends on besides its inputs: the compiled modules' source (the numba
    cache's key), MuJoCo's version, the reference gait's bits and the physics fingerprint of the
    setup (which also moves with the model and the parameters' modules)."""
    import mujoco
    ref = np.ascontiguousarray(setup.reference_gait, dtype=np.float64)
    return json.dumps([source_hash(), mujoco.__version__, ref.tobytes().hex(),
                       physics_fingerprint(setup)], sort_keys=True)


def _gait_key(W: np.ndarray, clip: bool, v: float, setup: Setup, protocol: GaitProtocol,
              code: str) -> str:
    """The cache key of one gait: coefficients, clip, target bits, setup, every protocol field
    (``asdict``, so a new field joins it) and ``code`` (:func:`_code_key`)."""
    h = hashlib.sha256(np.ascontiguousarray(W, dtype=np.float64).tobytes())
    h.update(json.dumps([clip, float(v).hex(), setup.to_dict(), asdict(protocol), code],
                        sort_keys=True, default=str).encode())
    return h.hexdigest()[:32]


def _cached(f: Path) -> dict | None:
    """A cache entry's result, or None (with a warning naming the file) when it is unreadable."""
    try:
        res = json.loads(f.read_text())
        if not isinstance(res, dict) or set(res) != set(SWEEP_COLUMNS[2:]):
            raise ValueError(f"keys {sorted(res) if isinstance(res, dict) else type(res).__name__}")
        return res
    except (OSError, ValueError) as e:
        warnings.warn(f"gait cache entry {f} is unreadable ({e}); computing that gait again",
                      stacklevel=3)
        return None


def _sweep_one(job):
    coefficients, clip, v, setup, protocol = job
    mod = _Coefficients(coefficients, clip)
    g = generated_gait(mod, v, setup=setup, protocol=protocol)
    return dict(steady=g.steady, speed=g.speed, cot=g.cot, distance=g.distance, steps=g.steps,
                fell_reason=g.fell_reason, offset=g.offset, attempts=g.attempts)


@dataclass(frozen=True)
class _Coefficients:
    coefficients: pd.DataFrame
    clip: bool = False


def gait_sweep(modulators: dict, targets, *, setup: Setup | None = None,
               protocol: GaitProtocol | None = None, workers: int = 1, cache_dir=None,
               progress=None) -> pd.DataFrame:
    """Generated gaits of every modulator at every target: a table with :data:`SWEEP_COLUMNS`.

    ``modulators`` maps a variant name to a modulator. Gaits run in ``workers`` processes; with
    ``cache_dir`` every finished gait is stored there (one small JSON file, keyed by the
    coefficients, target, setup, protocol and the code: :func:`_code_key`), so a rerun only
    computes what is missing; an unreadable entry is computed again with a warning naming it.
    ``progress(done, total)`` is called as gaits finish.
    """
    setup = Setup() if setup is None else setup
    protocol = GaitProtocol() if protocol is None else protocol
    targets = [_check_speed(v) for v in targets]
    spans = {getattr(m, "speed_range", None): m for m in modulators.values()}
    for mod in spans.values():                    # once per span, not per variant of one fit
        _warn_outside_span("gait_sweep", mod, targets)
    cache = Path(cache_dir) if cache_dir is not None else None
    if cache is not None:
        cache.mkdir(parents=True, exist_ok=True)
    code = _code_key(setup) if cache is not None else ""
    rows, todo = {}, []
    for name, mod in modulators.items():
        W, clip = modulator_coefficients(mod)
        df = pd.DataFrame(W, index=list(P.NAMES), columns=[f"w{k}" for k in range(W.shape[1])])
        for v in targets:
            f = cache / f"{_gait_key(W, clip, v, setup, protocol, code)}.json" if cache is not None else None
            res = _cached(f) if f is not None and f.exists() else None
            if res is not None:
                rows[(name, v)] = res
            else:
                todo.append(((name, v), f, (df, clip, v, setup, protocol)))
    total, done = len(rows) + len(todo), len(rows)
    if progress:
        progress(done, total)

    def finish(item, res):
        nonlocal done
        rows[item[0]] = res
        if item[1] is not None:
            write_atomic(item[1], lambda p: p.write_text(json.dumps(res)))
        done += 1
        if progress:
            progress(done, total)

    if workers > 1 and len(todo) > 1:
        with process_pool(workers) as ex:
            for item, res in zip(todo, ex.map(_sweep_one, [t[2] for t in todo])):
                finish(item, res)
    else:
        for item in todo:
            finish(item, _sweep_one(item[2]))
    out = [dict(variant=name, target=v, **rows[(name, v)]) for name in modulators for v in targets]
    return pd.DataFrame(out, columns=SWEEP_COLUMNS)
