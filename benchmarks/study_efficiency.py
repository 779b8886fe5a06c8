"""The study's physics-floor efficiency: the time MuJoCo alone needs for the control
steps the chains simulated, over the wall time the chains took.

    python benchmarks/study_efficiency.py results [--cores 2] [--repeats 5] [--json FILE]
    python benchmarks/study_efficiency.py results --window 600 [--pause-pgid PGID]
    python benchmarks/study_efficiency.py results --json results/benchmarks/study_efficiency.json
    python benchmarks/study_efficiency.py results --window 600 --pause-pgid PGID --search-trials 10
    python benchmarks/study_efficiency.py results --window 1800 --pause-pgid PGID --floor-samples 12

The JSON (the committed measurement the dataset tables of notebook 01 read, reflexlib.report.datasets)
holds the step cost ``c_step_s``, ``cores``, the wall and efficiency, each chain's generations,
steps and seconds (``window_steps`` in the window mode), and ``measured``: date (UTC), host, CPU,
core count, Python and MuJoCo versions.

The bare cost of one control step is measured here and now (same machine, same day): the replay
floor of ``reflexlib.physics.bench`` (the reference trial's 4 × 5000 ``mj_step`` calls replayed open loop
from compiled code, no controller, no energy), median of ``repeats``. Then, from each chain's
``convergence.csv`` (control steps and wall seconds per generation):

    efficiency = Σ_chains steps × c_step / (wall × cores),   wall = the longest chain's seconds

since the chains run side by side from one start, sharing ``cores``. Over a whole study that
wall time holds every other load the machine carried (on a shared machine, most of it); the
``--window`` mode measures the study alone, now: the control steps of the generations the chains
finish within the next ``window`` seconds (their convergence logs read before and after) over
``window × cores``. A generation under way at either end is counted at the end it finishes, so
the error is about one generation's time per chain over the window. With ``--pause-pgid`` the
step cost is measured with the study's process group stopped (SIGSTOP, then SIGCONT). 1.0 means every core did
nothing but MuJoCo's stepping; the rest is the controller, energy, CMA-ES, process traffic,
generation barriers and whatever else ran on the machine. Measure it with the study running
alone; to measure the step cost without the study competing for the cores, pause it for the
few seconds it takes (``kill -STOP`` / ``kill -CONT`` of its process group; the generation in
progress then counts the pause, which ``--exclude-seconds`` can subtract).

The floor of this shared host drifts by tens of percent within an hour, so a floor timed before
the window may not be the window's: ``--floor-samples K`` times it K times spread through the
window instead (the study stopped for each replay, about a second; the pauses are left out of the
wall) and takes their median.

The replay floor is a walking gait, but a search's trials also stumble and fall, and a body with
more contacts costs more per step. ``--search-trials N`` measures that too
(:func:`search_step_cost`): N trials of each unfinished chain's next generation, run here one by
one beside the replay floor, give ``search_over_floor``, the search's own cost of a control step
over the floor's. The window's efficiency times that ratio, ``search_efficiency``, is the share of
the cores' time that went to the chains' trials; what is left is process traffic, CMA-ES, files
and scheduling.
"""
from __future__ import annotations

import argparse
import datetime
import json
import os
import pickle
import platform
import signal
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from reflexlib.physics.bench import _walking_state, recorded_controls, replay_floor
from reflexlib.report.datasets import physics_floor_efficiency
from reflexlib.environment import cpu_model
from reflexlib.search import ask_in_bounds, noise_seed
from reflexlib.physics.trial import Setup, evaluate


def floor_timer():
    """A function timing one replay of the floor: seconds per control step (4 mj_step), the
    numba cache already loaded."""
    w, _ = _walking_state()
    controls = recorded_controls(w)
    replay_floor(w, controls)                       # compile / load the numba cache

    def time_one() -> float:
        return replay_floor(w, controls) / len(controls)
    return time_one


def control_step_cost(repeats: int = 5) -> float:
    """Median seconds of one control step's physics (4 mj_step), by the replay floor."""
    floor = floor_timer()
    return statistics.median(floor() for _ in range(repeats))


def machine() -> dict:
    """Where and when the step cost was measured: date (UTC), host, CPU, core count, versions."""
    import mujoco
    return dict(date=datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
                host=platform.node(), platform=platform.platform(), cpu=cpu_model(), cpu_count=os.cpu_count(),
                python=platform.python_version(), mujoco=mujoco.__version__)


