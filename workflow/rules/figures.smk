# One papermill notebook per figure group; each writes PNG+PDF figures to {R}/figures and its
# numbers to {R}/tables. The last rule writes REPORT.md and the manifest.

import json

from reflexlib.checkout import settle_checkout

NB = f"{R}/notebooks"
FIGS = f"{R}/figures"
TABS = f"{R}/tables"

# A fresh clone dates every file by its checkout: give the committed files the age of their last
# commit, so that a committed, up-to-date run plans no job (once, before Snakemake has records
# here, and only for the config the run was made with; reflexlib.checkout)
settle_checkout(workflow.basedir, os.path.abspath(f"{R}/config.json"), config)


def notebook_modulator(cond, seed, A):
    """The modulator CSV a notebook reads: a condition's given file in place (so that a notebook
    rerun does not copy it again, which would rerun every gait made from it), else the fitted one."""
    return get_modulator_source(cond, seed, A) if COND[cond].modulators else get_modulator(cond, seed, A)


rule config_snapshot:
    """The validated config (with its defaults filled) that every notebook reads; a change of
    the config reruns it, and so every notebook."""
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
        cfg=f"{R}/config.json",
        data=lambda w: [f"{R}/{c}/datasets/seed{s}.parquet" for c in SEARCHED for s in seeds(c)],
        conv=lambda w: [f"{R}/{c}/chains/seed{s}_{d}/convergence.csv" for c in SEARCHED for s in seeds(c)
                        for d in ("up", "down")],
    output:
        nb=f"{NB}/01_dataset.ipynb",
        fig6=f"{FIGS}/fig06_dataset.png",
        s1=f"{FIGS}/figS1_convergence.png",
        table=f"{TABS}/dataset_summary.csv",
    params:
        results=lambda w, input: os.path.dirname(input.cfg),
        inputs=get_inputs_json,
    log:
        f"{R}/logs/nb_dataset.log",
    conda:
        ENV
    shell:
        notebook_cmd("01_dataset")


rule nb_pwls:
    input:
        cfg=f"{R}/config.json",
        data=lambda w: [f"{R}/{FIG}/datasets/seed{seeds(FIG)[0]}.parquet"] if FIG in SEARCHED else [],
        mods=lambda w: [notebook_modulator(FIG, seeds(FIG)[0], a) for a in A_values(FIG)],
    output:
        nb=f"{NB}/02_pwls.ipynb",
        fig5=f"{FIGS}/fig05_pwls_toy.png",
        fig4=f"{FIGS}/fig04_modulator.png",
    params:
        results=lambda w, input: os.path.dirname(input.cfg),
        inputs=get_inputs_json,
    log:
        f"{R}/logs/nb_pwls.log",
    conda:
        ENV
    shell:
        notebook_cmd("02_pwls")


rule figure_traces:
    """The traced runs of Figs 7-9 and 15-17 (reflexlib.figure_runs), so that notebooks 03 and
    05 only plot."""
    input:
        base=lambda w: get_modulator(FIG, seeds(FIG)[0], format_A(1)),
        top=lambda w: get_modulator(FIG, seeds(FIG)[0], format_A(COND[FIG].A_max)),
    output:
        summary=get_figure_runs()[0],
        traces=get_figure_runs()[1:],
    log:
        f"{R}/logs/figure_traces.log",
    params:
        figures=json.dumps(config["figures"], sort_keys=True),
        setup=lambda w: json.dumps(COND[FIG].setup.to_dict(), sort_keys=True),
        protocol=lambda w: str(COND[FIG].protocol),
    conda:
        ENV
    script:
        "../scripts/figure_traces.py"


rule nb_gaits:
    input:
        cfg=f"{R}/config.json",
        runs=get_figure_runs()[0],
    output:
        nb=f"{NB}/03_gaits.ipynb",
        fig7=f"{FIGS}/fig07_snapshots.png",
        fig8=f"{FIGS}/fig08_gait_cycle.png",
        fig9=f"{FIGS}/fig09_speed_control.png",
        table8=f"{TABS}/fig08_correlation.csv",
        table9=f"{TABS}/fig09_tracking.csv",
    params:
        results=lambda w, input: os.path.dirname(input.cfg),
        inputs=get_inputs_json,
    log:
        f"{R}/logs/nb_gaits.log",
    conda:
        ENV
    shell:
        notebook_cmd("03_gaits")


rule nb_cot:
    input:
        cfg=f"{R}/config.json",
        gaits=lambda w: [f"{R}/{FIG}/gaits/seed{s}_A.csv" for s in seeds(FIG)],
    output:
        nb=f"{NB}/04_cot.ipynb",
        fig10=f"{FIGS}/fig10_cot.png",
        table=f"{TABS}/fig10_relative_integrated_cot.csv",
        gaits=f"{TABS}/generated_gaits.csv",
    params:
        results=lambda w, input: os.path.dirname(input.cfg),
        inputs=get_inputs_json,
    log:
        f"{R}/logs/nb_cot.log",
    conda:
        ENV
    shell:
        notebook_cmd("04_cot")


rule nb_circuits:
    input:
        cfg=f"{R}/config.json",
        gaits=lambda w: [f"{R}/{FIG}/gaits/seed{s}_{fam}.csv" for s in seeds(FIG)
                         for fam in families(FIG) if fam != "A"],
        mods=lambda w: [notebook_modulator(FIG, seeds(FIG)[0], a) for a in A_values(FIG)],
        runs=get_figure_runs()[0],
    output:
        nb=f"{NB}/05_circuits.ipynb",
        fig11=f"{FIGS}/fig11_substitution.png",
        fig14=f"{FIGS}/fig14_circuits.png",
        fig15=f"{FIGS}/fig15_muscle_energy.png",
        fig16=f"{FIGS}/fig16_activation.png",
        fig17=f"{FIGS}/fig17_hfl_swing.png",
        ranking=f"{TABS}/fig12_substitution_ranking.csv",
        circuits=f"{TABS}/fig14_circuits.csv",
        energy=f"{TABS}/fig15_muscle_energy.csv",
    params:
        results=lambda w, input: os.path.dirname(input.cfg),
        inputs=get_inputs_json,
    log:
        f"{R}/logs/nb_circuits.log",
    conda:
        ENV
    shell:
        notebook_cmd("05_circuits")


rule nb_robustness:
    input:
        cfg=f"{R}/config.json",
        gaits=lambda w: [f"{R}/{c}/gaits/seed{s}_circuits.csv" for c in RUN for s in seeds(c)],
    output:
        nb=f"{NB}/06_robustness.ipynb",
        fig18=f"{FIGS}/fig18_robustness.png",
        table=f"{TABS}/fig18_robustness.csv",
    params:
        results=lambda w, input: os.path.dirname(input.cfg),
        inputs=get_inputs_json,
    log:
        f"{R}/logs/nb_robustness.log",
    conda:
        ENV
    shell:
        notebook_cmd("06_robustness")


rule report:
    input:
        rules.nb_dataset.output,
        rules.nb_pwls.output,
        rules.nb_gaits.output,
        rules.nb_cot.output,
        rules.nb_circuits.output,
        rules.nb_robustness.output,
        rules.nb_transitions.output,
    output:
        report=f"{R}/REPORT.md",
        manifest=f"{R}/manifest.json",
    log:
        f"{R}/logs/report.log",
    params:
        results=lambda w, output: os.path.dirname(output.report),
    conda:
        ENV
    script:
        "../scripts/report.py"
