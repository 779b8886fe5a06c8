# Shared names and checks. Conditions are data (config.yaml); everything below follows from them.
import glob
import json
import os
import re
import shlex

from reflexlib.modulator.figure_runs import run_names
from reflexlib.physics import params as reflexlib_params
from reflexlib.study import FAMILIES, format_A, load_condition

R = config["results"]
PY = sys.executable                      # papermill and scripts run in snakemake's own Python
ENV = "../envs/reflexlib.yaml"           # used only with --sdm conda
RUN = list(config["run"])

if not R.strip() or os.path.abspath(R) == os.path.abspath(os.sep):
    raise ValueError(f"config: results must name a directory for the run's products, got {R!r}")

for _name in RUN:
    if _name not in config["conditions"]:
        raise ValueError(f"config: run names condition {_name!r}, which is not under conditions: "
                         f"(have {sorted(config['conditions'])})")
if config["figure_condition"] not in RUN:
    raise ValueError(f"config: figure_condition {config['figure_condition']!r} is not among the "
                     f"conditions run: {RUN}")
FIG = config["figure_condition"]
# Every check of a condition's values beyond the schema's is the library's (reflexlib.study.condition).
# Its chains that lost walking are a fact of the results, not of the config: their record
# <results>/<condition>/chains/replaced.json is read here, once (reflexlib.study.load_condition).
COND = {}
for _name in RUN:
    try:
        COND[_name] = load_condition(config, _name)
    except ValueError as _e:
        raise ValueError(f"config: {_e}") from None
#: the conditions that search for their datasets (the others come with given modulators)
SEARCHED = [c for c in RUN if not COND[c].modulators]
#: the conditions whose start gait rule start finds before their chains (reflexlib.search.start)
FOUND_START = [c for c in SEARCHED if COND[c].start_search is not None]


def seeds(cond):
    return COND[cond].seeds


def swaps_run():
    """Whether the chain-swap check runs (figures.smk): the figure condition has
    datasets of its own, more than one."""
    return FIG in SEARCHED and len(seeds(FIG)) > 1


def chain_summary(cond, dataset, direction):
    """The summary.json of dataset ``dataset``'s ``direction`` chain (its replacement's where the
    record <condition>/chains/replaced.json replaces it: reflexlib.study.Condition.chain_folders)."""
    return f"{R}/{cond}/chains/{COND[cond].chain_folders(dataset)[direction]}/summary.json"


def chain_summaries(cond, lost=False):
    """The summary.json of every chain the datasets of ``cond`` merge; with ``lost`` also of the
    chains replaced (<condition>/chains/replaced.json), which stay as the record of the loss."""
    out = [chain_summary(cond, s, d) for s in seeds(cond) for d in ("up", "down")]
    if lost:
        out += [f"{R}/{cond}/chains/{r.lost}/summary.json" for r in COND[cond].replaced]
    return out


def A_values(cond):
    return [format_A(a) for a in COND[cond].A]


def get_modulator_source(cond, seed, A):
    """A modulator's input: the given CSV of a condition with given modulators, else its
    dataset's two chains (their summary.json files; the fit reads the rows from their parts, as
    the notebooks do). Not the merged working copy, which is not committed: a fresh clone would
    make it again, and a fit of it would then be made again too, with every gait table after
    it. A given CSV (the paper's published files, outside the checkout)
    is dated by its download, not by what it holds: its date is not a reason to rerun
    (ancient); another file named is."""
    given = COND[cond].modulators
    if given:
        return ancient(given[float(A)])
    return [chain_summary(cond, seed, d) for d in ("up", "down")]


def families(cond):
    return [f for f in FAMILIES if f != "substitution" or COND[cond].substitution]


def gait_params(cond, family):
    """What a gait table is made of beyond its inputs, for Snakemake's params check: the targets;
    for the substitutions of some of the parameters (config substitution: a list), also which.
    All 56 (substitution: true) add nothing, so the records of the runs made before still hold."""
    targets = list(COND[cond].gait_targets)
    names = COND[cond].substitution
    if family == "substitution" and len(names) < len(reflexlib_params.NAMES):
        return {"targets": targets, "substituted": list(names)}
    return targets