def efficiency(results, c_step: float, cores: int, exclude_seconds: float = 0.0) -> dict:
    """The study's efficiency over its whole wall, with each chain's generations, control steps
    and seconds (see the module's docstring)."""
    chains = {}
    for conv in sorted(Path(results).glob("*/chains/*/convergence.csv")):
        df = pd.read_csv(conv)
        chains[str(conv.parent.relative_to(results))] = dict(
            generations=len(df), steps=int(df["steps"].sum()), seconds=float(df["seconds"].sum()))
    if not chains:
        raise SystemExit(f"no chains with a convergence log under {results}")
    wall = max(c["seconds"] for c in chains.values()) - exclude_seconds
    steps = sum(c["steps"] for c in chains.values())
    for c in chains.values():
        c["physics_s"] = c["steps"] * c_step
    return dict(c_step_s=c_step, cores=cores, wall_s=wall, physics_s=steps * c_step,
                efficiency=physics_floor_efficiency(steps, c_step, wall, cores), chains=chains)


def finished_steps(results) -> dict:
    """{chain: control steps of its finished generations} from the convergence logs."""
    return {str(c.parent.relative_to(results)): int(pd.read_csv(c)["steps"].sum())
            for c in sorted(Path(results).glob("*/chains/*/convergence.csv"))}


def window_efficiency(results, c_step: float | None, cores: int, window: float, *,
                      pgid: int | None = None, floor_samples: int = 0) -> dict:
    """The study's efficiency over the next ``window`` seconds (see the module's docstring).

    With ``floor_samples`` k > 0 and the study's process group ``pgid``, the step cost is timed
    k times within the window instead (one replay each, at the middle of each k-th of it, the
    study stopped meanwhile; the pauses are left out of the wall), and ``c_step`` is their
    median: the floor as the host was while the study ran, not a minute before it.
    """
    if floor_samples and pgid is None:
        raise SystemExit("floor samples within the window stop the study: give --pause-pgid")
    floor = floor_timer() if floor_samples else None
    samples, stopped = [], 0.0
    before, t0 = finished_steps(results), time.monotonic()
    if floor_samples:
        for _ in range(floor_samples):
            time.sleep(window / floor_samples / 2)
            t = time.monotonic()
            samples.append(paused(pgid, floor))
            stopped += time.monotonic() - t
            time.sleep(window / floor_samples / 2)
        c_step = statistics.median(samples)
    else:
        time.sleep(window)
    after, wall = finished_steps(results), time.monotonic() - t0 - stopped
    steps = {k: after[k] - before.get(k, 0) for k in after}
    out = dict(c_step_s=c_step, cores=cores, wall_s=wall, physics_s=sum(steps.values()) * c_step,
               efficiency=physics_floor_efficiency(sum(steps.values()), c_step, wall, cores),
               window_steps=steps)
    if floor_samples:
        out.update(floor_samples_s=samples, stopped_s=stopped)
    return out


def search_generations(results, trials: int) -> list:
    """The first ``trials`` candidates of each unfinished chain's next generation, as ``(chain,
    x, target, setup, noise seed)``: the very trials the chain will run next, since its CMA-ES
    samples from a generator of its own that is saved with it (``reflexlib.search.new_strategy``).
    The checkpoint is only read."""
    jobs = []
    for ck in sorted(Path(results).glob("*/chains/*/checkpoint.pkl")):
        with open(ck, "rb") as fh:
            state = pickle.load(fh)
        if state["complete"]:
            continue
        s = state["settings"]
        setup, target = Setup(**s["setup"]), s["targets"][state["k"]]
        X, _, _ = ask_in_bounds(state["es"])
        name = str(ck.parent.relative_to(results))
        jobs += [(name, x, target, setup, noise_seed(s["seed"], target, state["gen"], i))
                 for i, x in enumerate(X[:trials])]
    if not jobs:
        raise SystemExit(f"no unfinished chain with a checkpoint under {results}")
    return jobs


def search_step_cost(results, trials: int, repeats: int) -> dict:
    """The cost of one control step of the search's own trials against the replay floor.

    The replay floor is a walking gait; a search's trials also stumble and fall, with more
    contacts per step. The trials of :func:`search_generations` run one after the other in this
    process, as a chain with one worker evaluates them (controller, energy and noise included;
    ``reflexlib bench`` finds their overhead within the noise of this machine), a chain's block
    at a time, with the replay floor timed before and after each block: a block's floor is the
    mean of the two, so the ratio follows a host whose speed drifts within seconds. Per repeat,
    ``Σ block seconds / Σ block steps × block floor``; ``search_over_floor`` is the median over
    ``repeats``, ``search_over_floor_range`` the smallest and largest, ``floor_step_s`` the
    median floor. The trials are the same in each repeat, so their control steps are too.
    """
    jobs = search_generations(results, trials)
    blocks = [[j for j in jobs if j[0] == name] for name in dict.fromkeys(j[0] for j in jobs)]
    floor = floor_timer()
    evaluate(jobs[0][1], jobs[0][2], setup=jobs[0][3], noise_seed=jobs[0][4])
    floors, ratios, costs = [], [], []
    for _ in range(repeats):
        f = [floor()]
        seconds, steps, physics = 0.0, 0, 0.0
        for block in blocks:
            t, n = time.perf_counter(), 0
            for _, x, target, setup, seedseq in block:
                n += evaluate(x, target, setup=setup, noise_seed=seedseq).steps
            seconds += time.perf_counter() - t
            f.append(floor())
            steps += n
            physics += n * (f[-2] + f[-1]) / 2
        floors += f
        ratios.append(seconds / physics)
        costs.append(seconds / steps)
    return dict(floor_step_s=statistics.median(floors), c_search_step_s=statistics.median(costs),
                search_over_floor=statistics.median(ratios),
                search_over_floor_range=[min(ratios), max(ratios)],
                search_trials=len(jobs), search_steps=steps)


