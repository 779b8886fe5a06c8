"""The study's progress: `reflexlib status` on a partly finished smoke study, the progress line
from its files, a chain running while a process holds its lock, its times from its own records,
every chain of the study listed, and the workflow's terminal lines (none for a dry run)."""
import contextlib
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from reflexlib.search.progress import PLAN, Reporter, progress_line, study_status, write_plan
from reflexlib.search import run_chain
from reflexlib.study import condition

from cli_in_process import run_reflexlib

ROOT = Path(__file__).resolve().parents[1]
STUDY = [("normal", "up"), ("normal", "down"), ("other_cost", "up"), ("other_cost", "down")]


class _StopAt:
    """A progress stream that interrupts the chain (as Ctrl-C would) once ``text`` is printed."""

    def __init__(self, text):
        self.text = text

    def write(self, s):
        if self.text in s:
            raise KeyboardInterrupt

    def flush(self):
        pass


@contextlib.contextmanager
def held(folder):
    """The chain's lock held by another process (as a running chain holds it) while inside."""
    code = ("import sys; from pathlib import Path; from reflexlib.search import chain_lock\n"
            f"with chain_lock(Path({str(folder)!r})):\n    print('held', flush=True); sys.stdin.read()")
    p = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                         text=True, cwd=ROOT)
    try:
        assert p.stdout.readline().strip() == "held"
        yield p
    finally:
        p.stdin.close()
        p.wait(timeout=60)


def status(root) -> list:
    """The lines of `reflexlib status root` (run in this process: tests/cli_in_process.py), which
    must succeed."""
    r = run_reflexlib("status", root)
    assert r.returncode == 0, r.stderr
    return r.stdout.splitlines()


def _smoke_config(results):
    from reflexlib.study import load_config
    return load_config("profiles/smoke.yaml", root=ROOT, results=str(results))


@pytest.fixture(scope="module")
def partly(tmp_path_factory):
    """The smoke study's four chains planned; normal seed 1 up finished, normal seed 1 down stopped
    in generation 2 of its second target, other_cost not started; of its three gait tables one
    written, one under way (its job's log), one not started."""
    root = tmp_path_factory.mktemp("study") / "results"
    cfg = _smoke_config(root)
    chains = {}
    for cond, d in STUDY:
        s = condition(cfg, cond).chain_settings(1, d)
        chains[f"{cond}/chains/seed1_{d}"] = (root / cond / "chains" / f"seed1_{d}", s)
    quiet = open(os.devnull, "w")
    run_chain(chains["normal/chains/seed1_up"][1], chains["normal/chains/seed1_up"][0], workers=1, stream=quiet)
    down = chains["normal/chains/seed1_down"]
    with pytest.raises(KeyboardInterrupt):
        run_chain(down[1], down[0], workers=1, stream=_StopAt(f"target {down[1].targets[1]:.2f} gen   2/"))
    tables = [root / "normal" / "gaits" / f"seed1_{f}.csv" for f in ("A", "substitution", "circuits")]
    logs = [root / "logs" / f"gaits_normal_seed1_{f}.log" for f in ("A", "substitution", "circuits")]
    logs[1].parent.mkdir(parents=True)
    logs[1].write_text("20/440 gaits, 3 s\n40/440 gaits, 7 s\n")      # as rule gaits logs
    write_plan(root, {n: (f, s.trials) for n, (f, s) in chains.items()},
               {"datasets": [root / "normal" / "datasets" / "seed1.parquet"],
                "gait tables": [[t, lg] for t, lg in zip(tables, logs)]})
    tables[0].parent.mkdir(parents=True)
    tables[0].write_text("condition,dataset\n")                       # made by the run
    return root, chains


def _expected(chains):
    """Trials done, counted, walking and chain seconds of each chain, from its convergence.csv."""
    out = {}
    for name, (folder, s) in chains.items():
        conv = folder / "convergence.csv"
        if not conv.exists():
            out[name] = dict(done=0, counted=0, walking=0, seconds=0.0, trials=s.trials)
            continue
        c = pd.read_csv(conv)
        counted = s.popsize - c.injected
        out[name] = dict(done=s.popsize * len(c), counted=int(counted.sum()),
                         walking=int((c.walking * counted).round().sum()),
                         seconds=float(c.seconds.sum()), trials=s.trials)
    return out


