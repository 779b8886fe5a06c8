"""The unfinished target's samples, kept in files written once (docs/study.md, "A chain folder").

A chain writes a checkpoint after every generation. If the checkpoint held every walking sample of
the target under way (up to 300 generations' worth), each one would be a new copy of most of the
last: a study carried across machines in git then commits megabytes of the same rows again and
again. So every :data:`PENDING_EVERY` generations the samples gathered since the last such flush
go to a file of their own in ``<chain>/pending/``, written once and never changed, and the
checkpoint records it (name, rows, SHA-256) and keeps only the samples since. When the target is
finished its part is written from the files and the checkpoint's rows, in order, and the files are
removed. The part's bytes are those of a chain that kept every row in its checkpoint: Parquet
stores the float64 bits as they are, and the table is rebuilt with the same types.

This is storage, not search: the dataset, the convergence log and every draw are the same for
any :data:`PENDING_EVERY`.
"""
from __future__ import annotations

from pathlib import Path

import pandas as pd

from ..io.storage import write_atomic
from .dataset import DATASET_COLUMNS, DATASET_DTYPES, _frame, read_part, write_parquet

__all__ = ["PENDING_EVERY", "pending_path", "due", "flush_pending", "pending_frame", "drop_pending"]

#: Generations between two flushes of the target's samples to a file of their own.
PENDING_EVERY = 25


def pending_path(out: Path, name: str) -> Path:
    return Path(out) / "pending" / name


def due(gen_done: int, generations: int, every: int | None = None) -> bool:
    """Whether the samples are flushed after ``gen_done`` generations of a target: every
    ``every`` generations, but not after the last one (the part is written then)."""
    every = PENDING_EVERY if every is None else every
    return gen_done % every == 0 and gen_done < generations


def flush_pending(out: Path, state: dict, digest) -> None:
    """Move the checkpoint's rows (generations since the last flush) into a pending file of
    their own and record it in ``state["pending"]``; nothing when there are no rows. The name
    says the target and the generations it covers. ``digest(path)`` is the file's SHA-256."""
    rows = state["rows"]
    if not rows:
        return
    target, gen = DATASET_COLUMNS.index("target"), DATASET_COLUMNS.index("generation")
    name = (f"{state['k']:02d}_target_{rows[0][target]:.3f}_gen_{int(rows[0][gen]):03d}-"
            f"{int(rows[-1][gen]):03d}.parquet")
    path = pending_path(out, name)
    path.parent.mkdir(exist_ok=True)
    write_atomic(path, lambda p: write_parquet(_frame(rows), p))
    state["pending"].append({"file": name, "rows": len(rows), "sha256": digest(path),
                             "bytes": path.stat().st_size})
    state["rows"] = []


def pending_frame(out: Path, state: dict) -> pd.DataFrame:
    """The target's samples so far: its pending files, then the checkpoint's rows, typed as a
    part (:data:`reflexlib.search.dataset.DATASET_DTYPES`)."""
    frames = [read_part(pending_path(out, rec["file"])) for rec in state["pending"]]
    if not frames:
        return _frame(state["rows"])
    if state["rows"]:
        frames.append(_frame(state["rows"]))
    return pd.concat(frames, ignore_index=True).astype(DATASET_DTYPES)


def drop_pending(out: Path, keep=()) -> list[Path]:
    """Remove the pending files not named in ``keep`` (the ones the checkpoint records); the
    folder too when it is left empty. Returns the removed files."""
    folder = Path(out) / "pending"
    if not folder.is_dir():
        return []
    gone = [p for p in sorted(folder.iterdir()) if p.is_file() and p.name not in set(keep)]
    for p in gone:
        p.unlink(missing_ok=True)
    if not any(folder.iterdir()):
        folder.rmdir()
    return gone
