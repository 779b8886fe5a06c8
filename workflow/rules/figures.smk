# One papermill notebook per figure group; each writes PNG+PDF figures to {R}/figures and its
# numbers to {R}/tables. The last rule writes REPORT.md and the manifest. The figures and main
# tables are report outputs too: `snakemake --report report.html` (captions in workflow/report/).

import json

from reflexlib.study.checkout import settle_checkout

NB = f"{R}/notebooks"
FIGS = f"{R}/figures"
TABS = f"{R}/tables"

# A fresh clone dates every file by its checkout: give the committed files the age of their
# commits (the run's files: the run's last commit), so that a committed, up-to-date run plans no
# job (while Snakemake has no records here; what a config other than the run's changes is made
# again: reflexlib.study.checkout)
settle_checkout(workflow.basedir, R, config, workflow.configfiles)


#: the figure groups of `snakemake --report` (one notebook each)
DATASETS, PWLS, GAITS, COT, CIRCUITS, ROBUSTNESS = (
    "1 Datasets (Figs 6, S1)", "2 PWLS modulators (Figs 4-5)", "3 Gaits and speed control (Figs 7-9)",
    "4 CoT against A (Fig 10)", "5 Substitution and circuits (Figs 11-17)", "6 Robustness (Fig 18)")

report: "../report/workflow.rst"


rule config_snapshot:
    """The validated config (with its defaults filled) that every notebook reads; a change of
    the config reruns it, and so every notebook: an edited config file by its date (also in a
    fresh clone, which has no records of params), any other change by its params."""
    input:
        configs=[os.path.relpath(f) for f in workflow.configfiles],
    output:
        f"{R}/config.json",
    log:
        f"{R}/logs/config_snapshot.log",
    params:
        config=json.dumps(config, sort_keys=True),
    run:
        import json
        with open(output[0], "w") as f:
            json.dump(config, f, indent=1)


rule nb_dataset:
    input:
        notebook=notebook("01_dataset"),
        cfg=f"{R}/config.json",
        # each chain's summary.json: written after its convergence.csv and its parts, which the
        # notebook reads (the datasets' rows are read from the parts, not from the merged working
        # copy, so a fresh clone makes no merge; the chains replaced too: their logs are the
        # record of the loss, and their seconds the study's)
        chains=lambda w: [p for c in SEARCHED for p in chain_summaries(c, lost=True)],
        # the committed step-cost measurements of the efficiency column (one per window measured,
        # named by date and CPU) and the record of the chains' early runs' CPUs, where there are
        efficiency=lambda w: sorted(glob.glob(f"{R}/benchmarks/study_efficiency*.json")),
        machines=lambda w: [p for c in SEARCHED if os.path.exists(p := f"{R}/{c}/chains/machines.json")],
    output:
        nb=f"{NB}/01_dataset.ipynb",
        fig6=shown(f"{FIGS}/fig06_dataset.png", "fig06", DATASETS),
        by_target=shown(f"{FIGS}/fig06_walking_by_target.png", "fig06_by_target", DATASETS),
        s1=shown(f"{FIGS}/figS1_convergence.png", "figS1", DATASETS),
        table=shown(f"{TABS}/dataset_summary.csv", "dataset_summary", DATASETS),
    params:
        results=lambda w, input: os.path.dirname(input.cfg),
        inputs=get_inputs_json,
    log:
        f"{R}/logs/nb_dataset.log",
    conda:
        ENV
    shell:
        notebook_cmd()


