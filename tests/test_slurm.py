"""The cluster profile on a real SLURM: the smoke study through ``--profile profiles/slurm`` (the
executor plugin submitting real ``sbatch`` jobs to a single-node cluster with accounting, see
``slurm_cluster.py``) gives the same products as a local smoke run made here from the same code;
every job shows in ``sacct``; a chain job cancelled with ``scancel`` resumes from its checkpoint to
the identical dataset, by running the workflow again and by the profile's ``retries``.

Each run works in its own copy of the repository, so ``results/`` of the checkout is not touched;
the local smoke run is the session's smoke study (tests/conftest.py), made once for every test
that reads it.
Skips, naming why, where a cluster cannot be started (not root, packages absent, a SLURM of the
machine's own); ``.ci/run`` installs the packages.
"""
import collections
import json
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd
import pytest

from reflexlib.report.datasets import WALL_TIME_COLUMNS

import slurm_cluster
from conftest import SMOKE_RESULTS, copy_checkout
from job_logs import failed_job_logs

pytestmark = pytest.mark.slurm

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = [sys.executable, "-m", "snakemake"]
#: the chain and gait jobs get 2 cores: the profile's 8 do not fit this 2-CPU node
CORES_PER_JOB = 2


@pytest.fixture(scope="module")
def cluster():
    why = slurm_cluster.unavailable()
    if why:
        pytest.skip(f"SLURM cannot be started here: {why}")
    pytest.importorskip("snakemake_executor_plugin_slurm")
    # a SIGTERM (a CI timeout) unwinds through the teardown below instead of leaving daemons
    previous = signal.signal(signal.SIGTERM, slurm_cluster.interrupt)
    try:
        with slurm_cluster.SlurmCluster(cpus=2) as c:
            yield c
    finally:
        signal.signal(signal.SIGTERM, previous)


def repo_copy(dest: Path) -> Path:
    """The checkout's workflow and code without its venv, git data and results."""
    shutil.copytree(ROOT, dest, ignore=shutil.ignore_patterns(
        ".venv", ".git", "results", ".snakemake", "__pycache__", ".pytest_cache", "*.egg-info"))
    return dest


def through_slurm(c: slurm_cluster.SlurmCluster) -> list[str]:
    """What a user of this cluster adds to ``--profile profiles/slurm``: partition, account and
    cores per job (docs/cluster.md), and quick status polling for a short run.
    (On the command line these replace the profile's ``default-resources`` and ``set-*`` lists,
    so all their entries are repeated.)"""
    n = CORES_PER_JOB
    return ["--profile", "profiles/slurm",
            "--default-resources", f"slurm_partition={c.partition}", f"slurm_account={c.account}",
            "runtime=60", "mem_mb=1000", "cpus_per_task=1",
            "--set-threads", f"chain={n}", f"gaits={n}",
            "--set-resources", f"chain:cpus_per_task={n}", f"gaits:cpus_per_task={n}",
            "chain:mem_mb=2000", "gaits:mem_mb=2000",
            "--slurm-init-seconds-before-status-checks", "1", "--seconds-between-status-checks", "2"]


def run_snakemake(cwd: Path, args: list[str], env: dict | None = None, meanwhile=None, timeout=1200):
    """Snakemake ``args`` in ``cwd``: (CompletedProcess, its seconds). With ``meanwhile``, that
    runs here while Snakemake runs in the background. Its output goes to a file (a pipe would
    fill and stop it while nobody reads)."""
    t0 = time.perf_counter()
    with tempfile.TemporaryFile("w+") as out:
        proc = subprocess.Popen(SNAKEMAKE + args, cwd=cwd, env=env, stdout=out, stderr=subprocess.STDOUT,
                                text=True)
        try:
            if meanwhile is not None:
                meanwhile()
            proc.wait(timeout=timeout)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        out.seek(0)
        said = out.read()
    return subprocess.CompletedProcess(proc.args, proc.returncode, said, ""), time.perf_counter() - t0


