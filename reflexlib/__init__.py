"""reflexlib: a reproduction of Koseki, Hayashibe & Owaki (2024), PLOS Comput Biol 20(1):e1011771.

A 2-D, 9-DOF, 16-muscle biped in MuJoCo under a reflex controller with SIMBICON foot placement;
CMA-ES datasets, a PWLS parameter modulator P(v), generated gaits and the cost-of-transport
analyses. The package is built in layers, each importing only the ones below it (docs/library.md
"Layers"; the contract is ``[tool.importlinter]`` in pyproject.toml): ``cli``; ``viz`` and
``report``; ``study``; ``modulator``; ``search`` and ``analysis``; ``physics``; ``io``;
``environment``.
"""
import importlib as _importlib
import importlib.abc as _abc
import importlib.util as _util
import os as _os
import sys as _sys

from .environment import BLAS_CORE, NUMPY_DISABLED, cpu_has, numba_cache_dir, source_hash

__version__ = "0.1.0"
__all__ = ["BLAS_CORE", "NUMPY_DISABLED", "__version__"]

# The BLAS pin and numba's cache, before numpy and numba load (reflexlib.environment).
if cpu_has("avx2", "fma"):
    _os.environ.setdefault("OPENBLAS_CORETYPE", BLAS_CORE)
    _os.environ.setdefault("NPY_DISABLE_CPU_FEATURES", NUMPY_DISABLED)

if "NUMBA_CACHE_DIR" not in _os.environ:
    _os.environ["NUMBA_CACHE_DIR"] = numba_cache_dir()
    if "numba" in _sys.modules:     # numba read its config already: tell it too
        _sys.modules["numba"].config.CACHE_DIR = _os.environ["NUMBA_CACHE_DIR"]
# filed by the functions' place in the package, so that every checkout shares it (reflexlib.numba_cache)
if not _os.environ.get("NUMBA_CACHE_LOCATOR_CLASSES"):
    _os.environ["NUMBA_CACHE_LOCATOR_CLASSES"] = ("reflexlib.numba_cache.PackageCacheLocator,UserProvidedCacheLocator,"
                                                  "InTreeCacheLocator,UserWideCacheLocator,IPythonCacheLocator,"
                                                  "ZipCacheLocator")
    if "numba" in _sys.modules:
        _sys.modules["numba"].config.CACHE_LOCATOR_CLASSES = _os.environ["NUMBA_CACHE_LOCATOR_CLASSES"]

# Kept for the package's callers of before (the README's example, docs, notebooks, users' code):
_source_hash, _cpu_has = source_hash, cpu_has

#: Where each module of the flat layout lives now. ``import reflexlib.trial``, ``from
#: reflexlib.trial import Setup`` and ``from reflexlib import trial`` give the module itself (one
#: module object under two names: a monkeypatch or an ``isinstance`` sees no difference). The
#: published notebooks and users' code are written against these paths; the package's own code
#: and tests use the new ones (tests/test_layers.py checks). The chains' checkpoints pickle no
#: class of reflexlib (only pycma's and numpy's), so no pickle needs these names.
MOVED = {
    "muscles": "reflexlib.physics.muscles", "params": "reflexlib.physics.params",
    "model": "reflexlib.physics.model", "controller": "reflexlib.physics.controller",
    "energy": "reflexlib.physics.energy", "trace": "reflexlib.physics.trace",
    "sim": "reflexlib.physics.sim", "trial": "reflexlib.physics.trial",
    "fingerprint": "reflexlib.physics.fingerprint", "bench": "reflexlib.physics.bench",
    "storage": "reflexlib.io.storage", "parallel": "reflexlib.io.parallel",
    "start": "reflexlib.search.start", "progress": "reflexlib.search.progress",
    "pwls": "reflexlib.modulator.pwls", "gait": "reflexlib.modulator.gait",
    "transitions": "reflexlib.modulator.transitions", "figure_runs": "reflexlib.modulator.figure_runs",
    "swaps": "reflexlib.modulator.swaps",
    "paths": "reflexlib.study.paths", "provenance": "reflexlib.study.provenance",
    "checkout": "reflexlib.study.checkout",
    "claims": "reflexlib.report.claims", "datasets": "reflexlib.report.datasets",
    "plots": "reflexlib.viz.plots", "render": "reflexlib.viz.render", "gl": "reflexlib.viz.gl",
    "view": "reflexlib.viz.view",
}


class _MovedModules(_abc.MetaPathFinder, _abc.Loader):
    """Imports ``reflexlib.<old>`` as the module :data:`MOVED` names (no copy, no second run)."""

    def find_spec(self, fullname, path=None, target=None):
        if fullname.startswith("reflexlib.") and fullname[len("reflexlib."):] in MOVED:
            return _util.spec_from_loader(fullname, self)
        return None

    def create_module(self, spec):
        module = _importlib.import_module(MOVED[spec.name[len("reflexlib."):]])
        spec.loader_state = module.__spec__
        return module

    def exec_module(self, module):
        module.__spec__ = module.__spec__.loader_state     # the module's own spec, not the alias's


# first: an editable install's finder (setuptools') would look for the old files in its checkout
_sys.meta_path.insert(0, _MovedModules())


def __getattr__(name):
    """``reflexlib.trial`` and the like after a bare ``import reflexlib`` (:data:`MOVED`)."""
    if name in MOVED:
        return _importlib.import_module(f"reflexlib.{name}")
    raise AttributeError(f"module 'reflexlib' has no attribute {name!r}")
