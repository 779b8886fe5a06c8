"""Each running or finished chain beside the published chain of its condition, number and direction.

    python benchmarks/chains_vs_published.py [--results results] [--conditions short_body other_cost]

The yardstick of a chain's progress (docs/study.md) is the published run's own search log of the
same condition, dataset number (a replacement chain's: the dataset it stands in for), direction
and target (``search_generations.csv.gz`` beside the config's ``published_logs``). Per chain and
target of ``<results>/<condition>/chains/seed*_*/convergence.csv`` this prints, over the
generations the chain has so far, its mean of the population's mean f, its best f, its walking
fraction (of the counted trials: the injected start is not counted, docs/protocol.md §1), and the
published chain's mean f and best f so far over the same generations. A condition's
``target_scale`` maps a chain target back to the logged one (docs/short_body_target.md). Reads
files only; nothing is simulated.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from reflexlib.search import counted_trials, walking_trials  # noqa: E402
from reflexlib.study import load_condition, load_config  # noqa: E402
from reflexlib.study.paths import resolve  # noqa: E402


def compare(results: Path, cond, generations: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for folder in sorted((results / cond.name / "chains").glob("seed*_*")):
        log = folder / "convergence.csv"
        if not log.exists():
            continue
        seed, chain = folder.name[4:].split("_")
        # a replacement chain stands in for its dataset's lost one (docs/study.md)
        dataset = next((r.dataset for r in cond.replaced if (r.seed, r.chain) == (int(seed), chain)),
                       int(seed))
        c = pd.read_csv(log)
        for target, g in c.groupby("target", sort=False):
            n = len(g)
            counted = counted_trials(g, cond.popsize)
            logged = round(float(target) / cond.target_scale, 3)
            p = generations[(generations.condition == cond.name) & (generations.dataset == dataset)
                            & (generations.chain == chain) & np.isclose(generations.target, logged)]
            p = p.sort_values("generation").iloc[:n]
            rows.append(dict(condition=cond.name, chain=folder.name, dataset=dataset, target=float(target),
                             logged_target=logged, generations=n,
                             mean_f=float(g["mean_f"].mean()), best_f=float(g["best_f"].min()),
                             walking=float(walking_trials(g, cond.popsize).sum() / counted.sum()),
                             published_generations=len(p),
                             published_mean_f=float(p["mean_f"].mean()) if len(p) else np.nan,
                             published_best_f=float(p["best_f_so_far"].iloc[-1]) if len(p) else np.nan))
    return pd.DataFrame(rows)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--results", default="results")
    ap.add_argument("--conditions", nargs="+", default=None, help="default: the config's run")
    a = ap.parse_args(argv)
    config = load_config(root=ROOT)
    logs = config.get("published_logs")
    if not logs or not resolve(logs, ROOT).exists():
        print("no published search logs (config published_logs)", file=sys.stderr)
        return 2
    generations = pd.read_csv(resolve(logs, ROOT).parent / "search_generations.csv.gz")
    results = resolve(a.results, ROOT)
    names = a.conditions or [c for c in config["run"] if c in config["conditions"]]
    table = pd.concat([compare(results, load_condition(config, n, results), generations) for n in names],
                      ignore_index=True)
    with pd.option_context("display.width", 200, "display.max_rows", 500):
        print(table.round({"mean_f": 0, "best_f": 0, "walking": 3, "published_mean_f": 0,
                           "published_best_f": 0}).to_string(index=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())