def job_stats(out: str) -> dict[str, int]:
    """Jobs per rule from the "Job stats:" table Snakemake prints when it starts."""
    lines = out.splitlines()
    rows = {}
    for line in lines[lines.index("Job stats:") + 3:]:      # after "job count" and its dashes
        name, count = line.split()
        if name == "total":
            return rows
        rows[name] = int(count)
    raise AssertionError("no total in Snakemake's job stats")


def rule_of(comment: str) -> str:
    """The rule name in the plugin's job comment ``rule_<name>[_wildcards_<...>]``."""
    assert comment.startswith("rule_"), comment
    return comment[len("rule_"):].split("_wildcards_")[0]


# -- the products of two runs ------------------------------------------------------------------

#: files whose bytes differ from run to run by design (what they hold is compared elsewhere)
NOT_COMPARED = {
    "logs": "timestamps and progress rates",
    "benchmarks": "measured durations",
    "notebooks": "execution timestamps (their figures and tables are compared)",
    "manifest.json": "date and measured durations",
    "REPORT.md": "date and measured durations (its numbers come from tables/, compared)",
    "checkpoint.pkl": "elapsed seconds (the chain's datasets are compared)",
    "chain.log": "progress lines with rates and times",
    "lock": "the last writer's pid, host and start time",
}


PDF_DATE = re.compile(rb"/CreationDate \(D:[^)]*\)")


def product_files(root: Path) -> set[str]:
    return {p.relative_to(root).as_posix() for p in root.rglob("*") if p.is_file()}


def differences(a: Path, b: Path) -> list[str]:
    """Where two results trees differ: files present in one only, or with other content."""
    fa, fb = product_files(a), product_files(b)
    out = [f"only in {a if f in fa else b}: {f}" for f in sorted(fa ^ fb)]
    for f in sorted(fa & fb):
        parts = f.split("/")
        if parts[0] in NOT_COMPARED or parts[-1] in NOT_COMPARED:
            continue
        pa, pb = a / f, b / f
        if f.endswith(".parquet"):
            same = pd.read_parquet(pa).equals(pd.read_parquet(pb))
        elif parts[-1] == "convergence.csv":     # a chain's log; its "seconds" column is wall time
            same = pd.read_csv(pa).drop(columns="seconds").equals(pd.read_csv(pb).drop(columns="seconds"))
        elif parts[-1] in ("dataset_summary.csv", "dataset_efficiency_by_machine.csv"):
            # notebook 01's tables: their timing is wall time
            ta, tb = pd.read_csv(pa), pd.read_csv(pb)
            timing = [c for c in WALL_TIME_COLUMNS if c in ta.columns]
            same = ta.drop(columns=timing).equals(tb.drop(columns=timing))
        elif parts[-1] == "summary.json":        # a finished chain; "wall_seconds" is wall time
            ja, jb = (json.loads(p.read_text()) for p in (pa, pb))
            same = {**ja, "wall_seconds": 0} == {**jb, "wall_seconds": 0}
        elif f.endswith(".pdf"):                 # matplotlib stamps the time of writing
            same = PDF_DATE.sub(b"", pa.read_bytes()) == PDF_DATE.sub(b"", pb.read_bytes())
        else:
            same = pa.read_bytes() == pb.read_bytes()
        if not same:
            out.append(f"differs: {f}")
    return out


