# protocol.md §1: CMA-ES chains over target speed; a dataset is both chains of one seed merged.


CHAIN = f"{R}/{{cond}}/chains/seed{{seed}}_{{direction}}"


def chain_recorded_settings(w):
    """No input: checks that a chain folder either is new or records (in its settings.json,
    written by the chain and committed with it) the settings config gives it, else stops the
    plan naming what differs. Snakemake sees a change of params only in its records, which a
    fresh clone has none of, and a finished chain has no input a change could date: the chain
    would stand, and its dataset be merged under settings it was not run with. Where Snakemake
    has records the chain would be planned and then refuse to resume (reflexlib.search
    .load_checkpoint, with the same advice); the plan stops before any job in both cases."""
    folder = CHAIN.format(**w)
    recorded = os.path.join(folder, "settings.json")
    if os.path.exists(recorded):
        with open(recorded) as f:
            old = json.load(f)
        new = json.loads(chain_identity(w.cond, w.seed, w.direction))
        # a start file's values are not in config's identity (the file is the chain's input)
        diff = sorted(k for k, v in new.items() if old.get(k) != v)
        if diff:
            raise ValueError(f"{recorded} records other settings than config gives this chain "
                             f"(differing: {', '.join(diff)}): change them back, use another "
                             f"results directory, or delete {folder} to run the chain again")
    return []


rule chain:
    input:
        start=lambda w: start_input(w.cond),
        # none: a chain folder made with other settings than config's stops the plan
        recorded=chain_recorded_settings,
    output:
        # the rows stay in the chain's parts/ (stored once, in git for the study); summary.json
        # lists them with their hashes, and both files are written again by a rerun
        summary=f"{CHAIN}/summary.json",
        convergence=f"{CHAIN}/convergence.csv",
    log:
        f"{R}/logs/chain_{{cond}}_seed{{seed}}_{{direction}}.log",
    benchmark:
        f"{R}/benchmarks/chain_{{cond}}_seed{{seed}}_{{direction}}.tsv"
    wildcard_constraints:
        direction="up|down",
        seed=r"\d+",
    params:
        # the chain's settings: a change in config reruns the job (and its checkpoint refuses
        # to resume under other settings, naming what differs)
        settings=lambda w: chain_identity(w.cond, w.seed, w.direction),
    threads: WORKERS
    resources:
        runtime=24 * 60,
    conda:
        ENV
    script:
        "../scripts/chain.py"


rule dataset:
    input:
        up=f"{R}/{{cond}}/chains/seed{{seed}}_up/summary.json",
        down=f"{R}/{{cond}}/chains/seed{{seed}}_down/summary.json",
    output:
        f"{R}/{{cond}}/datasets/seed{{seed}}.parquet",
    log:
        f"{R}/logs/dataset_{{cond}}_seed{{seed}}.log",
    wildcard_constraints:
        seed=r"\d+",
    conda:
        ENV
    script:
        "../scripts/merge.py"
