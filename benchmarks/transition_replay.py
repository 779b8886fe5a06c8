"""What a chain's search meets at a target change (seed 1 down of the normal condition lost walking at 0.8 m/s).

    python benchmarks/transition_replay.py --chain seed1_down --commit 3ae0240 [--draws 100]
        [--json FILE]

Copies the chain folder ``results/normal/chains/CHAIN`` as it was at COMMIT (a checkpoint in the
chain's last target before the change) into a scratch folder and runs it to the end of that
target, checking that the replayed generations' best f equal the committed convergence log's bit
for bit. Then, from the search the chain carries over to the next target (docs/protocol.md §1: mean
and covariance kept, σ reset to σ0, :func:`reflexlib.search.carry_over`), it counts walkers of:

* the carried mean at the old and the new target (10 noise seeds each);
* the λ candidates of the next target's first generation, drawn as the chain drew them, at the
  new target and at the old one;
* λ candidates at the old step size instead of σ0, at the new target;
* DRAWS candidates at σ0 with other sampling seeds, at the new target, and DRAWS around the start
  mean at σ0 at the chain's first target (the first generations of a chain, without the injected
  start gait that carries them).

The physics is the chain's (its settings from config.yaml, its noise seeds); only the sampling
seeds of the extra draws are new.
"""
from __future__ import annotations

import argparse
import json
import pickle
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from reflexlib.search import ask_in_bounds, carry_over, new_strategy, noise_seed, run_chain  # noqa: E402
from reflexlib.search.sampler import _es_seed  # noqa: E402
from reflexlib.study import condition, load_config  # noqa: E402
from reflexlib.physics.trial import evaluate  # noqa: E402


def settings_of(chain: str):
    seed, direction = chain.removeprefix("seed").split("_")
    return condition(load_config(root=ROOT), "normal").chain_settings(int(seed), direction)


def checkout(chain: str, commit: str, out: Path, condition: str = "normal") -> None:
    """The chain folder's committed files at ``commit``, written under ``out``."""
    prefix = f"results/{condition}/chains/{chain}/"
    names = subprocess.run(["git", "ls-tree", "-r", "--name-only", commit, prefix], cwd=ROOT,
                           check=True, capture_output=True, text=True).stdout.split()
    for name in names:
        dest = out / name.removeprefix(prefix)
        dest.parent.mkdir(parents=True, exist_ok=True)
        dest.write_bytes(subprocess.run(["git", "show", f"{commit}:{name}"], cwd=ROOT, check=True,
                                        capture_output=True).stdout)


class _StopAtTargetEnd:
    """A progress stream that stops the chain after the last generation of its target."""

    def __init__(self, target: float, generations: int):
        self.mark = f"target {target:.2f} gen {generations:3d}/{generations}"

    def write(self, s):
        if self.mark in s:
            raise KeyboardInterrupt

    def flush(self):
        pass


def replay_to_target_end(S, chain: str, commit: str, condition: str = "normal") -> tuple[dict, int, int]:
    """The chain folder ``chain`` of ``condition`` as committed at ``commit``, run in a scratch
    folder (settings ``S``) to the end of the target its checkpoint is in: (the state then, that
    target's index k, the checkpoint's generation gen0)."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / chain
        checkout(chain, commit, out, condition)
        start = pickle.loads((out / "checkpoint.pkl").read_bytes())
        k, gen0 = start["k"], start["gen"]
        try:
            run_chain(S, out, workers=1, stream=_StopAtTargetEnd(S.targets[k], S.generations))
        except KeyboardInterrupt:
            pass
        state = pickle.loads((out / "checkpoint.pkl").read_bytes())
    assert (state["k"], state["gen"]) == (k, S.generations), (state["k"], state["gen"])
    return state, k, gen0


def walkers(X, v, setup, seed, gen=0) -> dict:
    r = [evaluate(x, v, setup=setup, noise_seed=noise_seed(seed, v, gen, i)) for i, x in enumerate(X)]
    walked = [t.walked for t in r]
    return dict(n=len(r), walking=int(sum(walked)), steps_mean=float(np.mean([t.steps for t in r])),
                speed=float(np.mean([t.speed for t in r if t.walked])) if any(walked) else None)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--chain", default="seed1_down")
    ap.add_argument("--commit", default="3ae0240")
    ap.add_argument("--draws", type=int, default=100)
    ap.add_argument("--json")
    a = ap.parse_args(argv)
    S = settings_of(a.chain)
    state, k, gen0 = replay_to_target_end(S, a.chain, a.commit)
    old_v, new_v = S.targets[k], S.targets[k + 1]
    # the replayed generations gen0 .. G-1 against the committed log's, bit for bit
    mine = pd.DataFrame(state["convergence"])
    ref = pd.read_csv(ROOT / f"results/normal/chains/{a.chain}/convergence.csv")
    mine, ref = ([d.best_f[np.isclose(d.target, old_v) & (d.generation >= gen0)].to_numpy()]
                 for d in (mine, ref))
    same = bool(np.array_equal(mine[0], ref[0]))
    old = state["es"]
    m = np.array(old.mean)
    res = dict(chain=a.chain, commit=a.commit, old_target=old_v, new_target=new_v,
               replay_equal_to_committed_log=same, generations_replayed=S.generations - gen0,
               end_sigma=float(old.sigma), sigma0=S.sigma0)
    res["mean at old target"] = walkers([m] * 10, old_v, S.setup, S.seed)
    res["mean at new target"] = walkers([m] * 10, new_v, S.setup, S.seed)
    X = ask_in_bounds(carry_over(old, S, _es_seed(S, k + 1)))[0]
    res["first generation at new target (sigma0)"] = walkers(X, new_v, S.setup, S.seed)
    res["the same draws at old target"] = walkers(X, old_v, S.setup, S.seed)
    es = carry_over(old, S, _es_seed(S, k + 1))
    es.sigma = old.sigma
    res["draws at the old sigma, new target"] = walkers(ask_in_bounds(es)[0], new_v, S.setup, S.seed)
    extra = {"sigma0 draws at new target, other seeds": lambda sd: carry_over(old, S, sd),
             "sigma0 draws around the start mean, first target": lambda sd: new_strategy(S.setup.start_mean, S, sd)}
    for label, make in extra.items():
        v = new_v if "new target" in label else S.targets[0]
        X = []
        while len(X) < a.draws:
            X += ask_in_bounds(make(1000 + len(X)))[0]
        res[label] = walkers(X[:a.draws], v, S.setup, 99)
    for key, val in res.items():
        print(f"{key}: {val}")
    if a.json:
        Path(a.json).write_text(json.dumps(res, indent=1) + "\n")


if __name__ == "__main__":
    main()