def test_the_smoke_study_through_slurm_equals_a_local_run(cluster, request, tmp_path_factory):
    """The local run is the session's smoke study (tests/conftest.py: --cores 2, in a copy of the
    checkout with ../shared beside it, into SMOKE_RESULTS); the run through SLURM is made in a copy
    of its own, laid out the same way, with the same command line but the profile. The SLURM run
    is started first and the local one made while it runs (this test is the first of its group,
    tests/conftest.py): much of a SLURM run is waiting for submissions and status checks."""
    remote = copy_checkout(tmp_path_factory.mktemp("smoke") / "slurm")
    args = ["--configfile", "profiles/smoke.yaml", "--config", f"results={SMOKE_RESULTS}"]
    before = {j["JobID"] for j in cluster.sacct("JobID")}
    r, t_slurm = run_snakemake(remote, [*through_slurm(cluster), *args], cluster.env,
                               meanwhile=lambda: request.getfixturevalue("smoke_study"))
    smoke_study = request.getfixturevalue("smoke_study")
    assert r.returncode == 0, (r.stdout + r.stderr)[-5000:] + failed_job_logs(remote, r.stdout + r.stderr)
    print(f"\nsmoke study, side by side: local --cores 2 {smoke_study.seconds:.0f} s, through SLURM "
          f"{t_slurm:.0f} s")

    # every job of the run, and no other, ran as a SLURM job of this account and partition
    jobs = [j for j in cluster.sacct("JobID", "Comment", "State", "ExitCode", "Account", "Partition",
                                     "AllocCPUS") if j["JobID"] not in before]
    ran = collections.Counter(rule_of(j["Comment"]) for j in jobs)
    # (the target rule "all" runs in the submitting Snakemake, not as a job)
    planned = {k: v for k, v in job_stats(r.stdout + r.stderr).items() if k != "all"}
    assert ran == planned
    print(f"sacct: {len(jobs)} jobs ({dict(sorted(ran.items()))})")
    for j in jobs:
        assert (j["State"], j["ExitCode"]) == ("COMPLETED", "0:0"), j
        assert (j["Account"], j["Partition"]) == (cluster.account, cluster.partition), j
        if rule_of(j["Comment"]) in ("chain", "gaits"):
            assert int(j["AllocCPUS"]) == CORES_PER_JOB, j

    a, b = smoke_study.results, remote / SMOKE_RESULTS
    assert (b / "REPORT.md").exists() and len(product_files(b)) == len(product_files(a))
    diff = differences(a, b)
    assert not diff, "\n".join(diff)


# -- resumption under SLURM ------------------------------------------------------------------

#: one chain long enough to be cancelled twice while it runs (2 targets x 10 generations x 8)
RESUME_CONFIG = """\
results: results/resume
run: [normal]
conditions:
  normal:
    seeds: [1]
    chains: {up: [1.3, 1.4], down: [1.2, 1.1], step: 0.1}
    generations: 10
    popsize: 8
    mu: 4
    degree: 2                  # a modulator of these 4 targets (the config check refuses 6)
"""
CHAIN = "results/resume/normal/chains/seed1_up"
LOG = "results/resume/logs/chain_normal_seed1_up.log"
PROGRESS = re.compile(r"target (\d+\.\d+) gen +(\d+)/ *\d+ .*\((\d+)/(\d+)\)")


#: the line each run of the chain script starts with (workflow/scripts/chain.py)
RUN_HEADER = re.compile(r"^\d+ trials: ChainSettings\(", re.M)


def progress(repo: Path) -> list[tuple[float, int, int]]:
    """(target, generation, trials done) of each generation line of the current attempt in the
    chain job's log. Snakemake empties the log when a job starts; the chain script then copies
    the chain's history (``chain.log``: every earlier run, each under its own header line) into
    it before its own header, so the current attempt's lines are those after the last header."""
    p = repo / LOG
    text = p.read_text() if p.exists() else ""
    starts = [m.start() for m in RUN_HEADER.finditer(text)]
    text = text[starts[-1]:] if starts else text
    return [(float(m[1]), int(m[2]), int(m[3])) for m in PROGRESS.finditer(text)]


