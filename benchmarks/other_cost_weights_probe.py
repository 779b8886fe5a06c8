"""Which cost weights did the published "other cost" search use?

    nice -n 5 python benchmarks/other_cost_weights_probe.py [--seeds 1 2 3 4] [--json FILE]

The paper's text gives the other-cost condition (Fig 18c) as α_c = 2500, α_v = 5, α_t = 0
(docs/objective.md, "Cost function f"). Its published search logs (``search_generations.csv.gz``
beside the config's ``published_logs``) let the weights be checked without any search: every chain
starts from the normal start gait, so its first walkers lie close to that gait and score a little
worse than it (in the normal condition 45-190 above the start's f). This evaluates the start gait
(noise off and with noise seeds SEEDS, the chains' noise) at the first targets under

* the normal weights (5000, 5, 1), the yardstick;
* the paper's other-cost weights (2500, 5, 0);
* α_c halved with the torso term kept (2500, 5, 1),

and sets each beside the published chains' first walkers near the start: the best f so far in
the first generation where it is below WALKER (f of a trial that walked its 25 s with a fair
gait), for the normal and the other-cost chains of every dataset. docs/known_differences.md,
"Other cost weights", has the result.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from reflexlib.physics import params as P  # noqa: E402
from reflexlib.physics.trial import Setup, evaluate  # noqa: E402
from reflexlib.study import load_config  # noqa: E402
from reflexlib.study.paths import resolve  # noqa: E402

#: (name, (alpha_c, alpha_v, alpha_t))
WEIGHTS = (("normal", (5000.0, 5.0, 1.0)), ("paper other cost", (2500.0, 5.0, 0.0)),
           ("alpha_c halved, torso kept", (2500.0, 5.0, 1.0)))
#: the first targets of the down and up chains (m/s)
FIRST = {"down": 1.2, "up": 1.3}
WALKER = -2000.0


def published_first_walkers(logs: Path) -> pd.DataFrame:
    """Each published normal and other-cost chain's first walker near the start: the best f so far
    of the first generation where it is below WALKER, with that generation."""
    g = pd.read_csv(logs)
    rows = []
    for (cond, ds, chain), c in g[g.condition.isin(["normal", "other_cost"])].groupby(
            ["condition", "dataset", "chain"]):
        c = c[np.isclose(c.target, FIRST[chain])].sort_values("generation")
        first = c[c.best_f_so_far < WALKER].iloc[0]
        rows.append(dict(condition=cond, dataset=int(ds), chain=chain,
                         generation=int(first.generation), best_f=float(first.best_f_so_far)))
    return pd.DataFrame(rows)


def start_costs(seeds) -> pd.DataFrame:
    rows = []
    for name, (ac, av, at) in WEIGHTS:
        setup = Setup.named("normal", alpha_c=ac, alpha_v=av, alpha_t=at)
        for chain, v in FIRST.items():
            fs = [evaluate(P.START_MEAN, v, setup=setup, noise_seed=k).cost for k in [None, *seeds]]
            rows.append(dict(weights=name, alpha_c=ac, alpha_v=av, alpha_t=at, chain=chain, target=v,
                             f_noise_free=fs[0], f_noisy_median=float(np.median(fs[1:]))))
    return pd.DataFrame(rows)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4])
    ap.add_argument("--logs", type=Path, help="the published search_generations.csv.gz (default: "
                    "beside the config's published_logs)")
    ap.add_argument("--json", type=Path, default=ROOT / "results" / "benchmarks" / "other_cost_weights.json")
    a = ap.parse_args(argv)
    if a.logs is None:
        a.logs = resolve(load_config(root=ROOT)["published_logs"]).parent / "search_generations.csv.gz"
    if not a.logs.exists():
        print(f"no published search logs at {a.logs}", file=sys.stderr)
        return 2
    pub, start = published_first_walkers(a.logs), start_costs(a.seeds)
    print(f"published chains, the first best f so far below {WALKER:g}:")
    print(pub.to_string(index=False))
    print("\nthe start gait (noise off; median over noise seeds", a.seeds, "):")
    print(start.to_string(index=False))
    # the gap of the published first walkers above the start's f, per weights and chain
    gaps = []
    for _, s in start.iterrows():
        cond = "normal" if s.weights == "normal" else "other_cost"
        for _, p in pub[(pub.condition == cond) & (pub.chain == s.chain)].iterrows():
            gaps.append(dict(weights=s.weights, condition=cond, dataset=p.dataset, chain=s.chain,
                             gap=p.best_f - s.f_noisy_median))
    gaps = pd.DataFrame(gaps)
    print("\npublished first walkers minus the start's noisy f:")
    print(gaps.pivot_table(index="weights", columns=["chain", "dataset"], values="gap").round(0).to_string())
    a.json.parent.mkdir(parents=True, exist_ok=True)
    a.json.write_text(json.dumps(dict(walker=WALKER, seeds=a.seeds,
                                      published=pub.to_dict("records"), start=start.to_dict("records"),
                                      gaps=gaps.to_dict("records")), indent=1) + "\n")
    print(f"\nwritten {a.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
