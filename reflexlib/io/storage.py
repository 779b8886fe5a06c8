"""Writing result files so that a crash never leaves half of one (docs/protocol.md: nothing lost).

:func:`write_atomic` is the one way the package replaces a file it may have to read back after a
crash: chain checkpoints, dataset parts, summaries, convergence logs and gait cache entries.
"""
from __future__ import annotations

import os
from pathlib import Path

__all__ = ["write_atomic"]


def write_atomic(path: Path, write) -> None:
    """``write(tmp)`` to a temporary file beside ``path``, flushed to disk, then renamed over
    ``path``: a crash leaves the old file or the new one, never half of one."""
    path = Path(path)
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    write(tmp)
    with open(tmp, "rb+") as fh:
        os.fsync(fh.fileno())
    os.replace(tmp, path)
