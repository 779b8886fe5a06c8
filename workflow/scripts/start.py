"""Rule start: find the start gait of a condition (reflexlib.search.start), or fail with the search's
message (the best distance reached); the log beside start.csv says how it was found."""
import sys

from reflexlib.search.start import StartNotFound, find_start, write_start
from reflexlib.study import condition


def main(sm):
    cond = condition(sm.config, sm.wildcards.cond)
    with open(sm.log[0], "w") as log:
        try:
            r = find_start(cond.start_settings(), workers=sm.threads, stream=log)
        except StartNotFound as e:
            print(f"rule start, condition {cond.name}: {e}", file=sys.stderr, flush=True)
            sys.exit(1)
        write_start(sm.output[0], r.x)
        print(f"written to {sm.output[0]}", file=log, flush=True)


if __name__ == "__main__":      # worker processes re-import this file under another name
    main(snakemake)  # noqa: F821  (provided by Snakemake)
