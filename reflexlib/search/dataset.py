"""A chain's dataset: the Parquet parts of its finished targets, with the columns of
:data:`DATASET_COLUMNS` (the table in :mod:`reflexlib.search.chain`'s docstring), and
:func:`read_dataset`, which reads one or more chains' datasets from their parts.

The schema is here, beside the chains that write it, not in :mod:`reflexlib.io`: its columns are
the parameter names of :mod:`reflexlib.physics.params`, and the physics layer sits above io.
"""
from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from ..io.parquet import write_parquet
from ..physics import params as P
from .errors import ChainError

__all__ = ["DATASET_COLUMNS", "DATASET_DTYPES", "read_part", "read_dataset", "write_parquet"]

DATASET_COLUMNS = (list(P.NAMES) + ["speed", "cot", "cost", "distance", "target", "generation",
                                    "index", "seed", "chain", "condition"])

#: The dataset's column types: the parameters and measures float64, three integers, two names.
DATASET_DTYPES = {c: "int64" if c in ("generation", "index", "seed")
                  else "str" if c in ("chain", "condition") else "float64" for c in DATASET_COLUMNS}


def _part_path(out: Path, k: int, target: float) -> Path:
    return out / "parts" / f"{k:02d}_target_{target:.3f}.parquet"


def _frame(rows: list) -> pd.DataFrame:
    """A part's rows as a table of :data:`DATASET_DTYPES`, also when there are none (a target
    at which no trial walked)."""
    return pd.DataFrame(rows, columns=DATASET_COLUMNS).astype(DATASET_DTYPES)


def read_part(path) -> pd.DataFrame:
    """A dataset part, typed as :data:`DATASET_DTYPES`. A part with no rows written before
    :func:`_frame` typed empty tables has columns of objects, and a dataset concatenated with it
    would have only columns of objects; the rows and their bits are those stored. (Columns it
    does not know keep their type.)"""
    df = pd.read_parquet(path)
    return df.astype({c: t for c, t in DATASET_DTYPES.items() if c in df.columns})


def read_dataset(*chains) -> pd.DataFrame:
    """A dataset: the finished parts of one or more chain folders, concatenated in target order
    (docs/protocol.md §1: a dataset is both chains of one seed). Each folder must be a finished chain
    (its ``summary.json`` lists the parts, with their hashes checked when the chain finished)."""
    frames = []
    for out in map(Path, chains):
        summary = out / "summary.json"
        if not summary.exists():
            raise ChainError(f"{out} is not a finished chain (no summary.json): run the chain first")
        for name in json.loads(summary.read_text())["parts"]:
            frames.append(read_part(out / "parts" / name))
    if not frames:
        raise ValueError("read_dataset needs at least one chain folder")
    return pd.concat(frames, ignore_index=True)
