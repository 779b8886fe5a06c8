# Beyond the paper: how fast can a modulator change the walker's speed? (reflexlib.modulator.transitions)
# One job per studied modulator (the figure condition's first dataset, each A of
# config["transitions"]["A"]), then notebook 07 for the figures and tables. Included before
# figures.smk, whose report rule waits for notebook 07.
import json

TR_A = [format_A(a) for a in config["transitions"]["A"]]
for _a in config["transitions"]["A"]:
    if float(_a) not in COND[FIG].A:
        raise ValueError(f"config: transitions.A has {_a}, which is not an A of the figure condition "
                         f"{FIG!r} (its A: {list(COND[FIG].A)})")


rule transitions:
    input:
        lambda w: get_modulator(w.cond, w.seed, w.A),
    output:
        runs=f"{R}/{{cond}}/transitions/seed{{seed}}_A{{A}}_runs.csv",
        baselines=f"{R}/{{cond}}/transitions/seed{{seed}}_A{{A}}_baselines.csv",
    log:
        f"{R}/logs/transitions_{{cond}}_seed{{seed}}_A{{A}}.log",
    benchmark:
        f"{R}/benchmarks/transitions_{{cond}}_seed{{seed}}_A{{A}}.tsv"
    wildcard_constraints:
        seed=r"\d+",
    params:
        settings=lambda w: json.dumps(config["transitions"], sort_keys=True),
        protocol=lambda w: str(COND[w.cond].protocol),
    threads: WORKERS
    conda:
        ENV
    script:
        "../scripts/transitions.py"


rule nb_transitions:
    input:
        notebook=notebook("07_transitions"),
        cfg=f"{R}/config.json",
        runs=[f"{R}/{FIG}/transitions/seed{seeds(FIG)[0]}_A{a}_runs.csv" for a in TR_A],
        baselines=[f"{R}/{FIG}/transitions/seed{seeds(FIG)[0]}_A{a}_baselines.csv" for a in TR_A],
    output:
        nb=f"{R}/notebooks/07_transitions.ipynb",
        # shown by `snakemake --report` (captions in workflow/report/)
        success=report(f"{R}/figures/transitions_success.png", caption="../report/transitions_success.rst",
                       category="7 Speed transitions (beyond the paper)"),
        settling=report(f"{R}/figures/transitions_settling.png", caption="../report/transitions_settling.rst",
                        category="7 Speed transitions (beyond the paper)"),
        summary=report(f"{R}/tables/transitions_summary.csv", caption="../report/transitions_summary.rst",
                       category="7 Speed transitions (beyond the paper)"),
        headline=f"{R}/tables/transitions_headline.csv",
    params:
        results=lambda w, input: os.path.dirname(input.cfg),
        inputs=get_inputs_json,
    log:
        f"{R}/logs/nb_transitions.log",
    conda:
        ENV
    shell:
        notebook_cmd()
