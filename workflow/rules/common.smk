# Shared names and checks. Conditions are data (config.yaml); everything below follows from them.
import os
import shlex

from reflexlib.study import FAMILIES, condition, format_A

R = config["results"]
PY = sys.executable                      # papermill and scripts run in snakemake's own Python
ENV = "../envs/reflexlib.yaml"           # used only with --sdm conda
RUN = list(config["run"])
MAX_TARGETS = 100                        # per chain; the paper's have 8 and 9

if not R.strip() or os.path.abspath(R) == os.path.abspath(os.sep):
    raise ValueError(f"config: results must name a directory for the run's products, got {R!r}")

for _name in RUN:
    if _name not in config["conditions"]:
        raise ValueError(f"config: run names condition {_name!r}, which is not under conditions: "
                         f"(have {sorted(config['conditions'])})")
    _c = config["conditions"][_name]
    if not _c.get("modulators") and 1 not in _c["A"]:
        raise ValueError(f"config: conditions.{_name}.A must include 1 (the baseline), got {_c['A']}")
    if _c["mu"] > _c["popsize"]:
        raise ValueError(f"config: conditions.{_name}.mu ({_c['mu']}) exceeds popsize ({_c['popsize']})")
    if not _c["cot_range"][0] < _c["cot_range"][1]:
        raise ValueError(f"config: conditions.{_name}.cot_range must be [v_min, v_max] with v_min < v_max")
    if _c.get("modulators"):
        continue
    _ch = _c["chains"]
    for _d in ("up", "down"):
        _n = abs(_ch[_d][1] - _ch[_d][0]) / _ch["step"]
        if round(_n) + 1 > MAX_TARGETS:
            raise ValueError(f"config: conditions.{_name}.chains.step {_ch['step']:g} gives "
                             f"{round(_n) + 1:,} targets for the {_d} chain {_ch[_d]} (at most {MAX_TARGETS})")
        if abs(_n - round(_n)) > 1e-6:
            raise ValueError(f"config: conditions.{_name}.chains.step {_ch['step']:g} does not divide "
                             f"the {_d} chain's span {_ch[_d]}")
    # a degree-D fit needs D + 1 distinct speeds; a dataset's samples gather around its targets
    _targets = sum(round(abs(_ch[d][1] - _ch[d][0]) / _ch["step"]) + 1 for d in ("up", "down"))
    if _c["degree"] + 1 > _targets:
        raise ValueError(f"config: conditions.{_name}.degree {_c['degree']} is too high for the "
                         f"samples: a degree-{_c['degree']} modulator needs at least {_c['degree'] + 1} "
                         f"target speeds, the chains have {_targets}")
if config["figure_condition"] not in RUN:
    raise ValueError(f"config: figure_condition {config['figure_condition']!r} is not among the "
                     f"conditions run: {RUN}")
FIG = config["figure_condition"]
COND = {name: condition(config, name) for name in RUN}
#: the conditions that search for their datasets (the others come with given modulators)
SEARCHED = [c for c in RUN if not COND[c].modulators]
#: the conditions whose start gait rule start finds before their chains (reflexlib.start)
FOUND_START = [c for c in SEARCHED if COND[c].start_search is not None]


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
    # a start file is named, not read (the start search may still have to write it), and is an input
    settings = COND[cond].chain_settings(int(seed), direction)
    return json.dumps(settings.identity(start_vector=settings.setup.start_file is None), sort_keys=True)


def start_input(cond):
    """The start file a condition's chains start from ([] for one of the paper's start vectors)."""
    f = COND[cond].setup.start_file
    return [f] if f else []


def notebook_cmd(name):
    # -p results ... passes the run's locations; the notebook reads config itself for the rest
    # every path is quoted (:q): a results path with a space or a ';' stays one argument
    return (f"{shlex.quote(PY)} -m papermill notebooks/{name}.ipynb {{output.nb:q}} -k python3 "
            "-p results {params.results:q} -p config_json {input.cfg:q} "
            "--cwd . --log-output --no-progress-bar > {log:q} 2>&1")


