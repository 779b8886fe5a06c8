"""Writing result files so that a crash never leaves half of one (docs/protocol.md: nothing lost).

:func:`write_atomic` is the one way the package replaces a file it may have to read back after a
crash: chain checkpoints, dataset parts, summaries, convergence logs and gait cache entries.
:func:`remove_leftovers` clears the temporary files that a killed writer could not remove.
"""
from __future__ import annotations

import os
import re
from pathlib import Path

__all__ = ["write_atomic", "remove_leftovers"]

#: A temporary file of :func:`write_atomic`: the target's name, ``.tmp`` and the writer's pid.
_TMP = re.compile(r".+\.tmp\d+$")


def write_atomic(path: Path, write) -> None:
    """``write(tmp)`` to a temporary file beside ``path``, flushed to disk, then renamed over
    ``path``: a crash leaves the old file or the new one, never half of one. An exception (Ctrl-C
    and a job's SIGTERM included) removes the temporary file; only a kill that gives the process no
    chance at all (SIGKILL, power) leaves one, for :func:`remove_leftovers`."""
    path = Path(path)
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    try:
        write(tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def remove_leftovers(*folders: Path) -> list[Path]:
    """Remove the temporary files of :func:`write_atomic` in ``folders`` (not below them) and
    return them. Only the folder's single writer may call it (a chain under its lock): another
    process's temporary file is in use while it writes."""
    gone = []
    for folder in map(Path, folders):
        if not folder.is_dir():
            continue
        for p in sorted(folder.iterdir()):
            if p.is_file() and _TMP.fullmatch(p.name):
                p.unlink(missing_ok=True)
                gone.append(p)
    return gone