def cancel_chain_when(c, repo: Path, proc: subprocess.Popen, reached, timeout=300) -> None:
    """scancel the running chain job once its log shows ``reached(progress)``."""
    t0 = time.time()
    while time.time() - t0 < timeout:
        assert proc.poll() is None, f"snakemake ended before the cancel:\n{proc.communicate()}"
        if reached(progress(repo)):
            running = [line.split() for line in c.run("squeue", "-h", "-t", "RUNNING", "-o",
                                                      "%i %k").stdout.splitlines()]
            ids = [i for i, comment in running if rule_of(comment) == "chain"]
            assert len(ids) == 1, running
            c.run("scancel", ids[0])
            return
        time.sleep(0.2)
    log = (repo / LOG).read_text()[-2000:] if (repo / LOG).exists() else "(no log)"
    raise AssertionError(f"the chain did not reach the cancel point in {timeout} s: {progress(repo)}"
                         f"\n{LOG}:\n{log}")


def test_a_cancelled_chain_job_resumes_to_the_same_dataset(cluster, tmp_path_factory):
    base = tmp_path_factory.mktemp("resume")
    (base / "resume.yaml").write_text(RESUME_CONFIG)
    args = [f"{CHAIN}/summary.json", "--configfile", str(base / "resume.yaml")]
    local, remote = repo_copy(base / "local"), repo_copy(base / "slurm")
    r, t_local = run_snakemake(local, ["--cores", "2", *args])
    assert r.returncode == 0, (r.stdout + r.stderr)[-5000:]
    lam, G = 8, 10
    before = {j["JobID"] for j in cluster.sacct("JobID")}

    def start(*extra):
        nonlocal t0
        t0 = time.perf_counter()
        return subprocess.Popen(SNAKEMAKE + through_slurm(cluster) + list(extra) + args, cwd=remote,
                                env=cluster.env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                text=True)

    proc, t0 = None, 0.0
    try:
        # 1. cancelled in the first target, no retry: the workflow fails; run it again
        proc = start("--retries", "0")
        cancel_chain_when(cluster, remote, proc, lambda p: len(p) >= 3)
        out = proc.communicate(timeout=600)[0]
        t_first = time.perf_counter() - t0
        assert proc.returncode != 0, out[-3000:]
        assert (remote / CHAIN / "checkpoint.pkl").exists()
        assert not (remote / CHAIN / "summary.json").exists()
        first = [d for _, _, d in progress(remote)]
        assert first[0] == lam and len(first) < 2 * G, first       # started afresh, stopped early

        # 2. the run again, cancelled in the second target: the profile's retries resubmit it
        proc = start()
        cancel_chain_when(cluster, remote, proc, lambda p: p and p[-1][0] == 1.4 and p[-1][1] >= 3)
        second = [d for _, _, d in progress(remote)]                # up to the cancel, at least
        out = proc.communicate(timeout=900)[0]
        t_second = time.perf_counter() - t0
        assert proc.returncode == 0, out[-5000:]
    finally:
        if proc is not None and proc.poll() is None:
            proc.kill()
            proc.communicate()

    # each attempt took up where the previous one's last checkpoint left it (a restart would
    # begin again at one generation's worth of trials): the run again went on right after the
    # last generation attempt 1 logged, the retry after (at least) where attempt 2 was cancelled
    third = [d for _, _, d in progress(remote)]
    assert second[0] == first[-1] + lam, (first, second)
    assert third[0] > second[-1] and third[-1] == 2 * G * lam, (second, third)
    for attempt in (first, second, third):
        assert all(b - a == lam for a, b in zip(attempt, attempt[1:])), attempt
    print(f"\nresumption: local chain {t_local:.0f} s; through SLURM, run cancelled {t_first:.0f} s, "
          f"run again (cancelled, retried) {t_second:.0f} s; trials done at the starts of the three "
          f"attempts {first[0]}, {second[0]}, {third[0]} of {2 * G * lam}")
    states = [j["State"].split()[0] for j in cluster.sacct("JobID", "Comment", "State")
              if j["JobID"] not in before and rule_of(j["Comment"]) == "chain"]
    assert states == ["CANCELLED", "CANCELLED", "COMPLETED"], states
    diff = differences(local / CHAIN, remote / CHAIN)
    assert not diff, "\n".join(diff)
    assert (remote / CHAIN / "summary.json").exists()
