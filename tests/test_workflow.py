"""The workflow: lint, dry runs of the full study and the cluster profile, bad configs, the smoke
run end to end with every notebook executed, chain reruns and a stopped run resumed.

Every run happens in a temporary copy of the checkout (its workflow, notebooks, config and
profiles; not its results/ or .snakemake/), so a user's own runs, finished or interrupted, do
not change what the tests see. The copy (``checkout``), the smoke study and the smoke chain are
the session's, made once (tests/conftest.py). Every test here that runs Snakemake, a dry run
included, is a workflow test (and so slow: not in the fast tier)."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from conftest import SMOKE_CHAIN as SMOKE_CHAIN_FOLDER, SNAKEMAKE

from reflexlib.report import claims

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.workflow
def test_lint(snakemake):
    r = snakemake("--lint")
    assert r.returncode == 0, r.stdout + r.stderr


def job_counts(out: str) -> dict:
    counts, on = {}, False
    for line in out.splitlines():
        if line.startswith("job ") and "count" in line:
            on = True
            continue
        if on:
            parts = line.split()
            if len(parts) == 2 and parts[1].isdigit():
                counts[parts[0]] = int(parts[1])
            elif line.startswith("total"):
                break
    return counts


@pytest.mark.workflow
def test_dry_run_of_the_full_study(snakemake):
    r = snakemake("-n", "--cores", "2")
    assert r.returncode == 0, r.stderr
    c = job_counts(r.stdout)
    # 3 normal datasets + 2 for each robustness condition, two chains each; no merge (the fits
    # and the notebooks read the chains' parts; rule datasets makes the merged copies on request)
    assert c["chain"] == 2 * (3 + 2 + 2 + 2) and "dataset" not in c
    # modulators: 5 A for normal and the short body and other cost, 3 for the doubled delays
    assert c["modulator"] == 3 * 5 + 2 * 5 + 2 * 3 + 2 * 5
    # gait families: A, substitution, circuits for normal; the circuits (Fig 18) elsewhere
    assert c["gaits"] == 3 * 3 + 6
    for nb in ("nb_dataset", "nb_pwls", "nb_gaits", "nb_cot", "nb_circuits", "nb_robustness", "report"):
        assert c[nb] == 1


@pytest.mark.workflow
def test_the_rehearsal_runs_the_four_conditions_at_smoke_size(snakemake, tmp_path):
    """profiles/rehearsal.yaml after the smoke profile: a chain per direction of each of the four
    conditions, their modulators and circuit gaits, Fig 18 and the report (docs/study.md)."""
    r = snakemake("-n", "--cores", "2", "--configfile", "profiles/smoke.yaml", "profiles/rehearsal.yaml",
                  "--config", f"results={tmp_path}/rehearsal")
    assert r.returncode == 0, r.stderr[-3000:]
    c = job_counts(r.stdout)
    assert c["chain"] == 2 * 4 and c["modulator"] == 2 * 4 and c["nb_robustness"] == 1, c
    for cond in ("short_body", "double_delay", "other_cost"):
        assert f"{tmp_path}/rehearsal/{cond}/gaits/seed1_circuits.csv" in r.stdout, cond


@pytest.mark.workflow
def test_cluster_profile_dry_run(snakemake):
    pytest.importorskip("snakemake_executor_plugin_slurm")
    r = snakemake("--profile", "profiles/slurm", "-n")
    assert r.returncode == 0, r.stderr


@pytest.mark.workflow
def test_a_new_condition_is_config_alone(snakemake, tmp_path):
    extra = tmp_path / "extra.yaml"
    extra.write_text("conditions:\n  body90: {body: {scale: 0.9}, seeds: [1], substitution: false}\n"
                     "run: [normal, body90]\n")
    r = snakemake("-n", "--cores", "2", "--configfile", str(extra))
    assert r.returncode == 0, r.stderr
    assert "results/body90/chains/seed1_up/summary.json" in r.stdout
    c = job_counts(r.stdout)
    assert c["chain"] == 2 * 3 + 2
    # no published start walks on that body: rule start finds one first, the chains start from it
    assert c["start"] == 1 and "input: results/body90/start.csv" in r.stdout
    # a start given as a file is the chains' input and is not searched
    extra.write_text("conditions:\n  body90: {body: {scale: 0.9}, seeds: [1], substitution: false, "
                     "start: mine/start.csv}\nrun: [normal, body90]\n")
    r = snakemake("-n", "--cores", "2", "--configfile", str(extra))
    assert r.returncode != 0 and "mine/start.csv" in r.stdout + r.stderr      # missing input


@pytest.mark.workflow
def test_a_start_not_found_stops_its_condition(snakemake, tmp_path):
    """A start search that fails in its budget fails its job with the search's message; no
    start.csv is written, so none of the condition's chains, nor anything after them, runs (even
    with --keep-going)."""
    cfg = tmp_path / "tall.yaml"
    cfg.write_text(
        "run: [tall]\nfigure_condition: tall\nstart_search: {generations: 0}\nconditions:\n"
        "  tall: {body: {scale: 1.1}, seeds: [1], trial_steps: 500, noise_start: 100, degree: 2,\n"
        "         chains: {up: [1.3, 1.4], down: [1.2, 1.1], step: 0.1}, generations: 1,\n"
        "         popsize: 4, mu: 2, substitution: false}\n")
    out = tmp_path / "out"
    r = snakemake("--cores", "1", "--keep-going", "--configfile", str(cfg), "--config", f"results={out}")
    assert r.returncode != 0
    assert "rule start, condition tall: no start gait found" in r.stdout + r.stderr
    log = (out / "tall" / "start.log").read_text()
    assert "best distance reached was" in log and "within its budget of 0 generations" in log
    assert not (out / "tall" / "start.csv").exists()
    assert not (out / "tall" / "chains").exists() and not (out / "tall" / "datasets").exists()
    assert not (out / "REPORT.md").exists()


@pytest.mark.workflow
@pytest.mark.parametrize("text, names", [
    ("conditions:\n  normal:\n    generation: 10\n", "unknown key conditions.normal.generation (did you mean generations?)"),
    ("conditions:\n  normal:\n    generations: -5\n", "generations"),
    ("conditions:\n  normal:\n    A: [1, 0.5]\n", "conditions.normal.A[1]: 0.5 is less than the minimum of 1"),
    ("run: [normal, tall]\n", "tall"),
    ("workers: 0\n", "workers"),
    ("conditions:\n  normal:\n    gait_targets: [0, 1.0, 1.2]\n", "gait_targets"),
    ("conditions:\n  normal:\n    cot_range: [0, 1.6]\n", "cot_range"),
    ("figure_condition: short_body\nrun: [normal]\n", "figure_condition 'short_body'"),
    ("conditions:\n  normal:\n    chains: {up: [1.3, 2.0], down: [1.2, 0.4], step: 0.00001}\n",
     "70,001 targets"),
    ("conditions:\n  normal:\n    chains: {up: [1.3, 2.0], down: [1.2, 0.4], step: 0.3}\n",
     "does not divide"),
    ("conditions:\n  normal:\n    chains: {up: [1.3, 1.4], down: [1.2, 1.1], step: 0.1}\n    degree: 6\n",
     "degree 6 is too high"),
    ("conditions:\n  normal:\n    substitution: [G_HFL, thetaref]\n", "unknown parameter 'thetaref' (did you mean theta_ref?)"),
    ("conditions:\n  normal:\n    substitution: [G_HFL, G_HFL]\n", "substitution names G_HFL more than once"),
    ("conditions:\n  normal:\n    substitution: G_HFL\n", "conditions.normal.substitution: 'G_HFL' is not of type 'boolean', 'array'"),
])
def test_bad_config_fails_before_any_job(snakemake, tmp_path, text, names):
    bad = tmp_path / "bad.yaml"
    bad.write_text(text)
    r = snakemake("-n", "--cores", "2", "--configfile", str(bad), "--config", f"results={tmp_path}/out")
    assert r.returncode != 0
    assert names in r.stdout + r.stderr
    assert not (tmp_path / "out").exists()


def schema_keys(*path) -> list:
    """The keys the config schema allows at ``path`` (its properties there), in its order."""
    import yaml
    node = yaml.safe_load((ROOT / "workflow" / "schemas" / "config.schema.yaml").read_text())
    for p in path:
        node = node[p]
    return list(node["properties"])


@pytest.mark.workflow
def test_a_misspelled_key_is_named_with_its_place_and_the_keys_allowed_there(snakemake, tmp_path):
    """A misspelled key stops the plan in a few lines: the key with its path, the close match,
    and the keys the schema (their one source) allows there; not Snakemake's print of the whole
    schema and config."""
    bad = tmp_path / "bad.yaml"
    bad.write_text("conditions:\n  normal:\n    sigam0: 0.2\n")
    r = snakemake("-n", "--cores", "2", "--configfile", str(bad), "--config", f"results={tmp_path}/out")
    out = r.stdout + r.stderr
    assert r.returncode != 0 and not (tmp_path / "out").exists()
    assert "unknown key conditions.normal.sigam0 (did you mean sigma0?)" in out, out
    allowed = ", ".join(schema_keys("$defs", "condition"))
    assert f"keys allowed under conditions.normal: {allowed}" in " ".join(out.split()), out
    assert len(out.splitlines()) <= 12 and "Failed validating" not in out, out


def test_config_errors_in_a_few_lines_each():
    """reflexlib.study.config_errors: nothing for a valid config; an unknown key at the top, in
    a condition, inside one of a key's alternatives (a body's) and a bad value, each said with
    its place."""
    import yaml
    from reflexlib.study import config_errors
    schema = yaml.safe_load((ROOT / "workflow" / "schemas" / "config.schema.yaml").read_text())
    good = {"run": ["normal"], "conditions": {"normal": {"seeds": [1]}}}
    assert config_errors(good, schema) == []
    top = config_errors({**good, "gait_protcol": {}}, schema)
    assert top[0] == "unknown key gait_protcol (did you mean gait_protocol?)"
    assert " ".join(top[1:]).replace("   ", " ") == "keys allowed at the top level: " + ", ".join(schema_keys())
    body = config_errors({"run": ["normal"], "conditions": {"normal": {"body": {"scael": 0.9}}}}, schema)
    assert body[0] == "unknown key conditions.normal.body.scael (did you mean scale?)", body
    value = config_errors({"run": ["normal"], "conditions": {"normal": {"popsize": 2}}}, schema)
    assert value == ["conditions.normal.popsize: 2 is less than the minimum of 3"]


def test_load_config_is_the_config_the_workflow_validates(tmp_path):
    """reflexlib.study.load_config: config.yaml with the schema's defaults filled in, a top-level
    key set as ``--config`` sets it, and a bad key named as the plan names it."""
    import yaml
    from reflexlib.study import load_config
    cfg = load_config()
    raw = yaml.safe_load((ROOT / "config.yaml").read_text())
    assert cfg["conditions"].keys() == raw["conditions"].keys()
    assert "start_search" not in raw and "start_search" in cfg                     # a default
    assert "noise_start" not in raw["conditions"]["normal"] and "noise_start" in cfg["conditions"]["normal"]
    assert load_config(results=str(tmp_path))["results"] == str(tmp_path)
    bad = tmp_path / "bad.yaml"
    bad.write_text("run: [normal]\nconditions:\n  normal:\n    sigam0: 0.2\n")
    with pytest.raises(ValueError, match=r"unknown key conditions\.normal\.sigam0 \(did you mean sigma0\?\)"):
        load_config(bad)


def _validated(**conditions) -> dict:
    from reflexlib.study import validate_config
    return validate_config({"results": "out", "run": list(conditions), "conditions": conditions})


def test_substitution_takes_all_none_or_the_parameters_named():
    """Config ``substitution``: true (the default) substitutes all 56 parameters, false none, a
    list those it names, in the paper's order (reflexlib.physics.params.NAMES) whatever the
    list's; the substitution family then holds the baseline and exactly those variants."""
    import numpy as np
    from reflexlib.modulator.pwls import Modulator
    from reflexlib.physics import params as P
    from reflexlib.study import condition, families
    cfg = _validated(default={}, all={"substitution": True}, none={"substitution": False},
                     some={"substitution": ["theta_ref", "G_SOL", "l_off_HAM"]}, empty={"substitution": []})
    subs = {c: condition(cfg, c).substitution for c in cfg["run"]}
    assert subs["default"] == subs["all"] == tuple(P.NAMES) and len(P.NAMES) == 56
    assert subs["none"] == subs["empty"] == ()
    assert subs["some"] == ("G_SOL", "l_off_HAM", "theta_ref")
    mods = {a: Modulator(np.full((56, 1), float(a)), speed_range=(1.0, 1.3)) for a in condition(cfg, "some").A}
    some = families(condition(cfg, "some"), mods)
    assert list(some["substitution"]) == ["base", "G_SOL", "l_off_HAM", "theta_ref"]
    assert list(families(condition(cfg, "all"), mods)["substitution"]) == ["base", *P.NAMES]
    assert "substitution" not in families(condition(cfg, "none"), mods)
    assert "substitution" not in families(condition(cfg, "empty"), mods)


