# protocol.md §1: CMA-ES chains over target speed; a dataset is both chains of one seed merged.


rule chain:
    input:
        start=lambda w: start_input(w.cond),
        # none: a chain folder made with other settings than config's stops the plan
        recorded=chain_recorded_settings,
    output:
        # the rows stay in the chain's parts/ (stored once, in git for the study); summary.json
        # lists them with their hashes and is written again by a rerun. The chain's
        # convergence.csv is deliberately not declared: Snakemake deletes a job's declared
        # outputs when it starts and again when it is stopped, and that log is the record of
        # every finished generation (the chain writes it from its checkpoint; readers go
        # through summary.json, written after it).
        summary=f"{CHAIN}/summary.json",
    log:
        f"{R}/logs/chain_{{cond}}_seed{{seed}}_{{direction}}.log",
    benchmark:
        f"{R}/benchmarks/chain_{{cond}}_seed{{seed}}_{{direction}}.tsv"
    wildcard_constraints:
        direction="up|down",
        seed=r"\d+",
    params:
        # the chain's settings, in Snakemake's records; a chain folder made with others stops
        # the plan (chain_recorded_settings), also where there are no records (a fresh clone)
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