def paused(pgid: int | None, measure, *args):
    """``measure(*args)``, with the process group ``pgid`` (if any) stopped meanwhile."""
    if pgid is None:
        return measure(*args)
    os.killpg(pgid, signal.SIGSTOP)
    try:
        return measure(*args)
    finally:
        os.killpg(pgid, signal.SIGCONT)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results")
    ap.add_argument("--cores", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--exclude-seconds", type=float, default=0.0)
    ap.add_argument("--window", type=float, help="measure the next WINDOW seconds of the study")
    ap.add_argument("--pause-pgid", type=int, help="stop this process group while the step cost "
                    "is measured")
    ap.add_argument("--floor-samples", type=int, default=0, metavar="K",
                    help="with --window and --pause-pgid: time the floor K times within the window "
                    "(the study stopped for each) and use their median")
    ap.add_argument("--search-trials", type=int, metavar="N",
                    help="also measure the step cost of N trials of each unfinished chain's next "
                    "generation (search_step_cost) and split the efficiency by it")
    ap.add_argument("--json", help="write the measurement here (the dataset tables read "
                    "<results>/benchmarks/study_efficiency.json)")
    a = ap.parse_args(argv)
    search = {}
    if a.search_trials:
        search = paused(a.pause_pgid, search_step_cost, a.results, a.search_trials, a.repeats)
        c = search["floor_step_s"]
    elif a.window and a.floor_samples:
        c = None                                     # timed within the window instead
    else:
        c = paused(a.pause_pgid, control_step_cost, a.repeats)
    meta = dict(measured=machine(), repeats=a.repeats, paused=a.pause_pgid is not None)
    if search:
        print(f"search trials: {search['search_trials']} ({search['search_steps']:,d} control steps), "
              f"{search['c_search_step_s'] * 1e6:.1f} µs per control step, "
              f"{search['search_over_floor']:.3f} × the replay floor "
              f"(repeats {search['search_over_floor_range'][0]:.3f}–{search['search_over_floor_range'][1]:.3f})")
    if a.window:
        res = window_efficiency(a.results, c, a.cores, a.window, pgid=a.pause_pgid,
                                floor_samples=a.floor_samples)
        if a.floor_samples:
            f = np.array(res["floor_samples_s"]) * 1e6
            print(f"floor within the window: {len(f)} samples, {f.min():.1f}–{f.max():.1f} µs, "
                  f"median {np.median(f):.1f} µs (the study stopped {res['stopped_s']:.0f} s in all)")
        if search:
            res = dict(res, **search, search_efficiency=res["efficiency"] * search["search_over_floor"])
        c = res["c_step_s"]
        print(f"bare control step (4 mj_step, replay floor): {c * 1e6:.1f} µs")
        for name, n in res["window_steps"].items():
            print(f"{name:28s} {n:11,d} control steps in the window, physics {n * c:6.0f} s")
        print(f"physics-floor efficiency over {res['wall_s']:.0f} s: {res['efficiency']:.3f} "
              f"({res['physics_s']:.0f} s of MuJoCo stepping over {res['wall_s']:.0f} s × {a.cores} cores)")
        if search:
            print(f"at the search trials' own step cost: {res['search_efficiency']:.3f} of the cores' "
                  f"time went to the chains' trials (the rest: processes, CMA-ES, files, scheduling)")
        write_json(a.json, dict(res, mode="window", **meta))
        return 0
    res = dict(efficiency(a.results, c, a.cores, a.exclude_seconds), **search)
    print(f"bare control step (4 mj_step, replay floor): {c * 1e6:.1f} µs")
    for name, ch in res["chains"].items():
        print(f"{name:28s} {ch['generations']:5d} generations, {ch['steps']:11,d} control steps, "
              f"physics {ch['physics_s']:8.0f} s of {ch['seconds']:8.0f} s chain wall")
    print(f"physics-floor efficiency: {res['efficiency']:.3f} "
          f"({res['physics_s']:.0f} s of MuJoCo stepping over {res['wall_s']:.0f} s × {a.cores} cores)")
    write_json(a.json, dict(res, mode="whole", exclude_seconds=a.exclude_seconds, **meta))
    return 0


def write_json(path, res: dict) -> None:
    if path:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        Path(path).write_text(json.dumps(res, indent=1) + "\n")


if __name__ == "__main__":
    sys.exit(main())
