"""Rule chain: one CMA-ES speed chain of a condition and seed (resumes from its checkpoint).

The chain's own log, ``chain.log`` in its folder, is appended to by every run (Snakemake deletes a
job's log before it runs again); the job's log receives that history and then this run's lines.
"""
import sys
from pathlib import Path

from reflexlib.search import run_chain
from reflexlib.study import condition


class Tee:
    """A text stream writing to several."""

    def __init__(self, *streams):
        self.streams = streams

    def write(self, text):
        for s in self.streams:
            s.write(text)

    def flush(self):
        for s in self.streams:
            s.flush()


def main(sm):
    cond = condition(sm.config, sm.wildcards.cond)
    settings = cond.chain_settings(int(sm.wildcards.seed), sm.wildcards.direction)
    out = Path(sm.output.summary).parent
    out.mkdir(parents=True, exist_ok=True)
    history = out / "chain.log"
    with open(sm.log[0], "a") as log, open(history, "a+") as own:
        own.seek(0)
        log.write(own.read())
        stream = Tee(log, own)
        print(f"{settings.trials} trials: {settings}", file=stream, flush=True)
        try:
            run_chain(settings, out, workers=sm.threads, stream=stream, progress_every=1)
        except KeyboardInterrupt:
            print("interrupted; the checkpoint keeps every finished generation: run the workflow "
                  "again to resume", file=stream, flush=True)
            sys.exit(130)


if __name__ == "__main__":      # worker processes re-import this file under another name
    main(snakemake)  # noqa: F821  (provided by Snakemake)
