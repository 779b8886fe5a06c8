"""Rule transitions: the speed-transition study of one modulator (reflexlib.modulator.transitions)."""
import time

from reflexlib.modulator.pwls import Modulator
from reflexlib.study import condition
from reflexlib.modulator.transitions import TransitionSettings, run_study


def main(sm):
    cond = condition(sm.config, sm.wildcards.cond)
    settings = TransitionSettings.from_config(sm.config["transitions"])
    mod = Modulator.read_csv(sm.input[0])
    t0 = time.time()
    with open(sm.log[0], "w") as log:
        print(f"{cond.name} dataset {sm.wildcards.seed}, A = {sm.wildcards.A}: {settings}", file=log,
              flush=True)

        def progress(done, total):
            if done == total or done % 50 == 0:
                print(f"{done}/{total} runs, {time.time() - t0:.0f} s", file=log, flush=True)

        baselines, runs = run_study(mod, settings, setup=cond.setup, protocol=cond.protocol,
                                    workers=sm.threads, progress=progress)
        print(f"{int(runs.success.sum())}/{len(runs)} runs succeeded; {time.time() - t0:.0f} s",
              file=log)
    for df in (baselines, runs):
        df.insert(0, "A", float(sm.wildcards.A))
        df.insert(0, "dataset", int(sm.wildcards.seed))
        df.insert(0, "condition", cond.name)
    baselines.to_csv(sm.output.baselines, index=False)
    runs.to_csv(sm.output.runs, index=False)


if __name__ == "__main__":      # worker processes re-import this file under another name
    main(snakemake)  # noqa: F821  (provided by Snakemake)
