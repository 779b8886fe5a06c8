"""Which initial step size σ0 did the doubled-delay condition's published chains start with?

    nice -n 5 python benchmarks/sigma0_probe.py [--sigma0 0.03 0.045 0.06] [--seeds 1 2]
        [--directions up] [--generations 50] [--workers 1] [--json FILE] [--append]

The published doubled-delay chains (Fig 18b; every sensory delay doubled) start from the same
start mean, bounds and covariance shape diag(0.2·|m|) as the study's, but their first walkers lie
closer to the start mean than a draw at σ0 = 0.1 reaches (docs/controller.md, "The doubled-delay
search's smaller initial step": σ0 ≈ 0.035–0.06). This runs the study's own chain code,
:func:`reflexlib.search.run_chain`, with the
settings the workflow gives the double_delay chains (:func:`reflexlib.study.condition` of
config.yaml, ``Condition.chain_settings``), overriding only σ0 and cutting the chain to its first
target (1.3 m/s up, 1.2 m/s down) and GENERATIONS generations, in a scratch folder. Injection of
the start gait, rejection sampling in the bounds, noise seeds and sampling seeds are the chain's.

For each σ0 and each (direction, seed) it records, from the chain's ``convergence.csv``, per
generation the mean f, the best f so far and the walking fraction of the counted trials, and σ;
the first-walker generation (0-based, the first generation whose best f so far is below 0, as the
published logs count it; and the first generation with a walking trial); the walking fraction of
the target's trials; the mean f over generations 0–24 and 25–49. The same numbers come from the
published logs (the config's ``published_logs``, ``search_targets.csv``, and
``search_generations.csv.gz`` beside it: the double_delay chains of datasets 1 and 2, same
direction, first target), and each run is compared with them by the difference of those window
means and the RMS difference of the per-generation mean-f curves (raw, and in 5-generation blocks,
which take out most of the sampling noise of a 20-trial mean). The σ0 whose up runs are closest to
the published chains in the blocked RMS (mean over runs and over the two published chains) is the
estimate. The measurement and what it shows: docs/sigma0_double_delay.md.

A run with the σ0 and seed of a chain the study ran (``results/double_delay/chains/`` or one kept
under ``results/double_delay/superseded/``, read only) is checked against it: the generations both
have must be the same numbers (mean f, walking fraction, σ), bit for bit.

With ``--append`` the runs are added to those already in the JSON (a run of the same σ0,
direction and seed is replaced), so a probe can be run in parts; the comparison, the checks and
the choice are made again over all runs (``--append --sigma0`` with no value runs nothing and only
does that).
"""
from __future__ import annotations

import argparse
import dataclasses
import datetime
import json
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from reflexlib.study.paths import resolve  # noqa: E402
from reflexlib.search import ChainSettings, counted_trials, run_chain, walking_trials  # noqa: E402
from reflexlib.study import condition, load_config  # noqa: E402

CONDITION = "double_delay"
WINDOWS = ((0, 25), (25, 50))
BLOCK = 5


def chain_settings(direction: str, seed: int, sigma0: float, generations: int) -> ChainSettings:
    """The workflow's double_delay chain (config.yaml, validated) at its first target only, with
    ``generations`` generations and step size ``sigma0``; everything else as the study runs it."""
    S = condition(load_config(root=ROOT), CONDITION).chain_settings(seed, direction)
    return dataclasses.replace(S, targets=S.targets[:1], generations=generations, sigma0=sigma0)


def window_means(mean_f) -> dict:
    m = np.asarray(mean_f, float)
    return {f"mean_f_{a}_{b - 1}": (float(m[a:b].mean()) if len(m) >= b else None) for a, b in WINDOWS}