rule nb_pwls:
    input:
        notebook=notebook("02_pwls"),
        cfg=f"{R}/config.json",
        # the dataset's chains (its rows are read from their parts)
        data=lambda w: [chain_summary(FIG, seeds(FIG)[0], d) for d in ("up", "down")] if FIG in SEARCHED else [],
        mods=lambda w: [get_modulator(FIG, seeds(FIG)[0], a) for a in A_values(FIG)],
    output:
        nb=f"{NB}/02_pwls.ipynb",
        fig5=shown(f"{FIGS}/fig05_pwls_toy.png", "fig05", PWLS),
        fig4=shown(f"{FIGS}/fig04_modulator.png", "fig04", PWLS),
        fig4all=shown(f"{FIGS}/fig04_modulator_all.png", "fig04_all", PWLS),
    params:
        results=lambda w, input: os.path.dirname(input.cfg),
        inputs=get_inputs_json,
    log:
        f"{R}/logs/nb_pwls.log",
    conda:
        ENV
    shell:
        notebook_cmd()


rule figure_traces:
    """The traced runs of Figs 7-9 and 15-17 of one dataset (reflexlib.modulator.figure_runs), so that
    notebooks 03 and 05 only plot: every dataset's, the first drawn, all judged (n = datasets)."""
    input:
        base=lambda w: get_modulator(FIG, w.seed, format_A(1)),
        top=lambda w: get_modulator(FIG, w.seed, format_A(COND[FIG].A_max)),
    output:
        summary=f"{R}/{FIG}/figure_runs/dataset{{seed}}/summary.csv",
        traces=[f"{R}/{FIG}/figure_runs/dataset{{seed}}/{n}.parquet" for n in run_names(config["figures"])],
    log:
        f"{R}/logs/figure_traces_dataset{{seed}}.log",
    wildcard_constraints:
        seed=r"\d+",
    params:
        figures=json.dumps(config["figures"], sort_keys=True),
        setup=lambda w: json.dumps(COND[FIG].setup.to_dict(), sort_keys=True),
        protocol=lambda w: str(COND[FIG].protocol),
    conda:
        ENV
    script:
        "../scripts/figure_traces.py"


#: the chain-swap check's tables (rule chain_swaps), when it runs
SWAP_TABLES = [f"{TABS}/{n}.csv" for n in ("chain_swaps", "samples_by_target", "samples_by_speed")]


rule chain_swaps:
    """Beyond the paper (reflexlib.modulator.swaps): the A = 1 gaits of dataset chain_swaps.dataset refitted
    with each other dataset's up or down chain, and every dataset's samples per chain target and
    per speed, beside the published logs (REPORT.md: why that dataset's modulator walks worst)."""
    input:
        chains=lambda w: [p for p in chain_summaries(FIG)],
    output:
        gaits=SWAP_TABLES[0],
        by_target=SWAP_TABLES[1],
        by_speed=SWAP_TABLES[2],
    log:
        f"{R}/logs/chain_swaps.log",
    params:
        cache=f"{R}/cache/gaits",
        swaps=json.dumps(config["chain_swaps"], sort_keys=True),
        targets=lambda w: list(COND[FIG].gait_targets),
        protocol=lambda w: str(COND[FIG].protocol),
    threads: WORKERS
    conda:
        ENV
    script:
        "../scripts/chain_swaps.py"


rule nb_gaits:
    input:
        notebook=notebook("03_gaits"),
        cfg=f"{R}/config.json",
        runs=figure_run_summaries,
        traces=figure_run_traces,
    output:
        nb=f"{NB}/03_gaits.ipynb",
        fig7=shown(f"{FIGS}/fig07_snapshots.png", "fig07", GAITS),
        fig8=shown(f"{FIGS}/fig08_gait_cycle.png", "fig08", GAITS),
        fig9=shown(f"{FIGS}/fig09_speed_control.png", "fig09", GAITS),
        table8=shown(f"{TABS}/fig08_correlation.csv", "fig08_table", GAITS),
        table9=shown(f"{TABS}/fig09_tracking.csv", "fig09_table", GAITS),
    params:
        results=lambda w, input: os.path.dirname(input.cfg),
        inputs=get_inputs_json,
    log:
        f"{R}/logs/nb_gaits.log",
    conda:
        ENV
    shell:
        notebook_cmd()