def get_gait_tables(cond):
    return [f"{R}/{cond}/gaits/seed{s}_{fam}.csv" for s in seeds(cond) for fam in families(cond)]


def chain_identity(cond, seed, direction):
    import json
    # a start file is named, not read (the start search may still have to write it), and is an input
    settings = COND[cond].chain_settings(int(seed), direction)
    return json.dumps(settings.identity(start_vector=settings.setup.start_file is None), sort_keys=True)


#: a chain's folder (rule chain)
CHAIN = f"{R}/{{cond}}/chains/seed{{seed}}_{{direction}}"


def chain_recorded_settings():
    """Checks, while the Snakefile is read, that every chain folder of the conditions run
    (<condition>/chains/seed<S>_<direction>, docs/protocol.md §1) that has a settings.json
    (written by the chain when it starts, committed with it) records the settings config gives
    that chain; else stops the plan before any job, naming each chain that differs and its keys.
    Snakemake sees a change of params only in its records, which a fresh clone has none of, and
    a finished chain has no input a change could date: the chain would stand, and its dataset be
    merged under settings it was not run with. Nor can the check be the chain job's, an input
    function of the chain rule, as it was: Snakemake drops the error of a job's input function
    wherever a file downstream of that job exists (a modulator, a notebook), takes that file as
    made by no job and leaves the chain and every job between out of the plan
    (snakemake.dag.DAG.update_, "No producers found, but file ... is present on disk"), so a
    study with its modulators made planned on without a word. Records outside chains/ (a
    condition's superseded/ folder) are not read."""
    differ = []
    for cond in RUN:
        chains = glob.escape(f"{R}/{cond}/chains")
        for recorded in sorted(glob.glob(f"{chains}/seed*_*/settings.json")):
            name = re.fullmatch(r"seed(\d+)_(up|down)", os.path.basename(os.path.dirname(recorded)))
            if name is None:            # not a folder rule chain writes
                continue
            with open(recorded) as f:
                old = json.load(f)
            new = json.loads(chain_identity(cond, *name.groups()))
            # a start file's values are not in config's identity (the file is the chain's input)
            diff = sorted(k for k, v in new.items() if old.get(k) != v)
            if diff:
                differ.append(f"{recorded} records other settings than config gives this chain "
                              f"(differing: {', '.join(diff)})")
    if differ:
        raise ValueError("\n".join(differ) + "\nchange them back, use another results directory, "
                         "or delete a chain's folder to run that chain again")


chain_recorded_settings()


def start_input(cond):
    """The start file a condition's chains start from ([] for one of the paper's start vectors)."""
    f = COND[cond].setup.start_file
    return [f] if f else []


def get_modulator(cond, seed, A):
    """The modulator CSV of one dataset and A (A as in file names: format_A) that gaits, figures
    and notebooks read: the fitted one, or a condition's given file in place (its checked copy is
    not committed, and a copy made again would rerun every job that reads it)."""
    if COND[cond].modulators:
        return get_modulator_source(cond, seed, A)
    return f"{R}/{cond}/modulators/seed{seed}_A{A}.csv"


def figure_run_summaries(wildcards=None):
    """The summary table of every dataset's traced runs of the figure condition (rule
    figure_traces, reflexlib.modulator.figure_runs), in seed order: notebooks 03 and 05 draw the first."""
    return [f"{R}/{FIG}/figure_runs/dataset{s}/summary.csv" for s in seeds(FIG)]


def figure_run_traces(wildcards=None):
    """Every dataset's traces of those runs (Parquet, one per run): what notebooks 03 and 05 plot.
    Git holds only the summaries (the traces are tens of MB a dataset), so a fresh clone makes
    them again before it draws those figures (docs/workflow.md, "A fresh clone")."""
    return [f"{R}/{FIG}/figure_runs/dataset{s}/{n}.parquet" for s in seeds(FIG)
            for n in run_names(config["figures"])]


def get_inputs_json(wildcards, input):
    """A rule's named inputs as JSON {name: path or [paths]}: the paths a notebook reads, passed
    as its papermill parameter inputs_json (notebooks build no path patterns of their own)."""
    return json.dumps({k: (str(v) if isinstance(v, str) else [str(x) for x in v])
                       for k, v in input.items()})


