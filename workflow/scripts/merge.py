"""Rule dataset: both chains of one seed merged into one dataset (docs/protocol.md §1).

The merged table is a working copy (git-ignored), made on request (rule datasets): the rows are
stored once, in the chains' parts, which the fits and the notebooks read.
"""
from pathlib import Path

from reflexlib.search import read_dataset, write_parquet


def main(sm):
    write_parquet(read_dataset(Path(sm.input.up).parent, Path(sm.input.down).parent), sm.output[0])


if __name__ == "__main__":
    main(snakemake)  # noqa: F821  (provided by Snakemake)