rule nb_cot:
    input:
        notebook=notebook("04_cot"),
        cfg=f"{R}/config.json",
        gaits=lambda w: [f"{R}/{FIG}/gaits/seed{s}_A.csv" for s in seeds(FIG)],
    output:
        nb=f"{NB}/04_cot.ipynb",
        fig10=shown(f"{FIGS}/fig10_cot.png", "fig10", COT),
        table=shown(f"{TABS}/fig10_relative_integrated_cot.csv", "fig10_table", COT),
        gaits=shown(f"{TABS}/generated_gaits.csv", "generated_gaits", COT),
    params:
        results=lambda w, input: os.path.dirname(input.cfg),
        inputs=get_inputs_json,
    log:
        f"{R}/logs/nb_cot.log",
    conda:
        ENV
    shell:
        notebook_cmd()


rule nb_circuits:
    input:
        notebook=notebook("05_circuits"),
        cfg=f"{R}/config.json",
        gaits=lambda w: [f"{R}/{FIG}/gaits/seed{s}_{fam}.csv" for s in seeds(FIG)
                         for fam in families(FIG) if fam != "A"],
        mods=lambda w: [get_modulator(FIG, seeds(FIG)[0], a) for a in A_values(FIG)],
        runs=figure_run_summaries,
        traces=figure_run_traces,
    output:
        nb=f"{NB}/05_circuits.ipynb",
        fig11=shown(f"{FIGS}/fig11_substitution.png", "fig11", CIRCUITS),
        fig14=shown(f"{FIGS}/fig14_circuits.png", "fig14", CIRCUITS),
        fig15=shown(f"{FIGS}/fig15_muscle_energy.png", "fig15", CIRCUITS),
        fig16=shown(f"{FIGS}/fig16_activation.png", "fig16", CIRCUITS),
        fig17=shown(f"{FIGS}/fig17_hfl_swing.png", "fig17", CIRCUITS),
        ranking=shown(f"{TABS}/fig12_substitution_ranking.csv", "fig12_table", CIRCUITS),
        circuits=shown(f"{TABS}/fig14_circuits.csv", "fig14_table", CIRCUITS),
        energy=shown(f"{TABS}/fig15_muscle_energy.csv", "fig15_table", CIRCUITS),
        swing=shown(f"{TABS}/fig17_hfl_swing.csv", "fig17_table", CIRCUITS),
    params:
        results=lambda w, input: os.path.dirname(input.cfg),
        inputs=get_inputs_json,
    log:
        f"{R}/logs/nb_circuits.log",
    conda:
        ENV
    shell:
        notebook_cmd()


rule nb_robustness:
    input:
        notebook=notebook("06_robustness"),
        cfg=f"{R}/config.json",
        gaits=lambda w: [f"{R}/{c}/gaits/seed{s}_circuits.csv" for c in RUN for s in seeds(c)],
    output:
        nb=f"{NB}/06_robustness.ipynb",
        fig18=shown(f"{FIGS}/fig18_robustness.png", "fig18", ROBUSTNESS),
        table=shown(f"{TABS}/fig18_robustness.csv", "fig18_table", ROBUSTNESS),
    params:
        results=lambda w, input: os.path.dirname(input.cfg),
        inputs=get_inputs_json,
    log:
        f"{R}/logs/nb_robustness.log",
    conda:
        ENV
    shell:
        notebook_cmd()


rule report:
    input:
        rules.nb_dataset.output,
        rules.nb_pwls.output,
        rules.nb_gaits.output,
        rules.nb_cot.output,
        rules.nb_circuits.output,
        rules.nb_robustness.output,
        rules.nb_transitions.output,
        swaps=SWAP_TABLES if swaps_run() else [],
    output:
        report=f"{R}/REPORT.md",
        manifest=f"{R}/manifest.json",
        claims=f"{TABS}/claims.csv",
    log:
        f"{R}/logs/report.log",
    params:
        results=lambda w, output: os.path.dirname(output.report),
    conda:
        ENV
    script:
        "../scripts/report.py"
