"""A chain's checkpoint and lock: the state after every generation, written atomically, checked
before any work against the run's settings, format and physics fingerprint, and one writer per
chain folder (:func:`chain_lock`).

A checkpoint is a pickled dict of plain data, numpy arrays and pycma's
``CMAEvolutionStrategy`` (with its own RandomState): it holds no class of reflexlib, so moving
the package's modules never stops a chain from resuming.
"""
from __future__ import annotations

import fcntl
import hashlib
import os
import pickle
import socket
import sys
import time
from contextlib import contextmanager
from pathlib import Path

import pandas as pd

from ..environment import blas_core, code_versions
from ..io.storage import write_atomic
from ..physics.fingerprint import fingerprint_difference
from .dataset import _part_path
from .errors import _START_OVER, ChainDamaged, CheckpointMismatch, ChainLocked
from .pending import pending_path
from .settings import ChainSettings

__all__ = ["CHECKPOINT_VERSION", "load_checkpoint", "verify_parts", "chain_lock"]

#: 4: rejection sampling without pycma's bound transform (docs/protocol.md §1, "How the published
#: run sampled"), and the checkpoint records its parts' hashes and the physics fingerprint of the
#: code. 5: the unfinished target's samples are in pending files written once, the checkpoint
#: keeps only the rows since the last of them (:mod:`reflexlib.search.pending`).
CHECKPOINT_VERSION = 5

#: Older formats this code reads, each with what it lacks: a version-4 checkpoint is a
#: version-5 one with every row of its target in the checkpoint and no pending file.
_UPGRADES = {4: lambda state: {**state, "version": 5, "pending": []}}


def _stream(stream):
    """``stream``, or the current ``sys.stderr`` for ``None`` (read at the call, not at import)."""
    return sys.stderr if stream is None else stream


def load_checkpoint(ck: Path, ident: dict, fingerprint: dict, *, stream=None) -> dict:
    """The state in checkpoint ``ck``, checked against this run's settings and physics.

    A file that does not unpickle into a checkpoint raises :class:`ChainDamaged`; another format
    version, other settings, or (for an unfinished chain) another physics fingerprint
    (:func:`reflexlib.physics.fingerprint.physics_fingerprint`) raise :class:`CheckpointMismatch`. A
    finished chain whose fingerprint differs is only noted on ``stream``: its dataset is complete
    and computed by one code, and finishing it computes nothing.
    """
    start_over, stream = _START_OVER.format(out=ck.parent), _stream(stream)
    try:
        with open(ck, "rb") as fh:
            state = pickle.load(fh)
        if not isinstance(state, dict):
            raise TypeError(f"holds a {type(state).__name__}, not a checkpoint")
    except Exception as e:     # noqa: BLE001  (truncated, corrupt or not a pickle at all)
        raise ChainDamaged(f"{ck} cannot be read ({type(e).__name__}: {e}); it may have been "
                           f"truncated or overwritten. Restore it from a copy, or {start_over}") from None
    if state.get("version") in _UPGRADES:
        state = _UPGRADES[state["version"]](state)
    if state.get("version") != CHECKPOINT_VERSION:
        raise CheckpointMismatch(
            f"{ck} has checkpoint format {state.get('version')!r}, this code reads "
            f"{CHECKPOINT_VERSION}: resume it with the code that wrote it, or {start_over}")
    if state["settings"] != ident:
        old = state["settings"]
        diff = sorted(k for k in set(old) | set(ident) if old.get(k) != ident.get(k))
        raise CheckpointMismatch(
            f"{ck} was written with other settings (differing: {', '.join(diff)}); "
            f"use another output directory, or {start_over}")
    diff = fingerprint_difference(state["fingerprint"], fingerprint)
    if diff:
        then, now = state.get("versions", {}), code_versions()
        moved = [f"{k} {then.get(k)} -> {now.get(k)}" for k in now if then.get(k) != now.get(k)]
        what = (f"{ck}: this code computes other physics than the code that wrote the chain "
                f"({'; '.join(diff)}; versions: {', '.join(moved) or 'the same'})")
        if not state["complete"]:
            raise CheckpointMismatch(
                f"{what}. A chain must not mix two physics: check out the code that wrote it "
                f"(commit {then.get('commit')}, with the same packages), or {start_over}")
        print(f"note: {what}; the chain is complete, so its dataset is written again as it was",
              file=stream, flush=True)
    then, now = state.get("versions", {}).get("blas core"), blas_core()
    if then and then != now and not state["complete"]:
        # not refused: the physics is the same (fingerprinted); only the search's numerics move
        print(f"note: {ck} was begun with numpy's OpenBLAS on {then} kernels, this run has "
              f"{now}: pycma's linear algebra differs in its last bits, so the rest of the chain "
              f"is a valid search but not the bits of an uninterrupted run. Set "
              f"OPENBLAS_CORETYPE={then} before Python starts to keep them (reflexlib.BLAS_CORE)",
              file=stream, flush=True)
    return state


