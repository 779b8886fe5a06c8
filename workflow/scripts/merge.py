"""Rule dataset: both chains of one seed merged into one dataset (docs/protocol.md §1).

The merged table is a working copy (git-ignored): the rows are stored once, in the chains' parts.
"""
from pathlib import Path

from reflexlib.search import read_dataset, write_parquet

sm = snakemake  # noqa: F821
write_parquet(read_dataset(Path(sm.input.up).parent, Path(sm.input.down).parent), sm.output[0])
