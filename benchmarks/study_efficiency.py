"""The study's physics-floor efficiency (issue 12): the time MuJoCo alone needs for the control
steps the chains simulated, over the wall time the chains took.

    python benchmarks/study_efficiency.py results [--cores 2] [--repeats 5] [--json FILE]

The bare cost of one control step is measured here and now (same machine, same day): the replay
floor of ``reflexlib.bench`` (the reference trial's 4 × 5000 ``mj_step`` calls replayed open loop
from compiled code, no controller, no energy), median of ``repeats``. Then, from each chain's
``convergence.csv`` (control steps and wall seconds per generation):

    efficiency = Σ_chains steps × c_step / (wall × cores),   wall = the longest chain's seconds

since the chains run side by side from one start, sharing ``cores``. 1.0 means every core did
nothing but MuJoCo's stepping; the rest is the controller, energy, CMA-ES, process traffic,
generation barriers and whatever else ran on the machine. Measure it with the study running
alone; to measure the step cost without the study competing for the cores, pause it for the
few seconds it takes (``kill -STOP`` / ``kill -CONT`` of its process group; the generation in
progress then counts the pause, which ``--exclude-seconds`` can subtract).
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

import pandas as pd

from reflexlib.bench import _walking_state, recorded_controls, replay_floor


def control_step_cost(repeats: int = 5) -> float:
    """Median seconds of one control step's physics (4 mj_step), by the replay floor."""
    w, _ = _walking_state()
    controls = recorded_controls(w)
    replay_floor(w, controls)                       # compile / load the numba cache
    return statistics.median(replay_floor(w, controls) for _ in range(repeats)) / len(controls)


def efficiency(results, c_step: float, cores: int, exclude_seconds: float = 0.0) -> dict:
    chains = {}
    for conv in sorted(Path(results).glob("*/chains/*/convergence.csv")):
        df = pd.read_csv(conv)
        chains[str(conv.parent.relative_to(results))] = dict(
            generations=len(df), steps=int(df["steps"].sum()), seconds=float(df["seconds"].sum()))
    if not chains:
        raise SystemExit(f"no chains with a convergence log under {results}")
    wall = max(c["seconds"] for c in chains.values()) - exclude_seconds
    floor = sum(c["steps"] for c in chains.values()) * c_step
    for c in chains.values():
        c["physics_s"] = c["steps"] * c_step
    return dict(c_step_s=c_step, cores=cores, wall_s=wall, physics_s=floor,
                efficiency=floor / (wall * cores), chains=chains)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results")
    ap.add_argument("--cores", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--exclude-seconds", type=float, default=0.0)
    ap.add_argument("--json")
    a = ap.parse_args(argv)
    c = control_step_cost(a.repeats)
    res = efficiency(a.results, c, a.cores, a.exclude_seconds)
    print(f"bare control step (4 mj_step, replay floor): {c * 1e6:.1f} µs")
    for name, ch in res["chains"].items():
        print(f"{name:28s} {ch['generations']:5d} generations, {ch['steps']:11,d} control steps, "
              f"physics {ch['physics_s']:8.0f} s of {ch['seconds']:8.0f} s chain wall")
    print(f"physics-floor efficiency: {res['efficiency']:.3f} "
          f"({res['physics_s']:.0f} s of MuJoCo stepping over {res['wall_s']:.0f} s × {a.cores} cores)")
    if a.json:
        Path(a.json).write_text(json.dumps(res, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
