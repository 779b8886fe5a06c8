"""Rule gaits: the generated gaits of one gait family of one dataset (docs/protocol.md §3–§4)."""
import time

from reflexlib.modulator.gait import gait_sweep
from reflexlib.modulator.pwls import Modulator
from reflexlib.study import condition, families, format_A


def main(sm):
    cond = condition(sm.config, sm.wildcards.cond)
    mods = {a: Modulator.read_csv(next(p for p in sm.input if p.endswith(f"_A{format_A(a)}.csv")),
                                  degree=cond.degree)
            for a in cond.A}
    variants = families(cond, mods)[sm.wildcards.family]
    t0 = time.time()
    with open(sm.log[0], "w") as log:
        def progress(done, total):
            if done == total or done % 20 == 0:
                print(f"{done}/{total} gaits, {time.time() - t0:.0f} s", file=log, flush=True)

        table = gait_sweep(variants, cond.gait_targets, setup=cond.setup, protocol=cond.protocol,
                           workers=sm.threads, cache_dir=sm.params.cache, progress=progress)
    table.insert(0, "dataset", int(sm.wildcards.seed))
    table.insert(0, "condition", cond.name)
    table.to_csv(sm.output[0], index=False)


if __name__ == "__main__":      # worker processes re-import this file under another name
    main(snakemake)  # noqa: F821  (provided by Snakemake)
