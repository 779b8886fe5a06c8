"""Golden bits: what the model computes, pinned as float.hex (the guard of every refactor).

Each test recomputes one group of :data:`GOLDEN` (``tests/golden_bits.json``) and compares
every value bit for bit: ``evaluate`` noise-free and noisy under three setups (and a fall and a
stop), generated gaits (one steady at r = 0 with its whole trace, one that needs the retry),
speed control (Fig 9 b, and the transitions study's options), the viewer's live walker, a small
chain's whole dataset and the physics fingerprint of the four setups (which the study's
checkpoints store: a different one means main's running chains cannot resume), and each
condition of config.yaml as the workflow builds it (its Setup and its chains' identity, which
Snakemake compares to decide whether a chain reruns).

The file was written by the code before the refactor (``python tests/test_golden.py >
tests/golden_bits.json``); regenerate it only for a deliberate change of the physics, and say so.
"""
import hashlib
import json
import os
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from reflexlib import BLAS_CORE
from reflexlib.physics import params as P
from reflexlib.environment import blas_core
from reflexlib.physics.fingerprint import physics_fingerprint
from reflexlib.modulator.gait import SPEED_CONTROL_B, Schedule, generated_gait, speed_control
from reflexlib.modulator.pwls import Modulator
from reflexlib.search import ChainSettings, run_chain
from reflexlib.physics.trial import Setup, evaluate
from reflexlib.viz.view import LiveWalker

HERE = Path(__file__).resolve().parent
MODULATOR = HERE.parents[1] / "shared" / "data" / "published" / "modulator_normal1_A1.csv"
TRIAL_FIELDS = ("walked", "steps", "distance", "speed", "cot", "cost", "fell_reason", "energy")
GAIT_FIELDS = ("v_tar", "steady", "speed", "cot", "distance", "steps", "fell_reason", "offset",
               "attempts")
SETUPS = ("normal", "short_body", "double_delay", "other_cost")


def digest(df: pd.DataFrame) -> str:
    """sha256 of a table's column names and values, floats as float.hex."""
    h = hashlib.sha256()
    for c in df.columns:
        h.update(str(c).encode())
        col = df[c]
        if col.dtype.kind == "f":
            h.update(" ".join(float(x).hex() for x in col.to_numpy()).encode())
        else:
            h.update(" ".join(str(x) for x in col.tolist()).encode())
    return h.hexdigest()


def bits(result, fields) -> dict:
    out = {}
    for k in fields:
        v = getattr(result, k)
        out[k] = float(v).hex() if isinstance(v, float) else v
    return out


def modulator():
    if not MODULATOR.exists():
        pytest.fail(f"the published modulator is not here ({MODULATOR}); the golden gaits need it")
    return Modulator.read_csv(MODULATOR)


def compute_evaluate() -> dict:
    out = {}
    for name, v in (("normal", 1.3), ("short_body", 0.9), ("double_delay", 1.25)):
        s = Setup.named(name)
        out[f"{name}/noise-free"] = bits(evaluate(s.start_mean, v, setup=s), TRIAL_FIELDS)
        out[f"{name}/noisy"] = bits(evaluate(s.start_mean, v, setup=s,
                                             noise_seed=np.random.SeedSequence([7, 3])), TRIAL_FIELDS)
    out["fall"] = bits(evaluate(P.BOUNDS[:, 0].copy(), 1.25), TRIAL_FIELDS)
    out["stop"] = bits(evaluate(P.REFERENCE_GAIT, 1.25, setup=Setup(stop_speed=2.0)), TRIAL_FIELDS)
    return out


def compute_gait(published_gait=None) -> dict:
    """(``published_gait``: the tests' session gaits, tests/conftest.py; else computed here.)"""
    mod = modulator()
    g = generated_gait(mod, 1.25, trace=True)
    out = {"1.25": {**bits(g, GAIT_FIELDS), "trace": digest(g.trace)}}
    slow = published_gait(MODULATOR, 0.75) if published_gait else generated_gait(mod, 0.75)
    out["0.75"] = bits(slow, GAIT_FIELDS)                           # falls at r = 0: retried
    return out


