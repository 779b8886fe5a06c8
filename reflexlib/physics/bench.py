"""Simulation speed: MuJoCo's own stepping against a full trial, and trials per second.

(a) the physics floor: 20,000 bare ``mj_step`` calls of this model from a walking state (the
state after 1 s of the reference gait, the controls of that moment held). Held controls let the
walker fall within a second or so, and a body lying on the floor has more contacts than a walking
one, so (a) overstates the cost of walking physics; hence also
(a') the replay floor: the same 20,000 ``mj_step`` calls the trial makes, replaying the trial's
recorded controls open loop from compiled code (same trajectory, no controller, no energy);
(b) one full 5000-step trial of :func:`reflexlib.physics.trial.evaluate` (reference gait, no noise),
which makes the same 20,000 ``mj_step`` calls plus 5000 controller and energy steps.
Both are timed side by side, interleaved, ``repeats`` times; the medians and their ratio are
reported. (c) trials per second with 1 and with ``workers`` processes (noise on, as in a search).
"""
from __future__ import annotations

import multiprocessing
import platform
import statistics
import time

import mujoco
import numpy as np

from numba import njit

from . import params as P
from ..io.parallel import process_pool
from .sim import N_MUSCLES, PHYSICS_PER_CONTROL, mj_step
from .trial import Setup, evaluate, walker_for


@njit(cache=True)
def _replay(mptr, dptr, ctrl, controls):
    for t in range(controls.shape[0]):
        for i in range(controls.shape[1]):
            ctrl[i] = controls[t, i]
        for _ in range(PHYSICS_PER_CONTROL):
            mj_step(mptr, dptr)


def recorded_controls(w, T=5000) -> np.ndarray:
    """The stimulations of the reference-gait trial, one row per control step."""
    w.reset(P.REFERENCE_GAIT)
    out = np.zeros((T, N_MUSCLES))
    for t in range(T):
        w.step(P.REFERENCE_GAIT)
        out[t] = w.u
    return out


def replay_floor(w, controls) -> float:
    """Seconds to replay ``controls`` open loop from the initial state: 4 mj_step per row."""
    w.reset(P.REFERENCE_GAIT)
    d = w.data
    t = time.perf_counter()
    _replay(w.model._address, d._address, d.ctrl, controls)
    return time.perf_counter() - t


def _walking_state():
    w = walker_for("normal", (4, 2, 1))
    w.reset(P.REFERENCE_GAIT)
    for _ in range(200):
        w.step(P.REFERENCE_GAIT)
    return w, mujoco.MjData(w.model)


def physics_floor(w, scratch, n=20_000) -> float:
    """Seconds for ``n`` bare mj_step calls from the walker's current state (copied)."""
    mujoco.mj_copyData(scratch, w.model, w.data)
    t = time.perf_counter()
    mujoco.mj_step(w.model, scratch, n)
    return time.perf_counter() - t


def full_trial() -> float:
    t = time.perf_counter()
    r = evaluate(P.REFERENCE_GAIT, 1.25)
    dt = time.perf_counter() - t
    assert r.walked and r.steps == 5000
    return dt


def _one(seed):
    return evaluate(P.START_MEAN, 1.3, setup=Setup(), noise_seed=seed).walked


def trials_per_second(workers: int, trials: int) -> float:
    if workers == 1:
        _one(0)
        t = time.perf_counter()
        for s in range(trials):
            _one(s)
        return trials / (time.perf_counter() - t)
    with process_pool(workers) as ex:
        list(ex.map(_one, range(workers)))          # warm the workers up (imports, numba cache)
        t = time.perf_counter()
        list(ex.map(_one, range(trials)))
        return trials / (time.perf_counter() - t)


def run_benchmark(repeats: int = 5, workers: int = 2, trials: int = 8, stream=print) -> dict:
    w, scratch = _walking_state()
    controls = recorded_controls(w)
    full_trial()                                     # compile / load the numba cache
    replay_floor(w, controls)
    a, a2, b = [], [], []
    for _ in range(repeats):
        a.append(physics_floor(w, scratch))
        a2.append(replay_floor(w, controls))
        b.append(full_trial())
    ratios = [y / x for x, y in zip(a, b)]
    ratios2 = [y / x for x, y in zip(a2, b)]
    res = {
        "machine": f"{platform.machine()} {platform.processor() or ''} {multiprocessing.cpu_count()} cores".strip(),
        "mujoco": mujoco.__version__,
        "repeats": repeats,
        "physics_floor_s_median": statistics.median(a),
        "full_trial_s_median": statistics.median(b),
        "ratio_of_medians": statistics.median(b) / statistics.median(a),
        "ratio_median_of_pairs": statistics.median(ratios),
        "replay_floor_s_median": statistics.median(a2),
        "ratio_to_replay_of_medians": statistics.median(b) / statistics.median(a2),
        "ratio_to_replay_median_of_pairs": statistics.median(ratios2),
    }
    stream(f"(a) physics floor, 20000 bare mj_step: median {res['physics_floor_s_median'] * 1e3:.1f} ms "
           f"({res['physics_floor_s_median'] / 20000 * 1e6:.2f} µs/step) over {repeats}")
    stream(f"(a') replay floor, the trial's 20000 mj_step open loop: median "
           f"{res['replay_floor_s_median'] * 1e3:.1f} ms")
    stream(f"(b) full 5000-step trial (evaluate):   median {res['full_trial_s_median'] * 1e3:.1f} ms")
    stream(f"    (b)/(a): {res['ratio_of_medians']:.3f} (median of paired ratios {res['ratio_median_of_pairs']:.3f})")
    stream(f"    (b)/(a'): {res['ratio_to_replay_of_medians']:.3f} (median of paired ratios "
           f"{res['ratio_to_replay_median_of_pairs']:.3f}): the controller's and energy's overhead")
    if trials > 0:
        one = trials_per_second(1, trials)
        many = trials_per_second(workers, trials * workers) if workers > 1 else one
        res.update(trials_per_s_1=one, trials_per_s_workers=many, workers=workers)
        stream(f"(c) trials/s (5000-step budget, noise on, start mean at 1.3 m/s): "
               f"1 process {one:.2f}, {workers} processes {many:.2f} (x{many / one:.2f})")
    return res