def verify_parts(out: Path, settings: ChainSettings, state: dict) -> None:
    """Check every finished target's part, and each pending file of the target under way
    (:mod:`reflexlib.search.pending`), against the hash the checkpoint recorded.

    Raises :class:`ChainDamaged` naming each missing or changed file: the checkpoint keeps only the
    current target's latest samples, so a lost file can be restored from a copy but not recomputed.
    """
    finished = len(settings.targets) if state["complete"] else state["k"]
    bad = []
    for k in range(finished):
        p = _part_path(out, k, settings.targets[k])
        rec = state["parts"].get(k)
        if not p.exists():
            bad.append(f"{p.name} is missing")
        elif rec is None or _file_digest(p) != rec["sha256"]:
            bad.append(f"{p.name} is not the file that was written (size {p.stat().st_size} bytes, "
                       f"written {rec['bytes'] if rec else '?'})")
    for rec in state["pending"]:
        p = pending_path(out, rec["file"])
        if not p.exists():
            bad.append(f"pending/{p.name} is missing")
        elif _file_digest(p) != rec["sha256"]:
            bad.append(f"pending/{p.name} is not the file that was written (size {p.stat().st_size} "
                       f"bytes, written {rec['bytes']})")
    if bad:
        raise ChainDamaged(
            f"{out}: {len(bad)} file(s) of finished samples damaged: {'; '.join(bad)}. The checkpoint "
            f"keeps only the current target's latest samples, so they cannot be computed again from "
            f"it: restore the file(s) from a copy, or {_START_OVER.format(out=out)}")


@contextmanager
def chain_lock(out: Path, *, wait: bool = False, stream=None):
    """One writer per chain folder: an exclusive ``fcntl`` lock on ``out/lock``.

    The lock file names its holder (pid, host, start time). A second writer is refused with
    :class:`ChainLocked` naming the holder, or with ``wait`` waits for it. The lock goes with the
    process (a killed writer holds nothing), and POSIX locks also hold between hosts on NFS.
    """
    path, stream = Path(out) / "lock", _stream(stream)
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.lockf(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = path.read_text().strip() or "another process"
            if not wait:
                raise ChainLocked(
                    f"{out} is being written by {holder}; one writer per chain: wait for it to end "
                    f"(or end it), then run again") from None
            print(f"waiting for {holder} to finish writing {out}", file=stream, flush=True)
            fcntl.lockf(fd, fcntl.LOCK_EX)
        os.ftruncate(fd, 0)
        os.write(fd, f"pid {os.getpid()} on {socket.gethostname()} since "
                     f"{time.strftime('%Y-%m-%d %H:%M:%S')}\n".encode())
        yield
    finally:
        os.close(fd)                # releases the lock


def _checkpoint(out: Path, ck: Path, state: dict) -> None:
    write_atomic(ck, lambda p: p.write_bytes(pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL)))
    _write_convergence(out, state)


def _write_convergence(out: Path, state: dict) -> None:
    conv = pd.DataFrame(state["convergence"])
    write_atomic(out / "convergence.csv", lambda p: conv.to_csv(p, index=False))


def _file_digest(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()
