"""What the code computes: a physics fingerprint, the source hash and the package versions.

A chain's checkpoint and the gait cache hold results of hours of simulation; both must not be
mixed with, or served to, code that computes something else. :func:`physics_fingerprint` runs a
fixed short noise-free trial and a fixed short noisy trial of the setup's start mean under the
setup (its body, delays, cost weights and noise; docs/objective.md "One evaluation trial") and keeps
the exact bits (``float.hex``) of what they measured: any change of the model, the controller,
the muscles, the energy, the cost, the noise draws or MuJoCo that shows in the first
:data:`FINGERPRINT_STEPS` control steps changes it. It takes about 0.1 s (after numba's cache
is loaded). :func:`code_versions` names the versions a message can point at.
"""
from __future__ import annotations

import os
import platform
import subprocess
from importlib import metadata
from pathlib import Path

import numpy as np

from . import _cpuinfo, _source_hash

__all__ = ["physics_fingerprint", "fingerprint_difference", "code_versions", "source_hash",
           "blas_core", "cpu_model", "machine_line", "FINGERPRINT_STEPS"]

#: Length of the fingerprint trials (control steps); the noisy one draws noise after a third.
FINGERPRINT_STEPS = 600
FINGERPRINT_SPEED = 1.25                    # m/s, the target of both trials
FINGERPRINT_SEED = (20240117, 1)            # the noisy trial's SeedSequence entropy
_MEASURED = ("steps", "distance", "speed", "cot", "cost", "energy")


def source_hash() -> str:
    """The hash of the compiled modules' source (the one that keys numba's cache)."""
    return _source_hash()


def physics_fingerprint(setup) -> dict:
    """``{"noise-free": {...}, "noisy": {...}}``: the bits of two fixed short trials under
    ``setup`` (a :class:`reflexlib.trial.Setup`), each measured value as ``float.hex``."""
    from .trial import evaluate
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


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo``; elsewhere :func:`platform.processor`)."""
    return _cpuinfo("model name") or platform.processor() or platform.machine()


def machine_line() -> str:
    """Where a run computes, for its log: host, CPU, CPU count and numpy's BLAS kernels (the
    search's last bits follow them, :data:`reflexlib.BLAS_CORE`; the chains' speed, the CPU)."""
    return (f"on {platform.node()}: {cpu_model()}, {os.cpu_count()} CPUs, numpy's OpenBLAS "
            f"{blas_core() or '(none)'} kernels")


def blas_core() -> str | None:
    """The kernel set of the OpenBLAS numpy runs on (e.g. ``"Haswell"``, see
    :data:`reflexlib.BLAS_CORE`), or None when numpy's BLAS is not OpenBLAS."""
    from threadpoolctl import threadpool_info
    for lib in threadpool_info():
        if lib.get("internal_api") == "openblas":
            return lib.get("architecture")
    return None


def code_versions() -> dict:
    """The reflexlib source hash and commit, the versions of the packages that compute and the
    BLAS kernels (``"blas core"``, :func:`blas_core`)."""
    out = {"reflexlib source": source_hash()}
    try:
        out["commit"] = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                                       check=True, cwd=Path(__file__).resolve().parent,
                                       timeout=10).stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        out["commit"] = None
    for name in ("mujoco", "numpy", "numba", "cma"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    out["blas core"] = blas_core()
    return out
