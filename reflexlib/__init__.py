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


if "NUMBA_CACHE_DIR" not in _os.environ:
    _os.environ["NUMBA_CACHE_DIR"] = _numba_cache_dir()
    import sys as _sys
    if "numba" in _sys.modules:     # numba read its config already: tell it too
        _sys.modules["numba"].config.CACHE_DIR = _os.environ["NUMBA_CACHE_DIR"]
