"""Imported by pytest before any test module: the markers' rules and the fixtures several test
modules share, each made once per test session (the expensive ones: a copy of the checkout, the
smoke study run end to end, one smoke chain run by the workflow, the published modulators' gaits).
"""
# First, before numpy: reflexlib pins the OpenBLAS kernels numpy loads (reflexlib.BLAS_CORE),
# which the search's bits depend on (tests/test_golden.py's chain).
import reflexlib  # noqa: F401

import functools
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

from job_logs import failed_job_logs

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = [sys.executable, "-m", "snakemake"]
#: what a run writes into a checkout, and what is not the workflow's: not copied
NOT_COPIED = shutil.ignore_patterns(".snakemake", ".venv", "results", ".git", "__pycache__",
                                    "*.egg-info", ".pytest_cache", "MUJOCO_LOG.TXT")
#: the smoke study's results folder, relative to its checkout: a space and a ';' in it (every path
#: reaches the shell quoted); relative, so that another checkout's run (the SLURM test's) writes
#: the same bytes where a product names its run's folder
SMOKE_RESULTS = "results/smoke; run"


#: the smoke study and the SLURM cluster: with pytest-xdist (``-n 2 --dist loadgroup``) the tests
#: that read them run in one worker, so the study is made once (the SLURM comparison reads it as
#: its local run) and one SLURM cluster runs at a time
SHARED_RUNS = {"smoke_study", "cluster"}
#: other session fixtures made once per process, each read by a group of its own, which may run
#: beside the shared runs': the smoke chain (its own run, in a results folder of its own) and the
#: published modulators' gaits
SHARED_GROUPS = {"smoke_chain": "smoke_chain", "published_gait": "published_gaits"}


def xdist_group(item) -> str | None:
    """The pytest-xdist group of a test: the shared runs' (:data:`SHARED_RUNS`) for a reader of
    one of them; :data:`SHARED_GROUPS`'s for a reader of another shared session fixture; for a
    test of a module-scoped fixture (made once per process), its module's; else none (any
    worker)."""
    names = set(getattr(item, "fixturenames", ()))
    if SHARED_RUNS & names:
        return "shared_runs"
    for name, group in SHARED_GROUPS.items():
        if name in names:
            return group
    defs = getattr(getattr(item, "_fixtureinfo", None), "name2fixturedefs", {})
    if any(d.scope == "module" for name in names for d in defs.get(name, ())):
        return f"module:{item.module.__name__}"
    return None


def pytest_collection_modifyitems(config, items):
    """A test that runs the workflow (a dry run included) or a SLURM cluster is slow: the fast
    tier (``-m "not slow"``) leaves it out. Under pytest-xdist, the readers of a shared fixture
    form one group (:func:`xdist_group`). The SLURM tests come first: their group is the longest
    (the smoke study made twice, locally and through SLURM, side by side), so it starts first
    and the other worker takes everything else meanwhile."""
    xdist = config.pluginmanager.hasplugin("xdist")
    for item in items:
        if item.get_closest_marker("workflow") or item.get_closest_marker("slurm"):
            item.add_marker(pytest.mark.slow)
        group = xdist_group(item) if xdist else None
        if group:
            item.add_marker(pytest.mark.xdist_group(group))
    items.sort(key=lambda item: item.get_closest_marker("slurm") is None)     # stable: else as collected


def copy_checkout(repo: Path) -> Path:
    """A copy of the checkout's workflow, code, notebooks, config and profiles at ``repo`` (not its
    results/, .snakemake/, venv or git data), with ../shared beside it as the config's paths
    expect (where the checkout has it)."""
    shutil.copytree(ROOT, repo, ignore=NOT_COPIED, symlinks=True)
    if (ROOT.parent / "shared").exists() and not (repo.parent / "shared").exists():
        (repo.parent / "shared").symlink_to(ROOT.parent / "shared")
    return repo


@pytest.fixture(scope="session")
def checkout(tmp_path_factory) -> Path:
    """A copy of the checkout, with ../shared beside it as the config's paths expect."""
    return copy_checkout(tmp_path_factory.mktemp("checkout") / "repo")


