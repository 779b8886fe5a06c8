"""What the code computes: a physics fingerprint.

A chain's checkpoint and the gait cache hold results of hours of simulation; both must not be
mixed with, or served to, code that computes something else. :func:`physics_fingerprint` runs a
fixed short noise-free trial and a fixed short noisy trial of the setup's start mean under the
setup (its body, delays, cost weights and noise; docs/objective.md "One evaluation trial") and keeps
the exact bits (``float.hex``) of what they measured: any change of the model, the controller,
the muscles, the energy, the cost, the noise draws or MuJoCo that shows in the first
:data:`FINGERPRINT_STEPS` control steps changes it. It takes about 0.1 s (after numba's cache
is loaded). The source hash and the versions a message can point at are
:mod:`reflexlib.environment`'s.
"""
from __future__ import annotations

import numpy as np

from .trial import evaluate

__all__ = ["physics_fingerprint", "fingerprint_difference", "FINGERPRINT_STEPS"]

#: Length of the fingerprint trials (control steps); the noisy one draws noise after a third.
FINGERPRINT_STEPS = 600
FINGERPRINT_SPEED = 1.25                    # m/s, the target of both trials
FINGERPRINT_SEED = (20240117, 1)            # the noisy trial's SeedSequence entropy
_MEASURED = ("steps", "distance", "speed", "cot", "cost", "energy")


def physics_fingerprint(setup) -> dict:
    """``{"noise-free": {...}, "noisy": {...}}``: the bits of two fixed short trials under
    ``setup`` (a :class:`reflexlib.physics.trial.Setup`), each measured value as ``float.hex``."""
    s = setup.replace(T=FINGERPRINT_STEPS, noise_start=FINGERPRINT_STEPS // 3)
    out = {}
    for name, seed in (("noise-free", None), ("noisy", np.random.SeedSequence(FINGERPRINT_SEED))):
        r = evaluate(setup.start_mean, FINGERPRINT_SPEED, setup=s, noise_seed=seed)
        out[name] = {k: float(getattr(r, k)).hex() for k in _MEASURED}
        out[name]["fell_reason"] = str(r.fell_reason)
    return out


def fingerprint_difference(old: dict, new: dict) -> list[str]:
    """What differs between two fingerprints, one "trial value: old -> new" string per value."""
    diff = []
    for trial in sorted(set(old) | set(new)):
        a, b = old.get(trial, {}), new.get(trial, {})
        for k in sorted(set(a) | set(b)):
            if a.get(k) != b.get(k):
                diff.append(f"{trial} trial {k}: {a.get(k)} -> {b.get(k)}")
    return diff
