"""Rule figure_traces: one dataset's traced runs that notebooks 03 and 05 read (reflexlib.modulator.figure_runs)."""
import time

from reflexlib.modulator.figure_runs import figure_runs, write_runs
from reflexlib.modulator.pwls import Modulator
from reflexlib.study import condition


def main(sm):
    cond = condition(sm.config, sm.config["figure_condition"])
    mods = {1.0: Modulator.read_csv(sm.input.base, degree=cond.degree),
            cond.A_max: Modulator.read_csv(sm.input.top, degree=cond.degree)}
    t0 = time.time()
    with open(sm.log[0], "w") as log:
        runs = figure_runs(cond, mods, sm.config["figures"],
                           progress=lambda name: print(f"{name}: {time.time() - t0:.1f} s", file=log, flush=True))
    write_runs(runs, sm.output.summary)


if __name__ == "__main__":
    main(snakemake)  # noqa: F821  (provided by Snakemake)
