"""Benchmark: two versions of the code side by side, interleaved, on a shared machine.

    git archive <old commit> reflexlib | tar -x -C /tmp/old      # a tree holding reflexlib/
    git archive <new commit> reflexlib | tar -x -C /tmp/new
    python benchmarks/compare_code.py /tmp/old /tmp/new [--pairs 8] [--repeats 5] [--modulator CSV]

Each side runs in processes of its own (PYTHONPATH = the tree, a numba cache of its own), old and
new alternating (old new, new old, ...) for ``pairs`` pairs. Each process times, ``repeats``
times in turn, the pieces of ``reflexlib bench`` (reflexlib/physics/bench.py): (a') the replay
floor, the trial's 20,000 ``mj_step`` calls open loop, and (b) one full 5000-step trial of the
reference gait; then a generated gait of ``--modulator`` at 1.25 m/s and a noisy trial of the
start mean at 1.3 m/s (as in a search). It keeps the median wall time and the median CPU time of
the process (``time.process_time``, which the other jobs of a loaded machine disturb less), and
each one's median ratio to the replay floor of the same repeat. The table gives, per measure, the
median over the old processes, over the new ones, their ratio and the median of the pairs' ratios.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MODULATOR = ROOT / "results" / "quick" / "normal" / "modulators" / "seed1_A1.csv"

#: One side's measurements, run in a process of its own with the tree on PYTHONPATH.
ONE_SIDE = r'''
import json, statistics, sys, time
import reflexlib
from reflexlib.physics import bench as B, params as P
from reflexlib.physics.trial import Setup, evaluate, walker_for
from reflexlib.modulator.gait import generated_gait
from reflexlib.modulator.pwls import Modulator

repeats, modulator = int(sys.argv[1]), Modulator.read_csv(sys.argv[2])
w = walker_for("normal", (4, 2, 1))
controls = B.recorded_controls(w)


def replay():
    w.reset(P.REFERENCE_GAIT)
    B._replay(w.model._address, w.data._address, w.data.ctrl, controls)


def trial():
    r = evaluate(P.REFERENCE_GAIT, 1.25)
    assert r.walked and r.steps == 5000


runs = {"replay": replay, "trial": trial, "gait": lambda: generated_gait(modulator, 1.25),
        "noisy": lambda: evaluate(P.START_MEAN, 1.3, setup=Setup(), noise_seed=7)}
for f in runs.values():                     # compile or load the numba cache
    f()
wall, cpu = {k: [] for k in runs}, {k: [] for k in runs}
for _ in range(repeats):
    for k, f in runs.items():
        c, t = time.process_time(), time.perf_counter()
        f()
        wall[k].append(time.perf_counter() - t)
        cpu[k].append(time.process_time() - c)
med = statistics.median
out = {"tree": reflexlib.__file__}
for k in runs:
    out[k], out[k + "_cpu"] = med(wall[k]), med(cpu[k])
for k in ("trial", "gait", "noisy"):
    out[k + "/replay"] = med([b / a for a, b in zip(wall["replay"], wall[k])])
    out[k + "/replay_cpu"] = med([b / a for a, b in zip(cpu["replay"], cpu[k])])
print(json.dumps(out))
'''


def one_side(tree: Path, repeats: int, modulator: Path, cache: Path) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree), NUMBA_CACHE_DIR=str(cache))
    r = subprocess.run([sys.executable, "-c", ONE_SIDE, str(repeats), str(modulator)], env=env,
                       cwd=tempfile.gettempdir(), capture_output=True, text=True)
    if r.returncode:
        raise SystemExit(f"the run of {tree} failed:\n{r.stderr}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old", type=Path, help="a directory holding the old reflexlib/")
    ap.add_argument("new", type=Path, help="a directory holding the new reflexlib/")
    ap.add_argument("--pairs", type=int, default=8)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--modulator", type=Path, default=MODULATOR)
    a = ap.parse_args(argv)
    # the sides run from a temporary directory: a relative tree would put the wrong folder on PYTHONPATH
    a.old, a.new = a.old.resolve(), a.new.resolve()
    for tree in (a.old, a.new):
        if not (tree / "reflexlib" / "__init__.py").is_file():
            ap.error(f"{tree} holds no reflexlib/")
    caches = tempfile.mkdtemp(prefix="compare-code-numba-")
    res = {"old": [], "new": []}
    for k in range(a.pairs):
        for side in (("old", "new") if k % 2 == 0 else ("new", "old")):
            tree = a.old if side == "old" else a.new
            r = one_side(tree.resolve(), a.repeats, a.modulator.resolve(), Path(caches) / side)
            res[side].append(r)
            print(k, side, {m: round(v, 4) for m, v in r.items() if m != "tree"}, flush=True)
    med = statistics.median
    print(f"old: {res['old'][0]['tree']}\nnew: {res['new'][0]['tree']}")
    print(f"{a.pairs} pairs, {a.repeats} repeats per process")
    print("| measure | old median | new median | new/old | median of paired ratios |")
    print("|---|---|---|---|---|")
    for m in (m for m in res["old"][0] if m != "tree"):
        o, n = [r[m] for r in res["old"]], [r[m] for r in res["new"]]
        print(f"| {m} | {med(o):.4f} | {med(n):.4f} | {med(n) / med(o):.4f} | "
              f"{med([y / x for x, y in zip(o, n)]):.4f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