@pytest.mark.parametrize("names, said", [
    (["G_HFL", "G_HFX"], "conditions.c.substitution: unknown parameter 'G_HFX' (did you mean G_HFL?); the 56 are reflexlib.physics.params.NAMES"),
    (["theta_ref", "G_HFL", "theta_ref", "G_HFL", "G_SOL"], "conditions.c.substitution names G_HFL, theta_ref more than once"),
])
def test_substitution_refuses_an_unknown_or_repeated_name(names, said):
    from reflexlib.study import condition
    with pytest.raises(ValueError) as e:
        condition(_validated(c={"substitution": names}), "c")
    assert str(e.value).startswith(said), str(e.value)


@pytest.mark.workflow
@pytest.mark.parametrize("results", ['""', '" "', "/"])
def test_results_must_name_a_directory(snakemake, tmp_path, results):
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"results: {results}\n")
    r = snakemake("-n", "--cores", "2", "--configfile", str(bad))
    assert r.returncode != 0 and "results" in r.stdout + r.stderr


@pytest.mark.workflow
def test_smoke_run_end_to_end(smoke_study):
    """The smoke profile: real (tiny) computation through every rule and notebook, into a results
    path with a space and a ';' (every path reaches the shell quoted). The session's smoke study
    (tests/conftest.py), which fails here with the log of any job that failed."""
    out = smoke_study.results
    assert " " in out.name and ";" in out.name
    report = (out / "REPORT.md").read_text()
    assert "Fig 10" in report and "Fig 18" in report
    # the smoke datasets reach about 1.2 m/s; the gait target 1.3 lies outside: said in the report
    assert "## Warnings" in report and "gait targets 1.3" in report
    assert "## Verdicts" in report and len(pd.read_csv(out / "tables" / "claims.csv")) == len(claims.CLAIMS)
    figures = {p.stem for p in (out / "figures").glob("*.png")}
    for f in ("fig04_modulator", "fig05_pwls_toy", "fig06_dataset", "figS1_convergence",
              "fig07_snapshots", "fig08_gait_cycle", "fig09_speed_control", "fig10_cot",
              "fig11_substitution", "fig14_circuits", "fig15_muscle_energy", "fig16_activation",
              "fig17_hfl_swing", "fig18_robustness", "transitions_success", "transitions_settling"):
        assert f in figures, f
        assert (out / "figures" / f"{f}.png").stat().st_size > 5000
        assert (out / "figures" / f"{f}.pdf").exists()
    for nb in sorted((ROOT / "notebooks").glob("*.ipynb")):
        done = json.loads((out / "notebooks" / nb.name).read_text())
        code = [c for c in done["cells"] if c["cell_type"] == "code"]
        assert all(c.get("execution_count") for c in code), nb.name
        errors = [o for c in code for o in c.get("outputs", []) if o.get("output_type") == "error"]
        assert not errors, nb.name
    man = json.loads((out / "manifest.json").read_text())
    assert man["packages"]["mujoco"] == "4.0.1" and man["config"]["run"] == ["normal", "other_cost"]
    assert man["durations_s"]


