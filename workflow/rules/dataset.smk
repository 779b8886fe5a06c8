# docs/protocol.md §1: CMA-ES chains over target speed; a dataset is both chains of one seed merged
# (or, where the record <condition>/chains/replaced.json says so, one of them replaced by a chain of
# another seed).


rule chain:
    input:
        start=lambda w: start_input(w.cond),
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
        # the plan while the Snakefile is read (chain_recorded_settings), also where there are
        # no records (a fresh clone) and whatever exists downstream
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
        # the dataset's own chains, or a replacement where the record
        # <condition>/chains/replaced.json names one
        up=lambda w: chain_summary(w.cond, w.seed, "up"),
        down=lambda w: chain_summary(w.cond, w.seed, "down"),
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


rule datasets:
    """Each dataset of the conditions run as one Parquet file (rule dataset; a git-ignored working
    copy, made on request: `snakemake datasets`). Nothing else reads it: the fits and the
    notebooks read the rows from the chains' parts, where they are stored once."""
    input:
        [f"{R}/{c}/datasets/seed{s}.parquet" for c in SEARCHED for s in seeds(c)],


rule chains:
    """Every chain of the conditions run (the study's compute, resumable from git): the
    study command of docs/study.md; `snakemake --cores 2` reaches them through the modulators anyway.
    The chains replaced in their datasets too: the dataset notebook reads their whole record."""
    input:
        [p for c in SEARCHED for p in chain_summaries(c, lost=True)],
