# The reproduction of Koseki, Hayashibe & Owaki (2024) as a data flow:
#   [start gait, for a condition the paper did not run] -> chains (condition x seed x direction)
#   -> merged dataset -> modulators per A
#   -> gait sweeps (A series, 56 substitutions, circuits), speed transitions
#   -> notebooks (figures, tables) -> REPORT.md
#
#   snakemake --cores 2                                   the paper's full study (config.yaml)
#   snakemake --cores 2 --configfile profiles/quick.yaml  a real but small study (17.5 min measured)
#   snakemake --cores 2 --configfile profiles/smoke.yaml  minutes; what CI runs
import sys

from snakemake.utils import min_version

from reflexlib.study import validate_config

min_version("9.0")

configfile: "config.yaml"


# a misspelled key or a bad value: named in a few lines, with its place and the keys allowed
# there (reflexlib.study.check_config); then Snakemake's validation against
# workflow/schemas/config.schema.yaml fills in the defaults (reflexlib.study.validate_config)
validate_config(config, root=workflow.basedir)
# settings of the execution, not of the study: out of config (and so out of results/config.json,
# which reflexlib.study.checkout compares), so that changing them reruns no job
PROGRESS_INTERVAL = config.pop("progress_interval")    # the terminal's progress lines
WORKERS = config.pop("workers")                        # processes of one heavy job: its threads


include: "workflow/rules/common.smk"
include: "workflow/rules/start.smk"
include: "workflow/rules/dataset.smk"
include: "workflow/rules/modulator.smk"
include: "workflow/rules/transitions.smk"
include: "workflow/rules/figures.smk"


rule all:
    input:
        f"{R}/REPORT.md",


onstart:
    start_progress(workflow.dag.jobs, PROGRESS_INTERVAL, workflow.dag.needrun_jobs(exclude_finished=False))


onsuccess:
    stop_progress()


onerror:
    stop_progress()