@pytest.fixture
def snakemake(checkout):
    """Snakemake in the session's copy of the checkout: ``snakemake(*args)`` -> CompletedProcess."""
    def run(*args, timeout=1800):
        return subprocess.run(SNAKEMAKE + list(args), cwd=checkout, capture_output=True, text=True,
                              timeout=timeout)
    return run


@dataclass(frozen=True)
class Run:
    """A finished Snakemake run: its checkout, its results folder, the process, its seconds."""
    repo: Path
    results: Path
    process: subprocess.CompletedProcess
    seconds: float

    @property
    def output(self) -> str:
        return self.process.stdout + self.process.stderr


def run_or_fail(repo: Path, results: Path, *args, timeout=1800) -> Run:
    """Snakemake ``args`` in ``repo``; a failed run fails the test with the end of its output and
    the log of every job that failed (a notebook's traceback is in its log)."""
    t0 = time.perf_counter()
    try:
        r = subprocess.run(SNAKEMAKE + list(args), cwd=repo, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired as e:
        said = "".join(x.decode(errors="replace") if isinstance(x, bytes) else x
                       for x in (e.stdout, e.stderr) if x)
        pytest.fail(f"snakemake {' '.join(args)} in {repo} still ran after {timeout} s:\n" + said[-5000:],
                    pytrace=False)
    run = Run(repo, results, r, time.perf_counter() - t0)
    if r.returncode != 0:
        pytest.fail(f"snakemake {' '.join(args)} failed in {repo}:\n" + run.output[-5000:]
                    + failed_job_logs(repo, run.output), pytrace=False)
    return run


@pytest.fixture(scope="session")
def smoke_study(checkout) -> Run:
    """The smoke study (profiles/smoke.yaml) run end to end ONCE per session, on 2 cores, in the
    session's copy of the checkout, into ``SMOKE_RESULTS``: real (tiny) computation through every
    rule and notebook. Every test that needs a finished small run reads it and leaves it as it is;
    a test that must see a run fail or be stopped makes its own."""
    return run_or_fail(checkout, checkout / SMOKE_RESULTS, "--cores", "2", "--configfile",
                       "profiles/smoke.yaml", "--config", f"results={SMOKE_RESULTS}", timeout=1500)


#: the smoke study's first chain
SMOKE_CHAIN = "normal/chains/seed1_up"


@dataclass(frozen=True)
class ChainRun(Run):
    """The smoke chain's run, with the plan it wrote and its chain files as the run left them."""
    plan: str = ""
    files: tuple = ()


@pytest.fixture(scope="session")
def smoke_chain(checkout, tmp_path_factory) -> ChainRun:
    """The smoke profile's first chain (normal seed 1 up) alone, run by the workflow on 2 cores
    into a results folder of its own, progress lines at the start and the end only
    (progress_interval=3600); with the plan the run wrote (logs/study_plan.json) and the bytes of
    the chain's summary.json and convergence.csv, taken right after the run."""
    results = tmp_path_factory.mktemp("smoke_chain")
    run = run_or_fail(checkout, results, f"{results}/{SMOKE_CHAIN}/summary.json", "--cores", "2",
                      "--configfile", "profiles/smoke.yaml", "--config", f"results={results}",
                      "progress_interval=3600")
    from reflexlib.search.progress import PLAN
    folder = results / SMOKE_CHAIN
    return ChainRun(run.repo, run.results, run.process, run.seconds, plan=(results / PLAN).read_text(),
                    files=tuple((n, (folder / n).read_bytes()) for n in ("summary.json", "convergence.csv")))


@pytest.fixture(scope="session")
def published_gait():
    """``published_gait(path, target)``: reflexlib.modulator.gait.generated_gait of the modulator CSV at
    ``path`` at ``target`` under the default protocol, computed once per session (the published
    modulators' gaits, which the fidelity, golden and transitions tests each check). The result
    is shared: read it, do not change it."""
    from reflexlib.modulator.gait import generated_gait
    from reflexlib.modulator.pwls import Modulator

    @functools.lru_cache(maxsize=None)
    def gait(path: Path, target: float):
        return generated_gait(Modulator.read_csv(path), target)

    return lambda path, target: gait(Path(path), float(target))
