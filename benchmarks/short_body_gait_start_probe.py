"""The short body's generated gaits from the protocol's start target 1.251 and from 0.8 × it.

    python benchmarks/short_body_gait_start_probe.py [--targets 0.7 0.8 0.9 1.0] [--json FILE]

A generated gait walks on the reference gait (the start vector) with the target at the protocol's
start target, then ramps the target from there to v_tar, the parameters following P(target)
(docs/protocol.md §3). The published 1.251 m/s is about the normal reference gait's own speed; the
short body's reference gait walks slower, and its chains search at 0.8 × the logged targets
(docs/short_body_target.md). This fits a provisional modulator (A = 1, degree 6) to the short
body's samples so far (the finished targets of its datasets' chains, as notebook 01 reads them)
and runs its generated gaits at TARGETS twice: from 1.251 and from 0.8 × 1.251 (the config's
``gait_start_target``), with the protocol's retries. It also reports the reference gaits' own
speed (no noise, 1.0 m/s target) for the normal and the short body. Nothing is written to
results/ but the JSON.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from reflexlib.modulator.gait import generated_gait  # noqa: E402
from reflexlib.modulator.pwls import fit_modulator  # noqa: E402
from reflexlib.physics.trial import evaluate  # noqa: E402
from reflexlib.report.datasets import load_dataset  # noqa: E402
from reflexlib.study import condition, load_condition, load_config  # noqa: E402

PAPER_START = 1.251


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--targets", type=float, nargs="+", default=[0.7, 0.8, 0.9, 1.0])
    ap.add_argument("--json")
    a = ap.parse_args(argv)
    cfg = load_config(root=ROOT)
    results = ROOT / cfg["results"]
    cond = load_condition(cfg, "short_body", results=results)
    parts, finished = [], {}
    for d in cond.seeds:
        ds, known = load_dataset(results, cond.name, d, cond.chain_folders(d))
        if ds is not None:
            parts.append(ds)
            finished[d] = "all" if known is None else sorted(f"{c} {t:g}" for c, t in known)
    data = pd.concat(parts, ignore_index=True)
    mod = fit_modulator(data, 1.0, degree=6, M=125)
    out = dict(samples=len(data), speed_range=[float(data.speed.min()), float(data.speed.max())],
               finished_targets=finished, reference_speed={}, gaits=[])
    for name in ("normal", "short_body"):
        c = condition(cfg, name)
        r = evaluate(np.array(c.setup.start_mean, float), 1.0, setup=c.setup)     # noise off
        out["reference_speed"][name] = float(r.speed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # the targets outside the samples' span
        for start in (PAPER_START, round(0.8 * PAPER_START, 4)):
            proto = dataclasses.replace(cond.protocol, start_target=start)
            for v in a.targets:
                g = generated_gait(mod, v, setup=cond.setup, protocol=proto)
                out["gaits"].append(dict(start_target=start, target=v, steady=bool(g.steady),
                                         speed=float(g.speed), cot=float(g.cot), attempts=int(g.attempts)))
                print(out["gaits"][-1], flush=True)
    print({k: v for k, v in out.items() if k != "gaits"})
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