def compute_speed_control() -> dict:
    mod = modulator()
    sc = speed_control(mod, SPEED_CONTROL_B)
    out = {"B": {**bits(sc, GAIT_FIELDS), "trace": digest(sc.trace)}}
    sc = speed_control(mod, Schedule(((4, 1.0), (6, 1.4)), rate=10.0), follow_from=500, at_strike=True)
    out["strike"] = {**bits(sc, GAIT_FIELDS), "trace": digest(sc.trace)}
    return out


def compute_live() -> dict:
    lw = LiveWalker(modulator(), speed=1.0)
    lw.run(8.0)
    lw.command(1.4)
    lw.run(6.0)
    return {"x": lw.x.hex(), "energy": lw.energy.hex(), "target": lw.target.hex(), "steps": lw.steps,
            "fell": lw.fell, "stride_speed": float(lw.stride_speed).hex(), "cot": float(lw.cot).hex()}


def compute_chain(tmp: Path) -> dict:
    s = ChainSettings(targets=(1.3, 1.4), generations=3, popsize=6, mu=3, seed=4, chain="up",
                      setup=Setup(T=250, noise_start=100))
    with open(os.devnull, "w") as devnull:
        ds = run_chain(s, tmp / "chain", workers=1, stream=devnull)
    return {"rows": len(ds), "digest": digest(ds)}


def compute_identity() -> dict:
    """Every condition of config.yaml as the workflow sees it (validated, defaults filled): its
    chains' identity (Snakemake reruns a chain whose identity changes) and its Setup."""
    from reflexlib.study import condition, load_config
    config = load_config(root=HERE.parent)
    out = {}
    for name in config["conditions"]:
        c = condition(config, name)
        out[name] = json.dumps(c.setup.to_dict(), sort_keys=True)
        if not c.modulators:
            for d in ("up", "down"):
                out[f"{name}/{d}"] = json.dumps(c.chain_settings(c.seeds[0], d).identity(), sort_keys=True)
    return out


def compute_fingerprint() -> dict:
    return {name: physics_fingerprint(Setup.named(name)) for name in SETUPS}


GOLDEN = json.loads((HERE / "golden_bits.json").read_text())


def _same(group, got):
    want = GOLDEN[group]
    diff = [f"{k}: {want.get(k)} -> {got.get(k)}" for k in sorted(set(want) | set(got))
            if want.get(k) != got.get(k)]
    assert not diff, f"{group} changed:\n" + "\n".join(diff)


def test_evaluate_bits():
    _same("evaluate", compute_evaluate())


def test_generated_gait_bits(published_gait):
    _same("gait", compute_gait(published_gait))


def test_speed_control_bits():
    _same("speed_control", compute_speed_control())


def test_live_walker_bits():
    _same("live", compute_live())


def test_chain_dataset_bits(tmp_path):
    """A chain's dataset: the physics and the search's numerics (pycma through numpy's OpenBLAS,
    whose kernels reflexlib pins: :data:`reflexlib.BLAS_CORE`). Pinned under those kernels, the
    Haswell ones (the first pin, 8562851e…, was of an Intel Xeon's own kernels)."""
    core = blas_core()
    if core != BLAS_CORE:
        pytest.skip(f"numpy's OpenBLAS runs {core} kernels here, not {BLAS_CORE} (needs an x86-64 "
                    f"CPU with AVX2 and FMA, and reflexlib imported before numpy): the chain's "
                    f"bits are of those")
    _same("chain", compute_chain(tmp_path))


def test_condition_identity():
    _same("identity", compute_identity())


def test_physics_fingerprint_bits():
    _same("fingerprint", compute_fingerprint())


if __name__ == "__main__":      # writes the golden file's content (a deliberate physics change only)
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        out = {"evaluate": compute_evaluate(), "gait": compute_gait(),
               "speed_control": compute_speed_control(), "live": compute_live(),
               "chain": compute_chain(Path(d)), "fingerprint": compute_fingerprint(),
               "identity": compute_identity()}
    json.dump(out, sys.stdout, indent=1, sort_keys=True)
    print()