def test_status_of_a_partly_finished_smoke_study(partly):
    root, chains = partly
    e = _expected(chains)
    down = e["normal/chains/seed1_down"]
    assert 0 < down["done"] < down["trials"] and e["normal/chains/seed1_up"]["done"] == e["normal/chains/seed1_up"]["trials"]
    r = subprocess.run([sys.executable, "-m", "reflexlib", "status", str(root)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()

    def line(start):
        found = [l for l in lines if l.startswith(start)]
        assert len(found) == 1, r.stdout
        return found[0]

    assert line("normal/chains/seed1_up ").split()[1] == "done"
    assert f"{e['normal/chains/seed1_up']['done']}/" in r.stdout
    s_down = chains["normal/chains/seed1_down"][1]
    assert line("normal/chains/seed1_down ").split()[1] == "stopped"       # no process holds it
    assert (f" {down['done']}/{down['trials']} trials, "
            f"target {s_down.targets[1]:.2f} gen 2") in line("normal/chains/seed1_down ")
    for d in ("up", "down"):
        assert line(f"other_cost/chains/seed1_{d} ").endswith(
            f"not started: {e[f'other_cost/chains/seed1_{d}']['trials']} trials planned")
    # its log: 20 gaits at 3 s, 40 at 7 s: 5 gaits/s, so 400 left take 80 s
    assert line("gait tables").endswith("1/3 present (the missing ones' jobs: 40/440 gaits, ETA 1 min)")
    assert line("datasets").endswith("0/1 present")
    done = sum(c["done"] for c in e.values())
    total = sum(c["trials"] for c in e.values())
    walking = sum(c["walking"] for c in e.values()) / sum(c["counted"] for c in e.values())
    rate = down["done"] / down["seconds"]                 # the one chain started, stopped
    study = line("study: ")          # the ETA itself: test_progress_line_from_the_files_alone
    assert study.startswith(f"study: chains 1/4 done, 0 running: {done}/{total} trials "
                            f"({done / total:.0%}), walking {walking:.0%}, ETA "), study
    assert f" at {rate:.2f} trials/s (as measured before) | " in study
    assert line("every chain: ") == "every chain: 4, 1 done, 1 stopped, 2 not started"
    assert "gait tables 1/3 (+40/440 gaits under way, ETA 1 min)" in study and "datasets 0/1" in study
    assert f"{root / 'logs'}/chain_<condition>" in line("per-chain logs")
    # a planned table there from before the plan is one the run makes again: not counted made
    tables = root / "normal" / "gaits" / "seed1_A.csv"
    os.utime(tables, (tables.stat().st_mtime - 3600,) * 2)
    r = run_reflexlib("status", root)
    assert "gait tables 0/3 (+40/440 gaits under way" in r.stdout, r.stdout


def test_progress_line_from_the_files_alone(partly):
    """The summary is a function of the files: a chain counts as running while a process holds
    its lock (with the trials of the generation it computes under way, and its rate the ETA's),
    not by the age of its files; once the lock is free the ETA is the measured rates' 'as
    before'. Where the lock cannot be read (its holder on another host), its logs' age tells."""
    root, chains = partly
    plan = json.loads((root / PLAN).read_text())
    folder = chains["normal/chains/seed1_down"][0]
    e = _expected(chains)
    remaining = sum(c["trials"] - c["done"] for n, c in e.items() if n != "normal/chains/seed1_up")
    rate = e["normal/chains/seed1_down"]["done"] / e["normal/chains/seed1_down"]["seconds"]
    popsize = chains["normal/chains/seed1_down"][1].popsize
    t = (folder / "convergence.csv").stat().st_mtime
    with held(folder):
        running = study_status(root, plan, now=t + 10 * 3600, cores=1)  # however old its files
        line = progress_line(running)
    assert running["chains_running"] == 1 and running["remaining"] == remaining
    assert running["eta_s"] == pytest.approx(remaining / rate)       # one core: every trial in turn
    assert running["chains"]["normal/chains/seed1_down"]["label"] == "running"
    assert line.startswith("chains 1/4 done, 1 running: ") and f"%) + {popsize} under way, " in line
    assert "(as measured before)" not in line
    stopped = study_status(root, plan, now=t + 1, cores=1)             # however fresh
    assert stopped["chains_running"] == 0 and stopped["eta_s"] == pytest.approx(remaining / rate)
    old = progress_line(stopped)
    assert old.startswith("chains 1/4 done, 0 running") and "(as measured before)" in old
    assert "under way, walking" not in old
    assert line.split(" | ")[1:] == old.split(" | ")[1:]              # products: no lock, no time
    # without a plan: the chain folders found, the ones not started unknown
    found = study_status(root, None, now=t + 1)
    assert sorted(found["chains"]) == ["normal/chains/seed1_down", "normal/chains/seed1_up"]
    assert progress_line(found).startswith("chains 1/2 done, 0 running: "
                                           f"{e['normal/chains/seed1_up']['done'] + e['normal/chains/seed1_down']['done']}/")


def test_a_lock_of_another_host_falls_back_on_the_logs_age(partly, tmp_path):
    """A lock file whose holder names another host (a chain run over NFS) is not in this host's
    table of locks: the chain counts as running while its logs grew within RUNNING_WINDOW s."""
    import shutil
    from reflexlib.search.progress import RUNNING_WINDOW, lock_held
    root = tmp_path / "results"
    shutil.copytree(partly[0], root)
    folder = root / "normal" / "chains" / "seed1_down"
    (folder / "lock").write_text("pid 1 on another-host.example since 2026-12-21 10:00:00\n")
    assert lock_held(folder) is None
    t = (folder / "convergence.csv").stat().st_mtime
    assert study_status(root, now=t + 1)["chains_running"] == 1
    assert study_status(root, now=t + RUNNING_WINDOW + 1)["chains_running"] == 0
    (folder / "lock").write_text(f"pid 1 on {os.uname().nodename} since 2026-12-21 10:00:00\n")
    assert lock_held(folder) is False and study_status(root, now=t + 1)["chains_running"] == 0


def test_a_chain_counts_as_running_from_its_start(partly, tmp_path):
    """From the moment its run begins: while the run checks the physics, before it takes its lock
    (its settings line in chain.log, written since the plan), the chain is starting and counts
    as running; from its lock on, running with its first generation's trials under way, before
    any generation is logged (the smoke study's first minute looked stuck at '0 running')."""
    import shutil
    root = tmp_path / "results"
    shutil.copytree(partly[0], root)
    folder, settings = partly[1]["other_cost/chains/seed1_up"]
    folder = root / "other_cost" / "chains" / "seed1_up"
    folder.mkdir(parents=True)
    (folder / "chain.log").write_text(f"{settings.trials} trials: {settings}\n")
    st = study_status(root)
    assert st["chains_running"] == 1 and st["chains"]["other_cost/chains/seed1_up"]["label"] == "starting"
    assert [l for l in status(root) if l.startswith("other_cost/chains/seed1_up ")][0].split()[1] == "starting:"
    (folder / "settings.json").write_text(json.dumps(settings.identity()))
    with held(folder):
        (folder / "chain.log").write_text((folder / "chain.log").read_text()
                                          + "run on host: some CPU, 2 CPUs, numpy's OpenBLAS x kernels, "
                                          "started 2026-12-21 10:00 UTC\n")
        st = study_status(root)
        line = progress_line(st)
    assert st["chains_running"] == 1 and st["trials_under_way"] == settings.popsize
    assert st["chains"]["other_cost/chains/seed1_up"]["label"] == "running"
    assert f"1 running: {st['trials_done']}/{st['trials']} trials" in line
    assert f" + {settings.popsize} under way, " in line
    st = study_status(root)                     # the run ended before its first generation
    assert st["chains_running"] == 0 and st["chains"]["other_cost/chains/seed1_up"]["label"] == "stopped"


def _chain_with_runs(out: Path, runs) -> None:
    """A chain folder of two targets × 300 generations of 20 trials whose chain.log holds
    ``runs``, each (start or None, generation it resumed at or None, seconds of each of its
    generations), and convergence.csv their generations at target 1.3."""
    out.mkdir(parents=True)
    (out / "settings.json").write_text(json.dumps(dict(popsize=20, generations=300, targets=[1.3, 1.4],
                                                       chain="up", seed=1)))
    log, seconds = [], []
    for start, resumed, secs in runs:
        log.append("12000 trials: ChainSettings(targets=(1.3, 1.4), ...)")
        log.append("run on host: some CPU, 2 CPUs, numpy's OpenBLAS x kernels"
                   + (f", started {start} UTC" if start else ""))
        if resumed is not None:
            log.append(f"resumed at target 0 (1.300 m/s), generation {resumed}")
        seconds += secs
    (out / "chain.log").write_text("\n".join(log) + "\n")
    pd.DataFrame(dict(target=1.3, generation=range(len(seconds)), walking=0.5, steps=1000, injected=0,
                      seconds=seconds)).to_csv(out / "convergence.csv", index=False)


def test_status_times_come_from_the_chains_records(tmp_path):
    """When a chain's last generation ended is its last run's start (its `run on ..., started`
    line) plus the seconds of that run's generations: the same whatever the files' dates (a
    clone dates them by their commit, a copy by the copy); a run that logged no start says so."""
    from reflexlib.search.progress import last_generation_time
    out = tmp_path / "results" / "normal" / "chains" / "seed1_up"
    _chain_with_runs(out, [("2026-12-21 10:00", None, [30.0] * 10), ("2026-12-21 12:00", 10, [60.0] * 10)])
    end = time.mktime(time.strptime("2026-12-21 12:10", "%Y-%m-%d %H:%M")) - time.timezone
    assert last_generation_time(out) == pytest.approx(end)
    for t in (time.time(), 86400.0):                     # dated now (a fresh clone), or long ago
        for f in out.iterdir():
            os.utime(f, (t, t))
        said = [l for l in status(tmp_path / "results") if l.startswith("normal/chains/seed1_up ")]
        assert said[0].split()[1] == "stopped", said
        assert ", last generation 2026-12-21 12:10 UTC, about " in said[0], said
    old = tmp_path / "old" / "normal" / "chains" / "seed1_up"
    _chain_with_runs(old, [(None, None, [30.0] * 10)])
    assert last_generation_time(old) is None
    assert "last generation: time not recorded" in " ".join(status(tmp_path / "old"))


def test_status_lists_every_chain_of_the_study(partly, tmp_path):
    """Every chain of the study is listed with its state, not only the chain jobs of the last
    run's plan: the plan's other chains of the study (finished before, or left out of the run's
    targets) and the chain folders of its conditions that no plan names, after the jobs, and
    out of the study line's totals."""
    import shutil
    root = tmp_path / "results"
    shutil.copytree(partly[0], root)
    chains = partly[1]
    jobs = {n: (root / n, s.trials) for n, (_, s) in chains.items() if n.startswith("other_cost/")}
    write_plan(root, jobs, {}, {n: (root / n, s.trials) for n, (_, s) in chains.items()})
    shutil.copytree(root / "normal" / "chains" / "seed1_down", root / "normal" / "chains" / "seed9_down")
    lines = status(root)
    heads = [l.split()[:2] for l in lines if l and not l.startswith(" ") and "/chains/" in l.split()[0]]
    assert heads == [["other_cost/chains/seed1_up", "not"], ["other_cost/chains/seed1_down", "not"],
                     ["normal/chains/seed1_down", "stopped"], ["normal/chains/seed1_up", "done"],
                     ["normal/chains/seed9_down", "stopped"]], lines
    assert any(l.startswith("the study's chains that are no job of this run's plan") for l in lines)
    assert "every chain: 5, 1 done, 2 stopped, 2 not started" in lines
    study = [l for l in lines if l.startswith("study: ")][0]
    assert study.startswith(f"study: chains 0/2 done, 0 running: 0/{sum(t for _, t in jobs.values())} trials")


def test_reporter_prints_at_start_and_at_stop_once(partly):
    root, _ = partly
    lines = []
    rep = Reporter(root, 0, emit=lines.append)
    rep.start()
    rep.stop()
    rep.stop()
    assert len(lines) == 2 and all(" study: chains 1/4 done" in l for l in lines)

def test_reporter_goes_on_when_a_file_cannot_be_read(tmp_path):
    (tmp_path / PLAN).parent.mkdir(parents=True)
    (tmp_path / PLAN).write_text("{")
    assert " study: unavailable (JSONDecodeError" in Reporter(tmp_path, 0).line()


@pytest.mark.workflow
def test_workflow_prints_progress_but_not_in_a_dry_run(snakemake, smoke_chain, tmp_path):
    """A dry run prints no progress line and writes no plan; a run (one smoke chain) prints one
    at its start and one at its end, naming where the chain logs are, and plans that chain. The
    run is the session's smoke chain (tests/conftest.py: the same command, without -n)."""
    args = [f"{tmp_path}/normal/chains/seed1_up/summary.json", "--cores", "2", "--configfile",
            "profiles/smoke.yaml", "--config", f"results={tmp_path}", "progress_interval=3600"]
    r = snakemake("-n", *args)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "study:" not in r.stdout + r.stderr and not (tmp_path / PLAN).exists()
    tmp_path = smoke_chain.results
    out = smoke_chain.output.splitlines()
    study = [l for l in out if " study: " in l]
    n = condition(_smoke_config(tmp_path), "normal").chain_settings(1, "up").trials
    assert len(study) == 2, out
    assert study[0].endswith(f"chains 0/1 done, 0 running: 0/{n} trials (0%), walking -")
    assert f"chains 1/1 done, 0 running: {n}/{n} trials (100%), walking " in study[1]
    assert study[1].endswith(", all trials done")
    assert any(f"{tmp_path}/logs/chain_<condition>_seed<S>_<direction>.log" in l for l in out)
    plan = json.loads(smoke_chain.plan)                    # as that run wrote it
    assert list(plan["chains"]) == ["normal/chains/seed1_up"]
    assert sorted(plan["study_chains"]) == sorted(f"{c}/chains/seed1_{d}" for c, d in STUDY)


def test_a_run_without_chains_says_so(tmp_path):
    """A run of given modulators (the published profile) has no chains: the line says so, with
    no trial count or ETA of chains that do not exist."""
    line = progress_line(study_status(tmp_path))
    assert line.startswith("no chains") and "trials" not in line and "ETA" not in line, line


def test_gait_job_eta_from_its_log(tmp_path):
    """A gait job's ETA is its gaits left at the rate since its log's first line (cached gaits
    come first, at 0 s); one line, or lines without seconds, tell no rate, and a finished job
    has no ETA."""
    from reflexlib.search.progress import _items_done, items_eta
    log = tmp_path / "gaits.log"
    log.write_text("100/400 gaits, 0 s\n120/400 gaits, 10 s\n140/400 gaits, 20 s\n")
    assert _items_done(log) == (140, 400, 130.0)             # 2 gaits/s, 260 left
    assert items_eta(dict(items=140, items_total=400, items_eta_s=130.0)) == ", ETA 2 min"
    log.write_text("100/400 gaits, 0 s\n")
    assert _items_done(log)[:2] == (100, 400) and math.isnan(_items_done(log)[2])
    log.write_text("20/440 gaits\n40/440 gaits\n")
    assert _items_done(log)[:2] == (40, 440) and math.isnan(_items_done(log)[2])
    assert items_eta(dict(items=40, items_total=440, items_eta_s=math.nan)) == ""
    assert items_eta(dict(items=440, items_total=440, items_eta_s=0.0)) == ""
    assert _items_done(tmp_path / "absent.log") is None


def test_status_names_the_replacement_of_a_replaced_chain(partly, tmp_path):
    """A chain its condition's record chains/replaced.json replaces is shown with its
    replacement (README, "A chain can lose walking"); the others are not."""
    import json
    import shutil
    root = tmp_path / "results"
    shutil.copytree(partly[0], root)
    record = root / "normal" / "chains" / "replaced.json"
    record.write_text(json.dumps({"replaced": [{"dataset": 1, "chain": "down", "seed": 4, "why": "x"}]}))
    r = run_reflexlib("status", root)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    said = [i for i, l in enumerate(lines) if l.startswith("    replaced in its dataset by ")]
    assert len(said) == 1 and lines[said[0]] == f"    replaced in its dataset by seed4_down ({record})"
    owner = max(i for i, l in enumerate(lines[:said[0]]) if not l.startswith(" "))
    assert lines[owner].startswith("normal/chains/seed1_down ")


def test_status_shows_a_replaced_chain_the_plan_leaves_out(partly, tmp_path):
    """Rule chains plans only the datasets' chains, so a replaced one is not in its plan: status
    still lists it, after the planned chains, with its replacement, and leaves it out of the
    study's totals."""
    import shutil
    root = tmp_path / "results"
    shutil.copytree(partly[0], root)
    (root / "normal" / "chains" / "replaced.json").write_text(
        json.dumps({"replaced": [{"dataset": 1, "chain": "down", "seed": 4, "why": "x"}]}))
    kept = {n: v for n, v in partly[1].items() if n != "normal/chains/seed1_down"}
    write_plan(root, {n: (root / n, s.trials) for n, (_, s) in kept.items()}, {})
    r = run_reflexlib("status", root)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    heads = [l.split()[0] for l in lines if l and not l.startswith(" ") and "/chains/" in l.split()[0]]
    assert heads == list(kept) + ["normal/chains/seed1_down"], r.stdout
    said = [l for l in lines if l.startswith("    replaced in its dataset by ")]
    assert said == ["    replaced in its dataset by seed4_down "
                    f"({root / 'normal' / 'chains' / 'replaced.json'}); not in this run's plan, "
                    "nor in the study's totals"], r.stdout
    e = _expected(kept)
    total = sum(v["trials"] for v in e.values())
    study = [l for l in lines if l.startswith("study: ")]
    assert len(study) == 1 and f"/{total} trials" in study[0], r.stdout


def test_the_chains_finish_as_the_cores_pass_to_them(partly):
    """The ETA is the water-filling of the cores: the unfinished chains share them equally, none
    taking more than one, so the last one alone leaves a core idle; a chain not started costs
    per trial what the measured ones cost."""
    from reflexlib.search.progress import shared_finish
    assert shared_finish({"a": 1.0, "b": 3.0, "c": 4.0}, cores=2) == pytest.approx(
        {"a": 1.5, "b": 3.5, "c": 4.5})                       # 2/3 core each, then 1, then c alone
    assert shared_finish({"a": 1.0, "b": 3.0, "c": 4.0}, cores=2, per_chain=2)["c"] == pytest.approx(4.0)
    assert shared_finish({}, cores=2) == {}
    root, chains = partly
    plan = json.loads((root / PLAN).read_text())
    e = _expected(chains)
    down = e["normal/chains/seed1_down"]
    per_trial = down["seconds"] / down["done"]                # one core for the one measured chain
    left = {n: (c["trials"] - c["done"]) * per_trial for n, c in e.items() if n != "normal/chains/seed1_up"}
    st = study_status(root, plan, now=time.time(), cores=2)
    want = shared_finish(left, cores=2)
    assert {n: c["finish_s"] for n, c in st["chains"].items()} == pytest.approx(
        {**want, "normal/chains/seed1_up": 0.0})
    assert st["eta_s"] == pytest.approx(max(want.values()))
    assert max(want.values()) < sum(left.values())            # two cores beat one


def test_a_chains_rate_is_that_of_its_latest_hour(tmp_path):
    """A chain carried across sessions ran slower at times (another machine, other work on the
    cores): its rate and ETA are those of its latest RATE_WINDOW seconds of generations, not its
    mean since the start, and status says so."""
    from reflexlib.search import RATE_WINDOW, chain_status
    out = tmp_path / "results" / "normal" / "chains" / "seed1_up"
    out.mkdir(parents=True)
    (out / "settings.json").write_text(json.dumps(dict(popsize=20, generations=300, targets=[1.3, 1.4],
                                                       chain="up", seed=1)))
    slow, fast = 100, int(RATE_WINDOW / 10) + 20          # 100 s generations, then 10 s ones
    pd.DataFrame(dict(target=1.3, generation=range(slow + fast), walking=0.5, steps=1000, injected=0,
                      seconds=[100.0] * slow + [10.0] * fast)).to_csv(out / "convergence.csv", index=False)
    st = chain_status(out)
    assert st["trials_per_s"] == pytest.approx(2.0) and st["rate_window_s"] == pytest.approx(RATE_WINDOW)
    assert st["eta_s"] == pytest.approx((20 * 600 - 20 * (slow + fast)) / 2.0)
    r = run_reflexlib("status", tmp_path / "results")
    assert r.returncode == 0, r.stderr
    assert "2.00 trials/s (last 60 min), ETA " in r.stdout, r.stdout
    # a single generation longer than the window still gives a rate: its own
    pd.DataFrame(dict(target=1.3, generation=[0], walking=0.5, steps=1000, injected=0,
                      seconds=[2 * RATE_WINDOW])).to_csv(out / "convergence.csv", index=False)
    st = chain_status(out)
    assert st["trials_per_s"] == pytest.approx(20 / (2 * RATE_WINDOW))