@pytest.mark.workflow
def test_fig8_without_human_data_is_drawn_without_R(smoke_study, tmp_path):
    """Notebook 03 on the smoke study's traced runs, with the human gait data missing (a copy
    without ../shared): it runs through, Fig 8 is drawn from the model's cycles alone and every R
    of its table is empty, rather than stopping on the empty table of R."""
    cfg = json.loads((smoke_study.results / "config.json").read_text())
    cfg["human_data"] = str(tmp_path / "no_such_gait_data.xls")
    (tmp_path / "config.json").write_text(json.dumps(cfg))
    runs = smoke_study.results / cfg["figure_condition"] / "figure_runs"
    inputs = {"cfg": str(tmp_path / "config.json"),
              "runs": [str(runs / f"dataset{s}" / "summary.csv") for s in cfg["conditions"][cfg["figure_condition"]]["seeds"]]}
    out = tmp_path / "run"
    r = subprocess.run([sys.executable, "-m", "papermill", str(ROOT / "notebooks" / "03_gaits.ipynb"),
                        str(tmp_path / "03_gaits.ipynb"), "-k", "python3", "-p", "results", str(out),
                        "-p", "config_json", inputs["cfg"], "-p", "inputs_json", json.dumps(inputs),
                        "-p", "root", str(smoke_study.repo), "--no-progress-bar"],
                       cwd=tmp_path, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-3000:]
    table = pd.read_csv(out / "tables" / "fig08_correlation.csv")
    assert len(table) and table["R"].isna().all(), table
    assert (out / "figures" / "fig08_gait_cycle.png").stat().st_size > 5000


