"""Files and processes: atomic writes, Parquet tables, the worker pool. Knows nothing of the walker."""
