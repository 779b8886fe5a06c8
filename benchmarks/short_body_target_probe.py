"""Which speed target did the short body's published search track?

    nice -n 5 python benchmarks/short_body_target_probe.py [--scale 1 0.8 0.72] [--seeds 1]
        [--directions down up] [--generations 30] [--workers 1] [--json FILE] [--append]

The short body's published search logs (Fig 18a; ``search_targets.csv`` and
``search_generations.csv.gz`` beside the config's ``published_logs``) do not fit docs/objective.md's
cost at the targets they are logged under: at 1.2 and 1.3 m/s their walkers walk at a median 0.87 /
0.95 m/s, slower than the start gait, yet score f ≈ -2700 in their very first generation, where the
start gait itself scores -1436 / -273 in our model (docs/short_body_target.md). This runs the
study's own chain, :func:`reflexlib.search.run_chain`, with the settings the workflow gives the
short_body chains (:func:`reflexlib.study.condition` of config.yaml, ``Condition.chain_settings``),
cut to the first target (1.3 up, 1.2 down) and GENERATIONS generations, with that target multiplied
by each SCALE, in a scratch folder. The start injection, bounds by rejection, sampling seeds and
noise seeds are the chain's (the noise seeds follow the target, so a scaled run's noise differs
from the study's).

Per run it records the mean f, the best f so far and the walking fraction per generation, and the
median speed and CoT of its walking samples; it compares them with the published short_body chains
of both datasets, same direction and logged target: the mean-f curves in 5-generation blocks (RMS),
the best f of generation 0 and of the last generation, the walking fraction. As a yardstick, the
two published chains differ from each other by about 710 (up) and 780 (down) in that measure over
30 generations. It also evaluates the start gait itself (noise off) at each scaled target.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from reflexlib.physics.trial import evaluate  # noqa: E402
from reflexlib.search import ChainSettings, counted_trials, run_chain, walking_trials  # noqa: E402
from reflexlib.search.dataset import read_dataset  # noqa: E402
from reflexlib.study import condition, load_config  # noqa: E402
from reflexlib.study.paths import resolve  # noqa: E402

CONDITION = "short_body"
BLOCK = 5


def chain_settings(direction: str, seed: int, scale: float, generations: int) -> ChainSettings:
    """The workflow's short_body chain at its first logged target (the chain's own over the
    condition's ``target_scale``) times ``scale``, ``generations`` long."""
    cond = condition(load_config(root=ROOT), CONDITION)
    S = cond.chain_settings(seed, direction)
    logged = S.targets[0] / cond.target_scale
    return dataclasses.replace(S, targets=(round(logged * scale, 6),), generations=generations)


