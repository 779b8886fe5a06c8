"""Tables as Parquet files, losslessly and small (the datasets' parts, the traced runs)."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

__all__ = ["write_parquet"]


def write_parquet(df: pd.DataFrame, path) -> None:
    """A dataset table as Parquet, losslessly and small: zstd, with the float columns in byte
    streams (``BYTE_STREAM_SPLIT``: the sign/exponent bytes of the 56 parameters compress, their
    mantissas do not), about 0.75 of plain zstd; the read-back frame equals ``df``."""
    floats = [c for c in df.columns if df[c].dtype == np.float64]
    table = pa.Table.from_pandas(df, preserve_index=False)
    pq.write_table(table, path, compression="zstd",
                   use_dictionary=[c for c in df.columns if c not in floats],
                   use_byte_stream_split=floats)
