"""Rule modulator: the PWLS modulator of one dataset for one A (docs/protocol.md §2), read from the
dataset's two chains, or a given modulator (a condition with ``modulators:``, e.g. the paper's
published ones), checked and copied.

Beside the CSV goes the fit's record (``reflexlib.modulator.pwls.fit_record_path``): A, M, samples and the
speed span of the data, so gaits outside it warn. A given modulator keeps the record it came with
(none for the published files: span unknown)."""
import warnings
from pathlib import Path

from reflexlib.modulator.pwls import Modulator, fit_modulator
from reflexlib.search import read_dataset
from reflexlib.study import condition


def main(sm):
    cond = condition(sm.config, sm.wildcards.cond)
    A = float(sm.wildcards.A)
    with open(sm.log[0], "w") as log:
        if cond.modulators:
            mod = Modulator.read_csv(sm.input[0], degree=cond.degree)
            mod.to_csv(sm.output.csv)
            span = "unknown" if mod.speed_range is None else "{:.3f}-{:.3f} m/s".format(*mod.speed_range)
            print(f"given modulator for A={A:g}: {sm.input[0]} (speed span of its data: {span})", file=log)
            return
        # the dataset's rows from its chains' parts (the same frame as rule dataset's merge)
        ds = read_dataset(*(Path(p).parent for p in sm.input))
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            mod = fit_modulator(ds, A, degree=cond.degree, M=cond.M)
        for w in caught:
            print(f"warning: {w.message}", file=log)
        print(f"{len(ds)} samples, speeds {ds.speed.min():.3f}-{ds.speed.max():.3f} m/s, A={A:g}", file=log)
    mod.to_csv(sm.output.csv)             # and its record, sm.output.fit


if __name__ == "__main__":
    main(snakemake)  # noqa: F821  (provided by Snakemake)
