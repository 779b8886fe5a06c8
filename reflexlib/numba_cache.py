"""Where numba caches the package's compiled functions: by their place in the package, not on disk.

numba's own locator for a ``NUMBA_CACHE_DIR`` (``UserProvidedCacheLocator``) files a function's
cache under a hash of its source file's absolute directory, so every copy or clone of the
checkout (a worktree, a test's copy, a cluster's scratch checkout) compiles every kernel again,
about 10 s of CPU each time, though the source is the same. :class:`PackageCacheLocator` files it
under its module's path inside ``reflexlib`` instead; numba still checks the source file's
content (its stamp is a hash of the file's bytes) and the function's bytecode, and the cache
directory itself is keyed by :func:`reflexlib.environment.source_hash`, so an edited kernel is
never served old machine code. ``reflexlib/__init__.py`` names this class first in
``NUMBA_CACHE_LOCATOR_CLASSES`` (numba's setting for it) unless that is set already; functions
outside the package fall through to numba's own locators.

Only numba imports this module (when it first caches a function): it imports numba.
"""
from __future__ import annotations

import os
from pathlib import Path

from numba.core import config
from numba.core.caching import UserProvidedCacheLocator

__all__ = ["PackageCacheLocator"]

PACKAGE = Path(__file__).resolve().parent


class PackageCacheLocator(UserProvidedCacheLocator):
    """numba's ``NUMBA_CACHE_DIR`` locator with the cache of a module of this package filed
    under the module's directory relative to the package (``physics``, ``modulator``, ...)."""

    def __init__(self, py_func, py_file):
        super().__init__(py_func, py_file)
        rel = Path(py_file).resolve().parent.relative_to(PACKAGE).as_posix()
        self._cache_path = os.path.join(config.CACHE_DIR, "reflexlib" if rel == "." else rel.replace("/", "."))

    @classmethod
    def from_function(cls, py_func, py_file):
        try:
            Path(py_file).resolve().relative_to(PACKAGE)
        except ValueError:
            return None                      # not ours: numba's next locator
        return super().from_function(py_func, py_file)
