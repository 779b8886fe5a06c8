"""reflexlib: a reproduction of Koseki, Hayashibe & Owaki (2024), PLOS Comput Biol 20(1):e1011771.

A 2-D, 9-DOF, 16-muscle biped in MuJoCo under a reflex controller with SIMBICON foot placement;
CMA-ES datasets, a PWLS parameter modulator P(v), generated gaits and the cost-of-transport
analyses. Modules: muscles, model, params, controller, energy, trace, sim, trial, search, pwls, gait,
analysis, figure_runs, transitions, render (gl), view, study, provenance, storage, fingerprint.
"""
import hashlib as _hashlib
import os as _os
from pathlib import Path as _Path

__version__ = "0.1.0"


def _source_hash() -> str:
    """A hash of the source of every module that holds compiled (numba) code.

    It keys the numba cache and, with MuJoCo's version, the gait cache
    (:mod:`reflexlib.fingerprint`).
    """
    h = _hashlib.sha256()
    for f in sorted(_Path(__file__).parent.glob("*.py")):
        src = f.read_bytes()
        if b"njit" in src:          # only the modules that hold compiled code
            h.update(f.name.encode())
            h.update(src)
    return h.hexdigest()[:16]


def _numba_cache_dir() -> str:
    """A numba cache directory keyed by the package's source.

    numba invalidates a cached function when its own file changes, not when a compiled function
    it calls (in another module) does; keying the whole cache by a hash of every module avoids
    running stale machine code after an edit. Set NUMBA_CACHE_DIR to choose another place.
    """
    base = _os.environ.get("XDG_CACHE_HOME") or _os.path.join(_os.path.expanduser("~"), ".cache")
    return _os.path.join(base, "reflexlib", "numba-" + _source_hash())


#: The OpenBLAS kernels numpy's linear algebra runs on, pinned where the CPU has them (x86-64
#: with AVX2 and FMA). pycma's sampling and covariance update and the PWLS fits go through
#: numpy's OpenBLAS, which by default picks the kernels of the CPU it finds, and the kernels'
#: last bits differ: the golden chain (tests/test_golden.py) computed on an Intel Xeon's kernels
#: and on an AMD EPYC's (Haswell) differs, while the physics, which does not use BLAS, computes
#: the same bits on both. With the pin, a chain resumed on another machine goes on with the same
#: bits. OpenBLAS reads OPENBLAS_CORETYPE once, when numpy loads it: the pin holds in every
#: process that imports reflexlib before numpy, and in every job of the workflow (the Snakefile
#: imports reflexlib, its jobs inherit the environment). A value set beforehand wins.
BLAS_CORE = "Haswell"
#: numpy's own SIMD loops dispatch by CPU too; those of AVX-512 (numpy's X86_V4 and later groups)
#: are switched off with the pin, so that an AVX-512 machine runs the AVX2 (X86_V3) loops an AVX2
#: machine runs. (Not measured: no AVX-512 machine here; switching off AVX2 and FMA loops on this
#: one left the golden chain's bits as they were, so these loops are a precaution.)
NUMPY_DISABLED = "X86_V4 AVX512_ICL AVX512_SPR"


def _cpuinfo(field: str) -> str | None:
    """The first ``field`` of ``/proc/cpuinfo`` (e.g. "flags", "model name"); None elsewhere."""
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith(field):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return None


def _cpu_has(*flags: str) -> bool:
    have = set((_cpuinfo("flags") or "").split())
    return all(f in have for f in flags)


if _cpu_has("avx2", "fma"):
    _os.environ.setdefault("OPENBLAS_CORETYPE", BLAS_CORE)
    _os.environ.setdefault("NPY_DISABLE_CPU_FEATURES", NUMPY_DISABLED)

if "NUMBA_CACHE_DIR" not in _os.environ:
    _os.environ["NUMBA_CACHE_DIR"] = _numba_cache_dir()
    import sys as _sys
    if "numba" in _sys.modules:     # numba read its config already: tell it too
        _sys.modules["numba"].config.CACHE_DIR = _os.environ["NUMBA_CACHE_DIR"]