def test_notebooks_are_stored_without_outputs():
    for nb in sorted((ROOT / "notebooks").glob("*.ipynb")):
        d = json.loads(nb.read_text())
        assert d["metadata"]["kernelspec"]["name"] == "python3", nb.name
        assert any("parameters" in c.get("metadata", {}).get("tags", []) for c in d["cells"]), nb.name
        for c in d["cells"]:
            if c["cell_type"] == "code":
                assert not c.get("outputs") and c.get("execution_count") is None, nb.name


@pytest.mark.workflow
def test_given_modulators_skip_the_search(snakemake, tmp_path):
    """A condition with given modulators (the paper's published ones) has no chains or fits."""
    pub = ROOT.parent / "shared" / "data" / "published"
    if not (pub / "modulator_normal1_A1.csv").exists():
        pytest.skip(f"the published modulators are not here ({pub})")
    r = snakemake("-n", "--cores", "2", "--configfile", "profiles/published.yaml", "--config",
                  f"results={tmp_path}/pub")
    assert r.returncode == 0, r.stderr
    c = job_counts(r.stdout)
    assert "chain" not in c and "dataset" not in c
    assert "modulator" not in c and c["gaits"] == 3           # the given files are read in place


SMOKE_CHAIN = "{out}/" + SMOKE_CHAIN_FOLDER + "/summary.json"


@pytest.mark.workflow
def test_forced_rerun_of_a_finished_chain_keeps_its_dataset(snakemake, smoke_chain):
    """Snakemake deletes a job's outputs before it runs it again; the chain writes them again.
    The finished chain is the session's smoke chain (tests/conftest.py), its files as its run left
    them; run again here (the last test to change that chain's folder)."""
    tmp_path = smoke_chain.results
    target = SMOKE_CHAIN.format(out=tmp_path)
    args = [target, "--cores", "2", "--configfile", "profiles/smoke.yaml", "--config", f"results={tmp_path}"]
    folder = Path(target).parent
    before = dict(smoke_chain.files)
    assert {n: (folder / n).read_bytes() for n in before} == before       # as the first run left them
    r = snakemake(*args[:1], "--forcerun", "chain", *args[1:])
    assert r.returncode == 0, r.stderr[-3000:]
    assert "rule chain" in r.stdout + r.stderr                    # it did run again
    assert {n: (folder / n).read_bytes() for n in before} == before


