"""Which step size the published doubled-delay search reset to at its later targets.

    python benchmarks/reset_sigma_probe.py [--generations 20] [--sigmas 0.045 0.1] [--json FILE]
        [--transitions CHAIN@COMMIT ...]

docs/protocol.md §1 resets σ to σ0 at each new target of a chain (mean and covariance kept,
:func:`reflexlib.search.carry_over`). The doubled delay's chains search from σ0 = 0.045, estimated
from the published chains' first targets (docs/sigma0_double_delay.md); whether the published run
also reset to that smaller step at its later targets is for their mean f after each reset to say.

For each transition (a chain folder of ``results/double_delay/chains`` at a commit whose checkpoint
is in the last generations of a target), this copies the chain as committed, replays it to the
end of that target (the replayed best f must equal the committed log's bit for bit), and from the
search it carries over runs the next target's first GENERATIONS generations once for each σ0 of
SIGMAS: the same sampling seed and trial noise as the chain, only the reset's σ differs. The run
at the chain's own σ0 must again equal the committed log where it has those generations. Per run
it reports the *reset jump*: the mean of the population's mean f over generations 0–4 and 5–19 of
the new target, less its mean over the last 50 generations of the old one; and the same for the
published chain of the same dataset, direction and targets (``search_generations.csv.gz`` beside
the config's ``published_logs``). The normal condition, whose chains and the published ones both
reset to σ0 = 0.1, is the yardstick: its jumps are printed from the committed logs alone.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))
from reflexlib.physics.trial import evaluate  # noqa: E402
from reflexlib.search import ask_in_bounds, carry_over, noise_seed  # noqa: E402
from reflexlib.search.sampler import _es_seed  # noqa: E402
from reflexlib.study import load_condition, load_config  # noqa: E402
from reflexlib.study.paths import resolve  # noqa: E402
from transition_replay import replay_to_target_end  # noqa: E402

CONDITION = "double_delay"
#: chain folder @ commit: a committed checkpoint in the last generations of a target (found with
#: ``git log`` over the chains' checkpoint.pkl; the replay to the target's end is short)
TRANSITIONS = ("seed2_up@6964ea7", "seed2_up@dbc2e39", "seed2_down@6964ea7", "seed2_down@dbc2e39",
               "seed1_down@e7c2406", "seed3_up@acc2c32")
WINDOWS = ((0, 5), (5, 20))
BEFORE = 50


def jumps(before: pd.Series, after: pd.Series) -> dict:
    """The reset jump per window of :data:`WINDOWS` (mean f after, less the last BEFORE before)."""
    base = float(before.iloc[-BEFORE:].mean())
    return {f"jump_{a}_{b - 1}": float(after.iloc[a:b].mean()) - base for a, b in WINDOWS
            if len(after) >= b}


def run_target(es, S, target: float, generations: int) -> pd.DataFrame:
    """``generations`` generations of a chain's search ``es`` at ``target`` (k > 0: no injected
    start), trial noise as the chain's (reflexlib.search.chain)."""
    rows = []
    for gen in range(generations):
        X = ask_in_bounds(es)[0]
        res = [evaluate(x, target, setup=S.setup, noise_seed=noise_seed(S.seed, target, gen, i))
               for i, x in enumerate(X)]
        f = [r.cost for r in res]
        es.tell(X, f, check_points=False)
        rows.append(dict(generation=gen, best_f=float(np.min(f)), mean_f=float(np.mean(f)),
                         walking=float(np.mean([r.walked for r in res])), sigma=float(es.sigma)))
    return pd.DataFrame(rows)


def published(gens: pd.DataFrame, cond, dataset: int, chain: str, target: float) -> pd.Series:
    p = gens[(gens.condition == cond.name) & (gens.dataset == dataset) & (gens.chain == chain)
             & np.isclose(gens.target, round(target / cond.target_scale, 3))]
    return p.sort_values("generation").mean_f.reset_index(drop=True)


