# Shared names and checks. Conditions are data (config.yaml); everything below follows from them.
import os
import shlex

from reflexlib.study import FAMILIES, condition, format_A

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
COND = {}
for _name in RUN:
    try:
        COND[_name] = condition(config, _name)
    except ValueError as _e:
        raise ValueError(f"config: {_e}") from None
#: the conditions that search for their datasets (the others come with given modulators)
SEARCHED = [c for c in RUN if not COND[c].modulators]


def seeds(cond):
    return COND[cond].seeds


def A_values(cond):
    return [format_A(a) for a in COND[cond].A]


def modulator_source(cond, seed, A):
    """A modulator's input: the given CSV of a condition with given modulators, else its dataset."""
    given = COND[cond].modulators
    if given:
        return given[float(A)]
    return f"{R}/{cond}/datasets/seed{seed}.parquet"


def families(cond):
    return [f for f in FAMILIES if f != "substitution" or COND[cond].substitution]


def all_gait_tables(cond):
    return [f"{R}/{cond}/gaits/seed{s}_{fam}.csv" for s in seeds(cond) for fam in families(cond)]


def chain_identity(cond, seed, direction):
    import json
    return json.dumps(COND[cond].chain_settings(int(seed), direction).identity(), sort_keys=True)


def notebook_cmd(name):
    # -p results ... passes the run's locations; the notebook reads config itself for the rest
    # every path is quoted (:q): a results path with a space or a ';' stays one argument
    return (f"{shlex.quote(PY)} -m papermill notebooks/{name}.ipynb {{output.nb:q}} -k python3 "
            "-p results {params.results:q} -p config_json {input.cfg:q} "
            "--cwd . --log-output --no-progress-bar > {log:q} 2>&1")


