"""Rule chain_swaps: which chain makes a dataset's modulator walk badly (reflexlib.modulator.swaps; beyond
the paper): the A = 1 gaits of the dataset refitted with each other dataset's up or down chain,
and the samples per chain target and per speed of every dataset, beside the published logs."""
import time

import numpy as np
import pandas as pd

from reflexlib.study.paths import resolve
from reflexlib.search import read_dataset
from reflexlib.study import load_condition
from reflexlib.modulator.swaps import samples_by_target, speed_bins, swap_gaits


def main(sm):
    cond = load_condition(sm.config, sm.config["figure_condition"])
    d = int(sm.config["chain_swaps"]["dataset"])
    folders = {s: cond.chain_folders(s) for s in cond.seeds}
    own = folders[d]
    pairs = [(own["up"], own["down"])]            # the dataset itself, then each swap
    for s in cond.seeds:
        if s != d:
            pairs += [(own["up"], folders[s]["down"]), (folders[s]["up"], own["down"])]
    combos = {f"{up} + {down}": (up, down) for up, down in pairs}
    chains = resolve(sm.config["results"]) / cond.name / "chains"
    t0 = time.time()
    with open(sm.log[0], "w") as log:
        print(f"dataset {d}: combos {combos}", file=log, flush=True)
        g = swap_gaits(chains, combos, cond, workers=sm.threads, cache_dir=sm.params.cache,
                       progress=lambda k, n: print(f"{k}/{n} gaits, {time.time() - t0:.0f} s", file=log, flush=True))
    g.insert(0, "dataset", d)
    g.to_csv(sm.output.gaits, index=False)
    datasets = {s: read_dataset(chains / f["up"], chains / f["down"]) for s, f in folders.items()}
    by_target = samples_by_target(datasets)
    logs = sm.config.get("published_logs")
    if logs and resolve(logs).exists():       # the published chains' own numbers, same dataset number
        pub = pd.read_csv(resolve(logs))
        pub = pub[pub["condition"] == "normal"].rename(columns={"walking_samples": "published_n",
                                                                "speed_median": "published_speed_median"})
        pub["target"] = pub["target"].round(3)
        by_target["target"] = by_target["target"].round(3)
        by_target = by_target.merge(pub[["dataset", "chain", "target", "published_n", "published_speed_median"]],
                                    on=["dataset", "chain", "target"], how="left")
    by_target.to_csv(sm.output.by_target, index=False)
    speed_bins(datasets, np.round(np.arange(0.5, 1.7, 0.05), 2)).to_csv(sm.output.by_speed, index=False)


if __name__ == "__main__":      # worker processes re-import this file under another name
    main(snakemake)  # noqa: F821  (provided by Snakemake)