def probe(spec: str, cond, gens, generations: int, sigmas) -> list[dict]:
    folder, commit = spec.split("@")
    seed, chain = folder.removeprefix("seed").split("_")
    dataset = next((r.dataset for r in cond.replaced if (r.seed, r.chain) == (int(seed), chain)), int(seed))
    S = cond.chain_settings(int(seed), chain)
    log = pd.read_csv(ROOT / f"results/{cond.name}/chains/{folder}/convergence.csv")
    state, k, gen0 = replay_to_target_end(S, folder, commit, cond.name)
    old_v, new_v = S.targets[k], S.targets[k + 1]
    mine = pd.DataFrame(state["convergence"])
    sel = lambda d, v: d[np.isclose(d.target, v)]          # noqa: E731
    replay_equal = bool(np.array_equal(sel(mine, old_v).best_f.to_numpy()[gen0:],
                                       sel(log, old_v).best_f.to_numpy()[gen0:]))
    before = sel(log, old_v).mean_f.reset_index(drop=True)
    committed_after = sel(log, new_v).reset_index(drop=True)
    pub_before, pub_after = (published(gens, cond, dataset, chain, v) for v in (old_v, new_v))
    rows = []
    for sigma0 in sigmas:
        es = carry_over(state["es"], dataclasses.replace(S, sigma0=sigma0), _es_seed(S, k + 1))
        run = run_target(es, S, new_v, generations)
        n = min(len(run), len(committed_after))
        equal = (bool(np.array_equal(run.best_f.to_numpy()[:n], committed_after.best_f.to_numpy()[:n]))
                 if np.isclose(sigma0, S.sigma0) and n else None)
        rows.append(dict(chain=folder, commit=commit, dataset=dataset, old_target=old_v, new_target=new_v,
                         replay_equal_to_committed_log=replay_equal, sigma0=sigma0,
                         equal_to_committed_log=equal, compared_generations=n if equal is not None else 0,
                         walking=float(run.walking.mean()), **jumps(before, run.mean_f),
                         **{f"published_{k_}": v for k_, v in jumps(pub_before, pub_after).items()}))
        print(rows[-1], flush=True)
    return rows


def yardstick(cfg, gens) -> pd.DataFrame:
    """The normal condition's reset jumps, ours and the published, from the committed logs."""
    cond, rows = load_condition(cfg, "normal"), []
    for d in cond.seeds:
        for chain, folder in cond.chain_folders(d).items():
            log = pd.read_csv(ROOT / f"results/normal/chains/{folder}/convergence.csv")
            ts = list(dict.fromkeys(log.target))
            for a, b in zip(ts, ts[1:]):
                g0, g1 = (log[np.isclose(log.target, v)].mean_f.reset_index(drop=True) for v in (a, b))
                if log[np.isclose(log.target, a)].walking.iloc[-BEFORE:].sum() == 0:
                    continue                                       # a chain that lost walking
                p0, p1 = (published(gens, cond, d, chain, v) for v in (a, b))
                rows.append(dict(dataset=d, chain=chain, old_target=a, new_target=b, **jumps(g0, g1),
                                 **{f"published_{k}": v for k, v in jumps(p0, p1).items()}))
    return pd.DataFrame(rows)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--generations", type=int, default=20)
    ap.add_argument("--sigmas", type=float, nargs="+", default=[0.045, 0.1])
    ap.add_argument("--transitions", nargs="+", default=list(TRANSITIONS))
    ap.add_argument("--json")
    a = ap.parse_args(argv)
    cfg = load_config(root=ROOT)
    gens = pd.read_csv(resolve(cfg["published_logs"], ROOT).parent / "search_generations.csv.gz")
    cond = load_condition(cfg, CONDITION, results=ROOT / cfg["results"])
    rows = [r for spec in a.transitions for r in probe(spec, cond, gens, a.generations, a.sigmas)]
    df = pd.DataFrame(rows)
    yard = yardstick(cfg, gens)
    cols = [c for c in df.columns if c.startswith(("jump", "published_jump"))]
    pd.set_option("display.width", 250)
    pd.set_option("display.max_columns", 30)
    print(df.round(3).to_string())
    print("\nmedian reset jump by sigma0 (double delay; published beside):")
    print(df.groupby("sigma0")[cols].median().round(0).to_string())
    print("\nthe normal condition's reset jumps (sigma0 = 0.1 in both runs), median:")
    print(yard[[c for c in yard.columns if "jump" in c]].median().round(0).to_string())
    if a.json:
        Path(a.json).write_text(json.dumps(dict(
            transitions=rows, normal_yardstick=yard.to_dict("records"),
            median_by_sigma0=df.groupby("sigma0")[cols].median().reset_index().to_dict("records"),
            normal_median=yard[[c for c in yard.columns if "jump" in c]].median().to_dict()), indent=1) + "\n")


if __name__ == "__main__":
    main()