def blocks(x, n: int) -> np.ndarray:
    x = np.asarray(x, float)[: len(x) // n * n]
    return x.reshape(-1, n).mean(axis=1)


def rms(a, b, block: int = 1) -> float:
    n = min(len(a), len(b))
    a, b = blocks(a[:n], block), blocks(b[:n], block)
    return float(np.sqrt(np.mean((a - b) ** 2)))


def first_below_zero(best_so_far) -> int | None:
    idx = np.flatnonzero(np.asarray(best_so_far) < 0)
    return int(idx[0]) if len(idx) else None


def published_chains(direction: str, target: float, generations: int) -> list:
    """The published double_delay chains of ``direction`` at their first target ``target``."""
    logs = resolve(load_config(root=ROOT)["published_logs"])
    gens = pd.read_csv(logs.parent / "search_generations.csv.gz")
    targets = pd.read_csv(logs)
    out = []
    for ds in sorted(gens[gens.condition == CONDITION].dataset.unique()):
        g = gens[(gens.condition == CONDITION) & (gens.dataset == ds) & (gens.chain == direction)
                 & np.isclose(gens.target, target)].sort_values("generation")
        t = targets[(targets.condition == CONDITION) & (targets.dataset == ds)
                    & (targets.chain == direction) & np.isclose(targets.target, target)].iloc[0]
        mean_f = g.mean_f.to_numpy()
        best = g.best_f_so_far.to_numpy()
        out.append(dict(dataset=int(ds), direction=direction, target=float(target),
                        folder=str(t.folder), generations_logged=int(len(g)),
                        first_walker_generation=first_below_zero(best),
                        first_walker_generation_logged=(None if pd.isna(t.first_walker_generation)
                                                        else int(t.first_walker_generation)),
                        walking_fraction_all=float(t.walking_fraction),
                        **window_means(mean_f),
                        mean_f=[float(v) for v in mean_f[:generations]],
                        best_f_so_far=[float(v) for v in best[:generations]]))
    return out


def study_chain_check(run: dict) -> dict | None:
    """The run against the study's chain of its σ0, seed and direction, where there is one (in
    ``chains/`` or kept under ``superseded/``): the generations both have, compared bit for bit."""
    S = chain_settings(run["direction"], run["seed"], run["sigma0"], run["generations"])
    mine = S.identity()
    keys = [k for k in mine if k not in ("targets", "generations")]
    base = ROOT / "results" / CONDITION
    for folder in [base / "chains" / f"seed{S.seed}_{S.chain}",
                   *sorted(base.glob(f"superseded/*/seed{S.seed}_{S.chain}"))]:
        if not (folder / "settings.json").exists() or not (folder / "convergence.csv").exists():
            continue
        theirs = json.loads((folder / "settings.json").read_text())
        if any(theirs.get(k) != mine[k] for k in keys) or theirs["targets"][0] != S.targets[0]:
            continue
        ref = pd.read_csv(folder / "convergence.csv")
        ref = ref[np.isclose(ref.target, S.targets[0])]
        n = min(len(ref), len(run["mean_f"]))
        if n == 0:
            continue
        same = all(np.array_equal(ref[c].to_numpy()[:n], np.asarray(run[c][:n]))
                   for c in ("mean_f", "walking", "sigma"))
        return dict(chain=str(folder.relative_to(ROOT)), generations_compared=int(n), equal=bool(same))
    return None


def run_one(direction: str, seed: int, sigma0: float, generations: int, workers: int,
            scratch: Path) -> dict:
    S = chain_settings(direction, seed, sigma0, generations)
    out = scratch / f"sigma{sigma0:g}_seed{seed}_{direction}"
    t0 = time.time()
    run_chain(S, out, workers=workers, progress_every=10)
    wall = time.time() - t0
    conv = pd.read_csv(out / "convergence.csv")
    counted, walking = counted_trials(conv, S.popsize), np.round(walking_trials(conv, S.popsize))
    best_so_far = np.minimum.accumulate(conv["best_f"].to_numpy())
    walked = np.flatnonzero(walking > 0)
    return dict(sigma0=sigma0, direction=direction, seed=seed, target=S.targets[0],
                generations=generations, popsize=S.popsize, trials_counted=int(counted.sum()),
                walking_samples=int(walking.sum()),
                walking_fraction=float(walking.sum() / counted.sum()),
                first_walker_generation=first_below_zero(best_so_far),
                first_walking_generation=int(walked[0]) if len(walked) else None,
                end_sigma=float(conv["sigma"].iloc[-1]),
                **window_means(conv["mean_f"]),
                mean_f=[float(v) for v in conv["mean_f"]],
                best_f_so_far=[float(v) for v in best_so_far],
                walking=[float(v) for v in conv["walking"]],
                sigma=[float(v) for v in conv["sigma"]],
                control_steps=int(conv["steps"].sum()), wall_seconds=round(wall, 1))


def compare(run: dict, pub: list) -> dict:
    """A run against the published chains of its direction: per chain and against their mean."""
    curves = {f"dataset{p['dataset']}": np.asarray(p["mean_f"]) for p in pub}
    curves["published_mean"] = np.mean([np.asarray(p["mean_f"]) for p in pub], axis=0)
    m = np.asarray(run["mean_f"])
    res = {}
    for name, c in curves.items():
        res[name] = dict(rms=rms(m, c), rms_blocks=rms(m, c, BLOCK),
                         **{f"d_{k}": (run[k] - float(np.mean(c[a:b])) if run[k] is not None else None)
                            for k, (a, b) in zip(window_means(m), WINDOWS)})
    res["score"] = float(np.mean([res[f"dataset{p['dataset']}"]["rms_blocks"] for p in pub]))
    return res


def _mean(values) -> float | None:
    values = [v for v in values if v is not None]
    return float(np.mean(values)) if values else None


def _f(v) -> str:
    return "–" if v is None else f"{v:.0f}"


def summarise(runs: list, published: dict) -> tuple[list, dict | None]:
    rows = []
    for s, d in sorted({(r["sigma0"], r["direction"]) for r in runs}):
        g = [r for r in runs if (r["sigma0"], r["direction"]) == (s, d)]
        rows.append(dict(sigma0=float(s), direction=d, seeds=[int(r["seed"]) for r in g],
                         mean_f_0_24=_mean([r["mean_f_0_24"] for r in g]),
                         mean_f_25_49=_mean([r["mean_f_25_49"] for r in g]),
                         first_walker_generation=[r["first_walker_generation"] for r in g],
                         walking_fraction=float(np.mean([r["walking_fraction"] for r in g])),
                         end_sigma=float(np.mean([r["end_sigma"] for r in g])),
                         rms_blocks=float(np.mean([r["vs_published"]["score"] for r in g])),
                         rms=float(np.mean([np.mean([r["vs_published"][k]["rms"]
                                                     for k in r["vs_published"] if k.startswith("dataset")])
                                            for r in g]))))
    up = [r for r in rows if r["direction"] == "up"] or rows
    chosen = min(up, key=lambda r: r["rms_blocks"]) if up else None
    return rows, chosen


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sigma0", type=float, nargs="*", default=[0.03, 0.045, 0.06])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--directions", nargs="+", default=["up"], choices=["up", "down"])
    ap.add_argument("--generations", type=int, default=50)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--json", default=str(ROOT / "results" / "benchmarks" / "sigma0_double_delay.json"))
    ap.add_argument("--append", action="store_true",
                    help="add to the runs already in the JSON (same σ0, direction, seed: replaced)")
    a = ap.parse_args(argv)
    path = Path(a.json)
    old = json.loads(path.read_text()) if a.append and path.exists() else {}
    runs = {(r["sigma0"], r["direction"], r["seed"]): r for r in old.get("runs", [])}
    published = dict(old.get("published", {}))
    for d in sorted(set(a.directions) | {r["direction"] for r in runs.values()}):
        first = chain_settings(d, 1, 0.1, a.generations).targets[0]
        published[d] = published_chains(d, first, max(a.generations, 50))
    with tempfile.TemporaryDirectory(prefix="sigma0_probe_") as tmp:
        for s in a.sigma0:
            for d in a.directions:
                for seed in a.seeds:
                    r = run_one(d, seed, s, a.generations, a.workers, Path(tmp))
                    runs[(s, d, seed)] = r
                    print(f"σ0 {s:g} {d} seed {seed}: mean f {_f(r['mean_f_0_24'])} (0-24) "
                          f"{_f(r['mean_f_25_49'])} (25-49), first walker gen {r['first_walker_generation']}, walking "
                          f"{r['walking_fraction']:.1%}, σ end {r['end_sigma']:.4f}, "
                          f"{r['wall_seconds']:.0f} s", flush=True)
    runs = [runs[k] for k in sorted(runs)]
    for r in runs:
        r["vs_published"] = compare(r, published[r["direction"]])
        r["same_as_study_chain"] = study_chain_check(r)
    rows, chosen = summarise(runs, published)
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    S = chain_settings("up", 1, 0.1, a.generations)
    ident = S.identity()
    ident.pop("start_mean")
    res = dict(
        what="σ0 of the double_delay chains from the published search logs: first target, "
             "first generations, per-generation mean f against the published chains",
        commands=old.get("commands", []) + ["nice -n 5 python benchmarks/sigma0_probe.py " + " ".join(
            argv if argv is not None else sys.argv[1:])],
        measured=dict(first=old.get("measured", {}).get("first", now), last=now,
                      host=platform.node(), python=platform.python_version()),
        chain_settings_up_seed1=ident, windows=[list(w) for w in WINDOWS], block=BLOCK,
        choice_rule="smallest mean (over runs and the two published chains) RMS difference of the "
                    f"{BLOCK}-generation block means of mean f, up chains",
        chosen=chosen, summary=rows, published=published, runs=runs)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(res, indent=1) + "\n")
    for r in rows:
        print(f"σ0 {r['sigma0']:g} {r['direction']}: mean f {_f(r['mean_f_0_24'])} / "
              f"{_f(r['mean_f_25_49'])}, first walker {r['first_walker_generation']}, walking "
              f"{r['walking_fraction']:.1%}, RMS {r['rms']:.0f}, blocked RMS {r['rms_blocks']:.0f}")
    for d, pub in published.items():
        for p in pub:
            print(f"published {d} dataset {p['dataset']}: mean f {p['mean_f_0_24']:.0f} / "
                  f"{p['mean_f_25_49']:.0f}, first walker {p['first_walker_generation']}, walking "
                  f"{p['walking_fraction_all']:.1%} (all 300 generations)")
    if chosen:
        print(f"chosen σ0 {chosen['sigma0']:g}")


if __name__ == "__main__":
    main()