def blocks(x, n: int = BLOCK) -> np.ndarray:
    x = np.asarray(x, float)[: len(x) // n * n]
    return x.reshape(-1, n).mean(axis=1)


def rms_blocks(a, b) -> float:
    n = min(len(a), len(b))
    return float(np.sqrt(np.mean((blocks(a[:n]) - blocks(b[:n])) ** 2)))


def published(direction: str, target: float) -> list:
    logs = resolve(load_config(root=ROOT)["published_logs"])
    gens = pd.read_csv(logs.parent / "search_generations.csv.gz")
    targets = pd.read_csv(logs)
    out = []
    for ds in (1, 2):
        g = gens[(gens.condition == CONDITION) & (gens.dataset == ds) & (gens.chain == direction)
                 & np.isclose(gens.target, target)].sort_values("generation")
        t = targets[(targets.condition == CONDITION) & (targets.dataset == ds)
                    & (targets.chain == direction) & np.isclose(targets.target, target)].iloc[0]
        out.append(dict(dataset=ds, mean_f=g.mean_f.to_numpy(), best=g.best_f_so_far.to_numpy(),
                        walking_fraction_all=float(t.walking_fraction),
                        speed_median_all=float(t.speed_median)))
    return out


def run_one(direction, seed, scale, generations, workers, scratch: Path) -> dict:
    S = chain_settings(direction, seed, scale, generations)
    out = scratch / f"scale{scale:g}_seed{seed}_{direction}"
    t0 = time.time()
    run_chain(S, out, workers=workers, progress_every=10)
    wall = time.time() - t0
    conv = pd.read_csv(out / "convergence.csv")
    counted, walking = counted_trials(conv, S.popsize), np.round(walking_trials(conv, S.popsize))
    d = read_dataset(out)
    start = evaluate(S.setup.start_mean, S.targets[0], setup=S.setup)
    return dict(scale=scale, direction=direction, seed=seed, target=S.targets[0],
                logged_target=round(S.targets[0] / scale, 6), generations=generations,
                walking_fraction=float(walking.sum() / counted.sum()),
                speed_median=float(d.speed.median()), cot_median=float(d.cot.median()),
                start_f=start.cost, start_speed=start.speed,
                mean_f=[float(v) for v in conv["mean_f"]],
                best_f_so_far=[float(v) for v in np.minimum.accumulate(conv["best_f"].to_numpy())],
                wall_seconds=round(wall, 1))


def compare(run: dict) -> dict:
    pub = published(run["direction"], run["logged_target"])
    m, best = np.asarray(run["mean_f"]), run["best_f_so_far"]
    n = len(m)
    res = {}
    for p in pub:
        res[f"dataset{p['dataset']}"] = dict(
            rms_blocks=rms_blocks(m, p["mean_f"]),
            best_gen0=(best[0], float(p["best"][0])), best_last=(best[-1], float(p["best"][n - 1])),
            mean_f_blocks10=([round(v) for v in blocks(m, 10)],
                             [round(v) for v in blocks(p["mean_f"][:n], 10)]),
            walking=(run["walking_fraction"], p["walking_fraction_all"]),
            speed_median=(run["speed_median"], p["speed_median_all"]))
    res["score"] = float(np.mean([res[f"dataset{p['dataset']}"]["rms_blocks"] for p in pub]))
    return res


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scale", type=float, nargs="+", default=[1.0, 0.8])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1])
    ap.add_argument("--directions", nargs="+", default=["down", "up"], choices=["down", "up"])
    ap.add_argument("--generations", type=int, default=30)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--json", type=Path, default=ROOT / "results" / "benchmarks" / "short_body_target.json")
    ap.add_argument("--append", action="store_true")
    a = ap.parse_args(argv)
    runs = json.loads(a.json.read_text())["runs"] if a.append and a.json.exists() else []
    with tempfile.TemporaryDirectory() as tmp:
        for direction in a.directions:
            for seed in a.seeds:
                for scale in a.scale:
                    r = run_one(direction, seed, scale, a.generations, a.workers, Path(tmp))
                    r["compare"] = compare(r)
                    runs = [x for x in runs if (x["scale"], x["direction"], x["seed"]) != (scale, direction, seed)]
                    runs.append(r)
                    c = r["compare"]
                    print(f"{direction} seed {seed} target {r['target']:.3f} "
                          f"(logged {r['logged_target']:.1f} x {scale:g}): "
                          f"start f {r['start_f']:.0f}; mean f /10 gens {c['dataset1']['mean_f_blocks10'][0]}, "
                          f"best f gen 0 {r['best_f_so_far'][0]:.0f}, last {r['best_f_so_far'][-1]:.0f}, "
                          f"walking {r['walking_fraction']:.1%}, speed median {r['speed_median']:.3f}; "
                          f"RMS (5-gen blocks) vs published 1, 2: {c['dataset1']['rms_blocks']:.0f}, "
                          f"{c['dataset2']['rms_blocks']:.0f} ({r['wall_seconds']:.0f} s)", flush=True)
                    a.json.write_text(json.dumps({"runs": runs}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