def notebook(name):
    """A figure group's notebook, an input of its rule: an edited notebook remakes its products."""
    return f"notebooks/{name}.ipynb"


def notebook_cmd():
    # -p results ... passes the run's locations, -p inputs_json the rule's named inputs; the
    # notebook reads config itself for the rest. Every path is quoted (:q): a results path with
    # a space or a ';' stays one argument
    return (f"{shlex.quote(PY)} -m papermill {{input.notebook:q}} {{output.nb:q}} -k python3 "
            "-p results {params.results:q} -p config_json {input.cfg:q} "
            "-p inputs_json {params.inputs:q} "
            "--cwd . --log-output --no-progress-bar > {log:q} 2>&1")


def shown(path, caption, category):
    """A figure or table shown by `snakemake --report`, its caption in workflow/report/CAPTION.rst."""
    return report(path, caption=f"../report/{caption}.rst", category=category)


# The study's progress on the terminal (reflexlib.search.progress): the plan of this run, from its jobs,
# then a line every progress_interval seconds from the Snakemake process itself (onstart: in the
# Snakefile; never for a dry run, --report or a cluster job, which run no hooks).
#: the kinds of product the progress line counts, by the rule that writes them
PLAN_KINDS = {"start": "start gaits", "dataset": "datasets", "modulator": "modulators",
              "gaits": "gait tables", "transitions": "transition tables", "nb_": "notebooks",
              "report": "report"}
PROGRESS = []


def study_chains():
    """Every chain of the conditions run, finished or not, {name: (folder, planned trials)}: the
    chains their datasets merge and those replaced (reflexlib status lists them all)."""
    out = {}
    for c in SEARCHED:
        for summary in chain_summaries(c, lost=True):
            folder = os.path.dirname(summary)
            seed, direction = os.path.basename(folder)[len("seed"):].split("_")
            out[os.path.relpath(folder, R)] = (folder, COND[c].chain_settings(int(seed), direction).trials)
    return dict(sorted(out.items()))


def write_study_plan(jobs, needrun=None):
    """Write this run's plan (reflexlib.search.progress.write_plan): each chain job with its planned
    trials, every chain of the study, and the first output of every other job of PLAN_KINDS (a
    gait table with its log) that is to run (``needrun``: those jobs of ``jobs``; None: all), so
    that a product already up to date is not counted as one still to make."""
    from reflexlib.search.progress import write_plan
    chains, products = {}, {k: [] for k in PLAN_KINDS.values()}
    needrun = None if needrun is None else set(needrun)
    for job in jobs:
        name, w = job.rule.name, job.wildcards
        kind = PLAN_KINDS.get("nb_" if name.startswith("nb_") else name)
        if name == "chain":
            folder = os.path.dirname(str(job.output[0]))
            trials = COND[w.cond].chain_settings(int(w.seed), w.direction).trials
            chains[os.path.relpath(folder, R)] = (folder, trials)
        elif kind is not None and (needrun is None or job in needrun):
            out = str(job.output[0])
            products[kind].append([out, str(job.log[0])] if name == "gaits" else out)
    return write_plan(R, dict(sorted(chains.items())),
                      {k: sorted(v) for k, v in products.items() if v}, study_chains())


def start_progress(jobs, interval, needrun=None):
    """Plan (``needrun``: the jobs of ``jobs`` to run), then report every ``interval`` s (0: no
    progress lines) through Snakemake's log."""
    from snakemake.logging import logger
    from reflexlib.search.progress import Reporter
    try:
        write_study_plan(jobs, needrun)
    except OSError as e:            # the plan only serves the progress lines: the run goes on
        logger.warning(f"study plan not written ({e}); the progress counts only the chains found")
    if not interval:
        return
    logger.info(f"study progress every {interval:g} s (config progress_interval); each chain's own "
                f"lines: {R}/logs/chain_<condition>_seed<S>_<direction>.log; "
                f"all of it: reflexlib status {shlex.quote(R)}")
    PROGRESS.append(Reporter(R, interval, emit=logger.info))
    PROGRESS[-1].start()


def stop_progress():
    """The last progress line, and the reporter's end (the workflow ended)."""
    while PROGRESS:
        PROGRESS.pop().stop()
