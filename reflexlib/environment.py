"""What the code runs on and with: the source hash, the CPU, numpy's BLAS kernels, git, versions.

The bottom layer of the package (docs/library.md "Layers"): it imports nothing of reflexlib and,
at module level, nothing but the standard library, because ``reflexlib/__init__.py`` reads it
before numpy loads (the BLAS pin, :data:`BLAS_CORE`, must be in the environment by then).

* :func:`source_hash` keys numba's cache and, with MuJoCo's version, the gait cache;
* :func:`cpu_model`, :func:`blas_core`, :func:`machine_line` say where a run computes;
* :func:`git` is the one way the package asks git; :func:`package_versions` the one way it reads
  installed versions; :func:`code_versions` names the versions a message can point at.
"""
from __future__ import annotations

import hashlib
import os
import platform
import subprocess
from importlib import metadata
from pathlib import Path

__all__ = ["BLAS_CORE", "NUMPY_DISABLED", "source_hash", "source_files", "cpu_model", "cpu_has",
           "machine_line", "blas_core", "git", "package_versions", "code_versions", "PACKAGE"]

#: The package's folder.
PACKAGE = Path(__file__).resolve().parent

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


def source_files() -> list[Path]:
    """The source files :func:`source_hash` covers, in sorted order of their paths relative to
    the package: every module of :mod:`reflexlib.physics` and every other module that holds
    compiled (numba) code.

    Why not only the files that say ``njit``: numba freezes the module-level constants a compiled
    function reads (a muscle's F_max in ``physics/muscles.py``, a sensor index in
    ``physics/model.py``) into its machine code, and its own cache checks only the file of the
    function, so a module of constants can make cached machine code stale without holding any.
    Every such constant lives in the physics layer, which the compiled code reads. Why not every
    file: the hash also keys the gait cache, and an edit of the report or the command line
    computes the same gaits."""
    out = []
    for f in sorted(PACKAGE.rglob("*.py"), key=lambda f: f.relative_to(PACKAGE).as_posix()):
        rel = f.relative_to(PACKAGE).as_posix()
        if rel.startswith("physics/") or b"njit" in f.read_bytes():
            out.append(f)
    return out


def source_hash() -> str:
    """A hash of :func:`source_files`: their relative paths and their bytes, in sorted order.

    It keys the numba cache (``reflexlib/__init__.py``) and, with MuJoCo's version, the gait
    cache (:mod:`reflexlib.modulator.gait`)."""
    h = hashlib.sha256()
    for f in source_files():
        h.update(f.relative_to(PACKAGE).as_posix().encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


def numba_cache_dir() -> str:
    """A numba cache directory keyed by the package's source.

    numba invalidates a cached function when its own file changes, not when a compiled function
    it calls (in another module) does, nor when a constant it read changes; keying the whole cache
    by :func:`source_hash` avoids running stale machine code after an edit. Set NUMBA_CACHE_DIR to
    choose another place.
    """
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "reflexlib", "numba-" + source_hash())


def cpuinfo(field: str) -> str | None:
    """The first ``field`` of ``/proc/cpuinfo`` (e.g. "flags", "model name"); None elsewhere."""
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith(field):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return None


def cpu_has(*flags: str) -> bool:
    """Whether the CPU has every one of ``flags`` (``/proc/cpuinfo``; False elsewhere)."""
    have = set((cpuinfo("flags") or "").split())
    return all(f in have for f in flags)


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo``; elsewhere :func:`platform.processor`)."""
    return cpuinfo("model name") or platform.processor() or platform.machine()


def blas_core() -> str | None:
    """The kernel set of the OpenBLAS numpy runs on (e.g. ``"Haswell"``, see
    :data:`BLAS_CORE`), or None when numpy's BLAS is not OpenBLAS."""
    from threadpoolctl import threadpool_info      # loads numpy's BLAS: not at import time
    for lib in threadpool_info():
        if lib.get("internal_api") == "openblas":
            return lib.get("architecture")
    return None


def machine_line() -> str:
    """Where a run computes, for its log: host, CPU, CPU count and numpy's BLAS kernels (the
    search's last bits follow them, :data:`BLAS_CORE`; the chains' speed, the CPU)."""
    return (f"on {platform.node()}: {cpu_model()}, {os.cpu_count()} CPUs, numpy's OpenBLAS "
            f"{blas_core() or '(none)'} kernels")


def git(repo, *args: str, check: bool = False, timeout: float | None = None) -> str | None:
    """git's output in ``repo`` (trailing newlines cut; paths unquoted). None when git or the
    repository is missing (or ``timeout`` s pass), or with ``check`` the error raised."""
    try:
        return subprocess.run(["git", "-c", "core.quotePath=off", "-C", str(repo), *args],
                              capture_output=True, text=True, check=True,
                              timeout=timeout).stdout.rstrip("\n")
    except (OSError, subprocess.SubprocessError):
        if check:
            raise
        return None


def package_versions(names) -> dict:
    """{name: installed version, or None} of the distributions ``names``."""
    out = {}
    for name in names:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def code_versions() -> dict:
    """The reflexlib source hash and commit, the versions of the packages that compute and the
    BLAS kernels (``"blas core"``, :func:`blas_core`)."""
    out = {"reflexlib source": source_hash(), "commit": git(PACKAGE, "rev-parse", "HEAD", timeout=10) or None}
    out.update(package_versions(("mujoco", "numpy", "numba", "cma")))
    out["blas core"] = blas_core()
    return out