@pytest.mark.workflow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="signals to a process group")
@pytest.mark.parametrize("stop", [signal.SIGINT, signal.SIGTERM], ids=["ctrl-c", "kill"])
def test_a_stopped_run_resumes_with_the_plain_command(snakemake, checkout, tmp_path, stop):
    """The README's stop and resume: Ctrl-C in the terminal, or `kill -TERM -- -PGID` (the
    background study's stop, where nohup ignores SIGINT) during a chain, then the same command
    again. Snakemake deletes a stopped job's declared outputs; the convergence log must survive."""
    target = SMOKE_CHAIN.format(out=tmp_path)
    longer = tmp_path / "longer.yaml"                     # long enough to be stopped in the middle
    longer.write_text("conditions:\n  normal:\n    generations: 12\n")
    args = SNAKEMAKE + [target, "--cores", "1", "--configfile", "profiles/smoke.yaml", str(longer),
                        "--config", f"results={tmp_path}"]
    conv = Path(target).parent / "convergence.csv"
    p = subprocess.Popen(args, cwd=checkout, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                         text=True, start_new_session=True,
                         # the default Ctrl-C of a terminal, even under a runner started with
                         # `cmd &` (nohup, CI), which ignores SIGINT for its children
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.time() + 300
    while time.time() < deadline and p.poll() is None and not (conv.exists() and len(pd.read_csv(conv)) >= 2):
        time.sleep(0.1)
    assert p.poll() is None, p.communicate()[1][-3000:]
    os.killpg(p.pid, stop)
    p.communicate(timeout=120)
    assert not Path(target).exists(), "the chain finished before it was stopped"
    assert conv.exists() and len(pd.read_csv(conv)) >= 2, "the stop lost the chain's convergence log"
    r = subprocess.run(args, cwd=checkout, capture_output=True, text=True, timeout=1200)
    assert r.returncode == 0, r.stderr[-3000:]
    log = (Path(target).parent / "chain.log").read_text()
    assert "resumed at target" in log
    if stop == signal.SIGINT:                             # SIGTERM ends Python without a word
        assert "interrupted" in log
    job_log = (tmp_path / "logs" / "chain_normal_seed1_up.log").read_text()
    assert job_log.startswith(log.split("interrupted")[0])   # the job's log keeps the history


def git_clone(source: Path, dest: Path) -> Path:
    """A git clone of ``source``'s committed HEAD at ``dest``."""
    if not (source / ".git").exists():
        pytest.skip("not a git checkout: nothing committed to clone")
    subprocess.run(["git", "clone", "-q", str(source), str(dest)], check=True)
    return dest


def fresh_clone(tmp_path) -> Path:
    """A git clone of the committed checkout, with ../shared beside it as the config expects."""
    pub = ROOT.parent / "shared" / "data" / "published"
    if not (pub / "modulator_normal1_A1.csv").exists():
        pytest.skip(f"the published modulators are not here ({pub}): the published profile needs them")
    repo = git_clone(ROOT, tmp_path / "repo")
    (tmp_path / "shared").symlink_to(ROOT.parent / "shared")
    return repo


def dry_run(repo: Path, *args) -> tuple[dict, str]:
    """A dry run on 2 cores in ``repo`` that must succeed: ({rule: jobs}, its output)."""
    r = subprocess.run(SNAKEMAKE + ["-n", "--cores", "2", *args], cwd=repo, capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    return job_counts(r.stdout), r.stdout + r.stderr


@pytest.mark.workflow
def test_a_fresh_clone_of_the_committed_published_run_plans_no_job(tmp_path):
    """results/published is committed up to date: a fresh clone's dry run plans nothing
    (reflexlib.study.checkout), and a real change there (a script or a notebook edited, a config file)
    still reruns its jobs, with what they read that git does not hold."""
    repo = fresh_clone(tmp_path)
    published = ("--configfile", "profiles/published.yaml")

    counts, out = dry_run(repo, *published)
    assert counts == {} and "Nothing to be done" in out, counts
    script = repo / "workflow" / "scripts" / "transitions.py"
    script.write_text(script.read_text() + "\n")
    counts, out = dry_run(repo, *published)
    assert counts.get("transitions") == 1 and counts.get("nb_transitions") == 1, counts
    assert "gaits" not in counts and "figure_traces" not in counts, counts
    script.write_text(script.read_text()[:-1])
    os.utime(script, (0, 0))                                        # as it was: older than the run
    nb = repo / "notebooks" / "04_cot.ipynb"                        # an edited notebook: its figures
    nb.write_text(nb.read_text() + "\n")
    counts, out = dry_run(repo, *published)
    assert counts.get("nb_cot") == 1 and counts.get("report") == 1 and "nb_gaits" not in counts, counts
    os.utime(nb, (0, 0))
    profile = repo / "profiles" / "published.yaml"                  # an edited config file
    profile.write_text(profile.read_text() + "# edited\n")
    counts, out = dry_run(repo, *published)
    assert counts.get("config_snapshot") == 1 and counts.get("nb_cot") == 1, counts
    assert "transitions" not in counts and "gaits" not in counts, counts
    # notebooks 03 and 05 run again, and git holds only the summaries of the runs they plot: the
    # traces are made again first (not requested while those notebooks are up to date, above)
    assert counts.get("figure_traces") == 1 and counts.get("nb_gaits") == 1, counts


@pytest.mark.workflow
def test_the_progress_counts_only_the_products_a_run_makes(tmp_path):
    """A run that remakes one notebook and the report (of the committed published run) plans
    those two, not the gait and transition tables already there: the progress line would else
    count them as still to make."""
    from reflexlib.search.progress import PLAN
    repo = fresh_clone(tmp_path)
    r = subprocess.run(SNAKEMAKE + ["--cores", "2", "--configfile", "profiles/published.yaml",
                                    "--forcerun", "nb_cot"], cwd=repo, capture_output=True, text=True,
                       timeout=900)
    assert r.returncode == 0, r.stderr[-3000:]
    plan = json.loads((repo / "results" / "published" / PLAN).read_text())
    assert set(plan["products"]) == {"notebooks", "report"}, plan["products"]
    assert plan["products"]["notebooks"] == ["notebooks/04_cot.ipynb"]          # under the results folder
    assert "report 1/1" in r.stdout + r.stderr and "gait tables" not in r.stdout + r.stderr


def planned_jobs(out: str) -> set:
    """A dry run's jobs as {(rule, first output)}: the plan, whatever order it is printed in."""
    jobs, rule = set(), None
    for line in out.splitlines():
        if line.startswith(("rule ", "localrule ")) and line.rstrip().endswith(":"):
            rule = line.split()[1].rstrip(":")
        elif rule and line.strip().startswith("output: "):
            jobs.add((rule, line.split("output: ", 1)[1].split(", ")[0]))
            rule = None
        elif rule and line.strip().startswith("jobid: "):
            jobs.add((rule, None))                           # a job without outputs (rule all)
            rule = None
    return jobs


def clone_of_the_study(tmp_path, name: str) -> Path:
    """A fresh clone of the committed study (../shared beside it as the config expects). Code
    committed after the run makes the jobs it runs again, by design (reflexlib.study.checkout); this
    clone is about the dating, so where the repository's last commit under results/ is older
    than its code's, a commit of an empty file under results/ makes the run the newest again."""
    repo = git_clone(ROOT, tmp_path / name / "repo")
    if (ROOT.parent / "shared").exists() and not (tmp_path / name / "shared").exists():
        (tmp_path / name / "shared").symlink_to(ROOT.parent / "shared")
    last = subprocess.run(["git", "log", "-1", "--format=%H"], cwd=repo, check=True,
                          capture_output=True, text=True).stdout.strip()
    run = subprocess.run(["git", "log", "-1", "--format=%H", "--", "results"], cwd=repo, check=True,
                         capture_output=True, text=True).stdout.strip()
    if run != last:
        git = ["git", "-c", "user.name=test", "-c", "user.email=test@example.org"]
        (repo / "results" / ".the_run_last").write_text("")
        subprocess.run(git + ["add", "-f", "results/.the_run_last"], cwd=repo, check=True)
        subprocess.run(git + ["commit", "-q", "-m", "the run after its code"], cwd=repo, check=True)
    return repo


def committed_run(repo: Path) -> list | None:
    """The conditions of the default run's committed snapshot (``results/config.json``), or None."""
    committed = repo / "results" / "config.json"
    return json.loads(committed.read_text()).get("run") if committed.exists() else None


def unfinished_chains(repo: Path) -> list[str]:
    """The ``summary.json`` (relative to ``repo``) of every default-run chain that has not
    finished: a chain folder with its settings but no summary."""
    return sorted(os.path.relpath(p.parent / "summary.json", repo)
                  for p in (repo / "results").glob("*/chains/*/settings.json")
                  if not (p.parent / "summary.json").exists())


@pytest.mark.workflow
def test_a_fresh_clone_plans_the_work_not_done_whatever_ran_first(tmp_path):
    """The default run in git holds the normal condition's chains and its analysis (made with
    profiles/normal.yaml) and the robustness chains as far as they ran. A fresh clone's dry run
    of the README's main command (config.yaml), run first, plans the unfinished chains and what
    follows from them, and nothing the normal condition has done: no normal chain, merge,
    modulator, gait table or transition table, only the traced runs of notebooks 03 and 05, which
    git does not hold (Snakemake has no records in a clone:
    the dates of reflexlib.study.checkout decide; the fits and the notebooks read the chains' parts,
    not the merged working copy, which is not committed and which nothing in the plan needs). The
    same command after the normal and the published profiles ran first plans the same jobs, and
    those profiles plan nothing."""
    first = clone_of_the_study(tmp_path, "first")
    if committed_run(first) != ["normal"]:
        pytest.skip("the default run in git is not the normal condition's alone (profiles/normal.yaml)")
    counts, out = dry_run(first)
    plan = planned_jobs(out)
    unfinished = unfinished_chains(first)
    chains = sorted(o for r, o in plan if r == "chain")
    assert chains == unfinished and not any(c.startswith("results/normal/") for c in chains), chains
    normal = sorted(o for r, o in plan if o and o.startswith("results/normal/"))
    # but the traced runs of notebooks 03 and 05, which git does not hold (the notebooks run again)
    traces = sorted(os.path.relpath(p, first) for p in
                    (first / "results" / "normal" / "figure_runs").glob("dataset*/summary.csv"))
    assert traces and normal == traces and "dataset" not in counts, (normal, counts)   # no merge either
    assert counts.get("config_snapshot") == 1 and counts.get("report") == 1, counts
    assert "Code has changed" not in out, out[-3000:]

    then = clone_of_the_study(tmp_path, "then")
    for profile in ("profiles/normal.yaml", "profiles/published.yaml"):
        if profile.endswith("published.yaml") and not (tmp_path / "then" / "shared" / "data" / "published").exists():
            continue                                  # the paper's files are not here
        counts, out = dry_run(then, "--configfile", profile)
        assert counts == {} and "Nothing to be done" in out, (profile, counts)
    counts, out = dry_run(then)
    assert planned_jobs(out) == plan
    # and the first clone, after the normal profile: its dates are the committed run's again
    counts, out = dry_run(first, "--configfile", "profiles/normal.yaml")
    assert counts == {} and "Nothing to be done" in out, counts


@pytest.mark.workflow
def test_a_clone_where_a_job_ran_still_plans_the_study_left(tmp_path):
    """Once a job has run in a clone, Snakemake's records are there and the files keep their
    dates. Here the normal profile's dry run first (the committed run's dates), then the published
    run's Fig 10 notebook and report for real: the README's main command must still plan the
    unfinished chains and what follows from them, not "Nothing to be done" because the committed
    normal run's snapshot is newer than config.yaml; and the normal profile still plans nothing."""
    repo = clone_of_the_study(tmp_path, "ran")
    if committed_run(repo) != ["normal"]:
        pytest.skip("the default run in git is not the normal condition's alone (profiles/normal.yaml)")
    if not (tmp_path / "ran" / "shared" / "data" / "published").exists():
        pytest.skip("the paper's files are not here: the published profile needs them")
    normal = ("--configfile", "profiles/normal.yaml")
    counts, out = dry_run(repo, *normal)
    assert counts == {}, counts
    r = subprocess.run(SNAKEMAKE + ["--cores", "2", "--configfile", "profiles/published.yaml",
                                    "--forcerun", "nb_cot"], cwd=repo, capture_output=True, text=True,
                       timeout=900)
    assert r.returncode == 0, r.stderr[-3000:]
    counts, out = dry_run(repo)
    unfinished = unfinished_chains(repo)
    assert sorted(o for rule, o in planned_jobs(out) if rule == "chain") == unfinished, counts
    assert counts.get("config_snapshot") == 1 and counts.get("report") == 1, counts
    counts, out = dry_run(repo, *normal)
    assert counts == {} and "Nothing to be done" in out, counts


@pytest.mark.workflow
def test_a_fresh_clone_of_the_finished_study_plans_nothing(tmp_path):
    """Once the study is done and its downstream committed (every chain of the default run
    finished, the run's snapshot made with config.yaml), a fresh clone's dry run of the README's
    main command plans no job: no chain, modulator, gait table, figure trace, notebook or report
    (reflexlib.study.checkout dates the run's files by its last commit)."""
    repo = clone_of_the_study(tmp_path, "done")
    if unfinished := unfinished_chains(repo):
        pytest.skip(f"the study's chains are not all done in git ({len(unfinished)} running)")
    if committed_run(repo) in (None, ["normal"]):
        pytest.skip("the study's downstream is not committed yet (the snapshot is profiles/normal.yaml's)")
    counts, out = dry_run(repo)
    assert counts == {} and "Nothing to be done" in out, (counts, out[-3000:])


#: a study as small as the chain rule allows: one dataset, one target per chain, 2 × 8 short trials
TINY_STUDY = """\
run: [normal]
conditions:
  normal:
    seeds: [1]
    chains: {up: [1.3, 1.3], down: [1.2, 1.2], step: 0.1}
    generations: 2
    popsize: 8
    mu: 4
    trial_steps: 300
    noise_start: 100
    degree: 1
"""


@pytest.fixture(scope="module")
def tiny_study(tmp_path_factory) -> Path:
    """The paper-scale study's way, in small, made once for this module: a clone of the checkout
    whose default run (results: results) is the tiny study's chains, made with --config
    workers=1, and its config snapshot, committed (tiny.yaml beside them)."""
    made = git_clone(ROOT, tmp_path_factory.mktemp("tiny_study") / "made")
    git = ["git", "-c", "user.name=test", "-c", "user.email=test@example.org"]
    # the default run (the paper-scale study's chains and its normal analysis) is committed under
    # results/: this study replaces it (the other runs beside it, results/published and
    # results/quick, stay)
    default_run = [f for f in subprocess.run(["git", "ls-files", "results"], cwd=made, check=True,
                                             capture_output=True, text=True).stdout.splitlines()
                   if not f.startswith(("results/published/", "results/quick/"))]
    if default_run:
        subprocess.run(git + ["rm", "-q", "--", *default_run], cwd=made, check=True,
                       capture_output=True)
    (made / "tiny.yaml").write_text(TINY_STUDY)
    chains = [f"results/normal/chains/seed1_{d}/summary.json" for d in ("up", "down")]
    r = subprocess.run(SNAKEMAKE + ["--cores", "2", "--configfile", "tiny.yaml", "--config", "workers=1",
                                    "--", *chains, "results/config.json"],
                       cwd=made, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, (r.stdout + r.stderr)[-3000:]
    subprocess.run(git + ["add", "tiny.yaml", "results"], cwd=made, check=True)
    subprocess.run(git + ["commit", "-q", "-m", "the tiny study's chains"], cwd=made, check=True)
    return made


def tiny_dry_run(repo: Path, *args) -> subprocess.CompletedProcess:
    """A dry run of the tiny study (tiny.yaml) on 2 cores in ``repo``."""
    return subprocess.run(SNAKEMAKE + ["-n", "--cores", "2", "--configfile", "tiny.yaml", *args],
                          cwd=repo, capture_output=True, text=True, timeout=600)


def changed_chain_settings_stop(r: subprocess.CompletedProcess, key: str):
    """The plan stopped, naming each of the tiny study's chains (its settings.json) and ``key``."""
    out = r.stdout + r.stderr
    assert r.returncode != 0, out[-3000:]
    for d in ("up", "down"):
        assert (f"results/normal/chains/seed1_{d}/settings.json records other settings than config "
                f"gives this chain (differing: {key})") in out, out[-3000:]


@pytest.mark.workflow
def test_a_fresh_clone_of_a_committed_study_plans_no_chain_job(tiny_study, tmp_path):
    """A fresh clone of the committed tiny study's dry run plans the rest of the study but no
    chain (nor config snapshot), with any number of workers (not a setting of the study). A chain
    setting changed in config is seen there too, though a clone has no Snakemake records of
    params: the plan stops, naming it (the chain's settings.json)."""
    repo = git_clone(tiny_study, tmp_path / "fresh")
    for workers in ([], ["--config", "workers=1"]):
        r = tiny_dry_run(repo, *workers)
        assert r.returncode == 0, r.stderr[-3000:]
        counts = job_counts(r.stdout)
        assert counts.get("modulator") and counts.get("nb_dataset") == 1 and "dataset" not in counts, counts
        assert "chain" not in counts and "config_snapshot" not in counts, (workers, counts)
    study = repo / "tiny.yaml"
    study.write_text(study.read_text().replace("generations: 2", "generations: 3"))
    changed_chain_settings_stop(tiny_dry_run(repo), "generations")


def plan_outputs(out: str) -> list:
    """Every output of every job a dry run plans (its "output:" lines)."""
    return [f for line in out.splitlines() if line.strip().startswith("output: ")
            for f in line.split("output: ", 1)[1].split(", ")]


@pytest.mark.workflow
def test_a_changed_chain_setting_stops_the_plan_whatever_exists_downstream(tiny_study, tmp_path):
    """A chain's settings changed in config stop the full plan also where everything after the
    chains exists (the modulators and notebooks that read them, a finished study's), not only
    the plan of the chain itself: Snakemake drops the error of a job's input function where a
    file downstream of it exists (snakemake.dag.DAG.update_), so the check is the Snakefile's
    (chain_recorded_settings). A plan is made of which files exist, not of what they hold: each
    product planned is made here as an empty file."""
    repo = git_clone(tiny_study, tmp_path / "fresh")
    r = tiny_dry_run(repo)
    assert r.returncode == 0, r.stderr[-3000:]
    made = [repo / f for f in plan_outputs(r.stdout)]
    assert any(f.match("modulators/*.csv") for f in made) and any(f.name == "01_dataset.ipynb" for f in made)
    for f in made:
        f.parent.mkdir(parents=True, exist_ok=True)
        f.touch()
    study = repo / "tiny.yaml"
    study.write_text(study.read_text().replace("    degree: 1\n", "    degree: 1\n    cost: {alpha_t: 2}\n"))
    changed_chain_settings_stop(tiny_dry_run(repo), "setup")
