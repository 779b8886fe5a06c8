"""The parameter-CSV format: a parameter set as ``parameter,value`` rows (a start gait, e.g. one
found by :mod:`reflexlib.search.start`), and the table reader the modulator CSVs
(``parameter,w0,…,wD``, :mod:`reflexlib.modulator.pwls`) share with it.

Every float is written to round-trip (``repr``); a file is read back with every cell parsed by
Python's ``float``, and a bad file raises ``ValueError`` naming it (and the line, parameter,
column).
"""
from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np
import pandas as pd

from ..io.storage import write_atomic
from . import params as P
from .params import INDEX, NAMES

__all__ = ["read_parameter_table", "read_start", "write_start", "check_names"]


def check_names(names: list, what: str) -> None:
    """The 56 parameter names, each once: else ``ValueError`` naming the duplicated, missing and
    unknown ones."""
    seen, dup = set(), []
    for n in names:
        if n in seen and n not in dup:
            dup.append(n)
        seen.add(n)
    missing = [n for n in NAMES if n not in seen]
    unknown = [n for n in names if n not in INDEX]
    if dup or missing or unknown:
        raise ValueError(f"{what}: " + "; ".join(
            f"{t} parameter(s): {', '.join(x)}" for t, x in
            (("duplicated", dup), ("missing", missing), ("unknown", unknown)) if x))


def read_parameter_table(path) -> pd.DataFrame:
    """A CSV with a ``parameter`` column and number columns, as floats indexed by parameter.

    The modulator format (parameter,w0..wD) and a parameter set (parameter,value). Every cell is
    parsed by Python's ``float``; an empty, binary or ragged file, a missing ``parameter`` column
    or a cell that is not a number raise ``ValueError`` naming the file (and line, parameter,
    column). Names are not checked here (see :meth:`Modulator.from_coefficients`).
    """
    try:
        with open(path, "rb") as fh:
            head = fh.read(4096)
        if b"\0" in head:
            raise ValueError(f"{path}: not a text CSV (binary content)")
        raw = pd.read_csv(path, dtype=str, keep_default_na=False, encoding="utf-8")
    except pd.errors.EmptyDataError:
        raise ValueError(f"{path}: empty file (no header, no rows)") from None
    except (pd.errors.ParserError, UnicodeDecodeError) as e:
        raise ValueError(f"{path}: not a readable CSV table ({str(e).strip()})") from None
    if "parameter" not in raw.columns:
        raise ValueError(f"{path}: no 'parameter' column (columns: {', '.join(map(str, raw.columns))})")
    if len(raw) == 0:
        raise ValueError(f"{path}: a header but no rows")
    values = raw.set_index("parameter")
    out = np.empty(values.shape)
    for i, (name, row) in enumerate(values.iterrows()):
        for j, (col, cell) in enumerate(row.items()):
            try:
                out[i, j] = float(cell)
            except (TypeError, ValueError):
                why = "is empty (a row cut short?)" if cell == "" else f"is {cell!r}, not a number"
                raise ValueError(f"{path}: line {i + 2} (parameter {name}), column {col} {why}") from None
    return pd.DataFrame(out, index=values.index, columns=values.columns)


def read_start(path) -> np.ndarray:
    """The 56 values of a parameter CSV (``parameter,value``; any row order), read-only.

    A modulator CSV (columns w0…wD), another number of value columns, missing, duplicated or
    unknown names and cells that are not numbers raise ``ValueError`` naming the file."""
    if not os.path.exists(path):
        raise ValueError(f"start file {path} does not exist (the workflow's rule start writes a "
                         "condition's start.csv; `reflexlib start --out FILE` writes one)")
    table = read_parameter_table(path)
    cols = [str(c) for c in table.columns]
    if cols and all(re.fullmatch(r"w\d+", c) for c in cols):
        raise ValueError(f"{path} is a modulator CSV (columns {', '.join(cols)}), not one parameter "
                         "set: walk a modulator with `reflexlib gait --modulator FILE --speed V`")
    if len(cols) != 1:
        raise ValueError(f"{path}: a parameter CSV has two columns (parameter,value), this one has "
                         f"{len(cols)} value columns: {', '.join(cols)}")
    check_names([str(n) for n in table.index], f"{path}")
    x = P.check_params(table.iloc[:, 0].loc[list(P.NAMES)].to_numpy(), what=str(path)).copy()
    x.setflags(write=False)
    return x


def write_start(path, x) -> None:
    """Write ``x`` as a parameter CSV (``parameter,value``), atomically, floats as ``repr``."""
    x = P.check_params(x, what="start")
    text = "parameter,value\n" + "".join(f"{n},{float(v)!r}\n" for n, v in zip(P.NAMES, x))
    write_atomic(Path(path), lambda p: p.write_text(text))
