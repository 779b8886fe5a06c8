"""Dataset sweeps: tiny chains, kill -9 and resume, workers, covariance carry-over, mismatches."""
import json
import math
import os
import pickle
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import reflexlib
from reflexlib.physics import params as P
from reflexlib.search import (DATASET_COLUMNS, MAX_REDRAWS, MIN_POPSIZE, ChainSettings, CheckpointMismatch,
                              noise_seed, ask_in_bounds, read_dataset, carry_over, chain_targets,
                              new_strategy, run_chain, sampling_covariance)
from reflexlib.search.sampler import _es_seed
from reflexlib.physics.trial import Setup, evaluate

from cli_in_process import run_reflexlib

TINY = dict(targets=(1.3, 1.4), generations=3, popsize=6, mu=3, seed=4,
            setup=Setup(T=250, noise_start=100))
FOUR = {**TINY, "generations": 4}


def test_published_targets():
    assert chain_targets("up") == (1.3, 1.4, 1.5, 1.6, 1.7, 1.8, 1.9, 2.0)
    assert chain_targets("down") == (1.2, 1.1, 1.0, 0.9, 0.8, 0.7, 0.6, 0.5, 0.4)
    s = ChainSettings.published("up")
    assert (s.generations, s.popsize, s.mu, s.sigma0) == (300, 20, 10, 0.1)
    assert s.trials + ChainSettings.published("down").trials == 102_000


def test_tiny_chain_dataset(tmp_path):
    s = ChainSettings(**TINY)
    ds = run_chain(s, tmp_path / "a", workers=1, stream=open(os.devnull, "w"))
    assert list(ds.columns) == DATASET_COLUMNS
    assert 0 < len(ds) <= 2 * 3 * 6
    assert set(ds.target) <= {1.3, 1.4} and set(ds.generation) <= {0, 1, 2}
    assert ds.speed.between(0, 3).all() and (ds.cot > 0).all()
    conv = pd.read_csv(tmp_path / "a" / "convergence.csv")
    assert len(conv) == 6 and {"best_f", "mean_f", "walking", "sigma", "steps"} <= set(conv.columns)
    assert conv.steps.between(6, 6 * 250).all()
    assert read_dataset(tmp_path / "a").equals(ds)
    summary = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert summary["walking_samples"] == len(ds) and summary["control_steps"] == conv.steps.sum()
    assert sorted(summary["parts"]) == sorted(p.name for p in (tmp_path / "a" / "parts").iterdir())
    # a finished chain run again returns the same dataset without computing anything
    t = time.time()
    assert run_chain(s, tmp_path / "a", workers=1, stream=open(os.devnull, "w")).equals(ds)
    assert time.time() - t < 5


def test_workers_do_not_change_the_dataset(tmp_path):
    s = ChainSettings(**{**TINY, "chain": "up"})      # with the start mean injected
    a = run_chain(s, tmp_path / "one", workers=1, stream=open(os.devnull, "w"))
    b = run_chain(s, tmp_path / "two", workers=2, stream=open(os.devnull, "w"))
    pd.testing.assert_frame_equal(a, b)


def test_killed_chain_resumes_to_the_same_dataset(tmp_path):
    """kill -9 after the first generation, resume, and compare with an uninterrupted run."""
    args = [sys.executable, "-m", "reflexlib", "chain", "--targets", "1.3", "1.4", "--generations", "3",
            "--popsize", "6", "--mu", "3", "--seed", "4", "--workers", "1", "--steps", "250"]
    out = tmp_path / "killed"
    p = subprocess.Popen(args + ["--out", str(out)], stderr=subprocess.PIPE, stdout=subprocess.DEVNULL)
    conv = out / "convergence.csv"
    deadline = time.time() + 120
    while time.time() < deadline:
        if conv.exists() and len(pd.read_csv(conv)) >= 1:
            break
        time.sleep(0.05)
    p.send_signal(signal.SIGKILL)
    p.wait()
    assert not (out / "summary.json").exists(), "the chain finished before it was killed"
    done = len(pd.read_csv(conv))
    assert 1 <= done < 6
    # what a kill during write_atomic leaves: a temporary file beside the checkpoint and a part
    left = [out / "checkpoint.pkl.tmp999999", out / "parts" / "00_target_1.300.parquet.tmp999998"]
    for f in left:
        f.write_bytes(b"half a file")
    r = subprocess.run(args + ["--out", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert not any(f.exists() for f in left)
    assert "removed what a stopped run left: checkpoint.pkl.tmp999999, parts/00_target_1.300.parquet.tmp999998" in r.stderr
    resumed = read_dataset(out)
    s = ChainSettings(targets=(1.3, 1.4), generations=3, popsize=6, mu=3, seed=4, chain="custom",
                      setup=Setup(T=250))
    whole = run_chain(s, tmp_path / "whole", workers=1, stream=open(os.devnull, "w"))
    pd.testing.assert_frame_equal(resumed, whole)
    files = lambda d: sorted(str(p.relative_to(d)) for p in d.rglob("*") if p.name != "lock")
    assert files(out) == files(tmp_path / "whole")
    for name in files(out):
        if name.startswith("parts/"):
            assert (out / name).read_bytes() == (tmp_path / "whole" / name).read_bytes(), name


def test_mismatched_checkpoint_is_refused(tmp_path, tiny_whole):
    _copy(tiny_whole[0], tmp_path / "c")                  # a finished chain of TINY
    other = ChainSettings(**{**TINY, "generations": 4})
    with pytest.raises(CheckpointMismatch, match="generations"):
        run_chain(other, tmp_path / "c", workers=1, stream=open(os.devnull, "w"))


def test_carry_over_keeps_mean_and_covariance_resets_sigma_and_paths():
    s = ChainSettings(**TINY)
    es = new_strategy(P.START_MEAN, s, 3)
    rng = np.random.default_rng(0)
    for _ in range(15):                    # adapt C, σ and the paths on a toy function
        X = es.ask()
        es.tell(X, [float(np.sum((np.asarray(x) - P.START_MEAN * 1.05) ** 2 / (np.abs(P.START_MEAN) + 1e-3)))
                    + rng.normal() * 1e-9 for x in X])
    assert es.sigma != s.sigma0 and np.any(es.pc != 0) and np.any(es.adapt_sigma.ps != 0)
    new = carry_over(es, s, 5)
    assert new.sigma == s.sigma0
    assert np.array_equal(new.mean, es.mean)
    assert not np.any(new.pc) and not np.any(new.adapt_sigma.ps)        # evolution paths emptied
    # the sampled covariance of the new search is σ0² times the old one's C (σ² C of the old
    # search rescaled by (σ0/σ)²)
    expected = sampling_covariance(es) * (s.sigma0 / es.sigma) ** 2
    np.testing.assert_allclose(sampling_covariance(new), expected, rtol=1e-12, atol=0)


def test_sampling_covariance_is_what_pycma_samples():
    """The formula checked against pycma's own samples, far from the bounds."""
    s = ChainSettings(**TINY)
    es = new_strategy(P.START_MEAN, s, 3)
    import cma
    es2 = cma.CMAEvolutionStrategy(P.START_MEAN.tolist(), s.sigma0,
                                   {"CMA_stds": np.sqrt(0.2 * np.abs(P.START_MEAN)), "seed": 3,
                                    "verbose": -9, "popsize": 6})
    es2.sm, es2.sigma_vec = es.sm, es.sigma_vec
    X = np.asarray(es2.ask(40000))
    np.testing.assert_allclose(np.cov(X.T).diagonal(), sampling_covariance(es2).diagonal(), rtol=0.05)


def test_start_covariance_is_diag_of_variances():
    s = ChainSettings(**TINY)
    es = new_strategy(P.START_MEAN, s, 3)
    C = sampling_covariance(es)
    np.testing.assert_allclose(np.diag(C), s.sigma0**2 * 0.2 * np.abs(P.START_MEAN), rtol=1e-3)
    assert np.allclose(C - np.diag(np.diag(C)), 0)


@pytest.mark.parametrize("bad", [dict(targets=()), dict(generations=0), dict(mu=7, popsize=6),
                                 dict(targets=(-1.0,)), dict(sigma0=0), dict(popsize=2, mu=1)])
def test_bad_chain_settings(bad):
    with pytest.raises(ValueError):
        ChainSettings(**{**TINY, **bad})


@pytest.mark.parametrize("lam", [3, 5])
def test_small_populations_run_past_their_first_generation(tmp_path, lam):
    """Below λ = 6 pycma would mirror its samples by default, which one-at-a-time asking cannot
    serve ("Found unused injected direction/solutions" in generation 2); mirrors are off."""
    s = ChainSettings(**{**TINY, "popsize": lam, "mu": 1, "generations": 2, "targets": (1.3,)})
    run_chain(s, tmp_path / "c", workers=1, stream=open(os.devnull, "w"))
    assert len(pd.read_csv(tmp_path / "c" / "convergence.csv")) == 2
    with pytest.raises(ValueError, match=f"popsize >= {MIN_POPSIZE}"):
        ChainSettings(**{**TINY, "popsize": MIN_POPSIZE - 1, "mu": 1})


def _descendants(pid):
    kids = {}
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                ppid = int((p / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            kids.setdefault(ppid, []).append(int(p.name))
    out, todo = [], [pid]
    while todo:
        for c in kids.get(todo.pop(), []):
            out.append(c)
            todo.append(c)
    return out


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="uses /proc and PR_SET_PDEATHSIG")
def test_killed_chain_leaves_no_worker_behind(tmp_path):
    args = [sys.executable, "-m", "reflexlib", "chain", "--targets", "1.3", "--generations", "50",
            "--popsize", "6", "--mu", "3", "--workers", "2", "--steps", "250", "--out", str(tmp_path / "c")]
    p = subprocess.Popen(args, stderr=subprocess.DEVNULL, stdout=subprocess.DEVNULL)
    conv = tmp_path / "c" / "convergence.csv"
    deadline = time.time() + 120
    while time.time() < deadline and not conv.exists():
        time.sleep(0.05)
    workers = _descendants(p.pid)
    assert len(workers) >= 2
    p.send_signal(signal.SIGKILL)
    p.wait()
    deadline = time.time() + 20
    while time.time() < deadline and any(Path(f"/proc/{w}").exists() and
                                         "Z" != (Path(f"/proc/{w}/stat").read_text().rsplit(")", 1)[1].split()[0]
                                                 if Path(f"/proc/{w}/stat").exists() else "Z") for w in workers):
        time.sleep(0.2)
    alive = [w for w in workers if Path(f"/proc/{w}/stat").exists()
             and Path(f"/proc/{w}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"]
    assert not alive, f"workers still running after the chain was killed: {alive}"


# ---- sampling as the published run did (docs/protocol.md §1) ------------------------------------------
def _truncated_normal(mu, sd, lo, hi):
    """Mean and std of N(mu, sd²) truncated to [lo, hi]."""
    phi = lambda z: math.exp(-z * z / 2) / math.sqrt(2 * math.pi)       # noqa: E731
    Phi = lambda z: 0.5 * (1 + math.erf(z / math.sqrt(2)))              # noqa: E731
    a, b = (lo - mu) / sd, (hi - mu) / sd
    Z = Phi(b) - Phi(a)
    m = (phi(a) - phi(b)) / Z
    var = 1 + (a * phi(a) - b * phi(b)) / Z - m * m
    return mu + sd * m, sd * math.sqrt(var)


def test_rejection_sampler_gives_the_truncated_gaussian_near_a_bound():
    """A coordinate 0.3 σ below its upper bound: the accepted samples' mean and spread are the
    truncated Gaussian's. pycma's bound transform (the old sampler) shrinks the spread instead."""
    s = ChainSettings(**{**TINY, "popsize": 20, "mu": 10})
    i = P.NAMES.index("p_SOL")
    lo, hi = P.BOUNDS[i]
    sd = s.sigma0 * math.sqrt(s.cov_factor * abs(P.START_MEAN[i]))
    mean = (P.BOUNDS[:, 0] + P.BOUNDS[:, 1]) / 2          # every other coordinate far inside
    mean[i] = hi - 0.3 * sd
    es = new_strategy(mean, s, 11)
    X = np.array([x for _ in range(150) for x in ask_in_bounds(es)[0]])
    assert ((X >= P.BOUNDS[:, 0]) & (X <= P.BOUNDS[:, 1])).all()
    m_t, s_t = _truncated_normal(mean[i], sd, lo, hi)
    assert X[:, i].mean() == pytest.approx(m_t, abs=4 * s_t / math.sqrt(len(X)))
    assert X[:, i].std() == pytest.approx(s_t, rel=0.06)
    assert X[:, 0 if i else 1].std() == pytest.approx(s.sigma0 * math.sqrt(0.2 * abs(P.START_MEAN[0 if i else 1])),
                                                      rel=0.06)   # a coordinate far inside: untouched
    import cma
    old = cma.CMAEvolutionStrategy(mean.tolist(), s.sigma0, {
        "CMA_stds": np.sqrt(s.cov_factor * np.abs(P.START_MEAN)), "popsize": 20, "verbose": -9,
        "bounds": [P.BOUNDS[:, 0].tolist(), P.BOUNDS[:, 1].tolist()], "seed": 11})
    Y = np.array([x for _ in range(150) for x in old.ask()])
    assert Y[:, i].std() < 0.8 * s_t            # the transformed sampler is measurably different


def test_rejection_sampler_clips_after_100_draws():
    s = ChainSettings(**TINY)
    i = P.NAMES.index("p_SOL")
    mean = (P.BOUNDS[:, 0] + P.BOUNDS[:, 1]) / 2
    mean[i] = P.BOUNDS[i, 1] + 1.0                 # about 100 σ above the bound: never inside
    es = new_strategy(mean, s, 2)
    X, draws, clipped = ask_in_bounds(es)
    assert draws == [MAX_REDRAWS] * s.popsize and all(clipped)
    assert all(x[i] == P.BOUNDS[i, 1] for x in X)
    assert all(((x >= P.BOUNDS[:, 0]) & (x <= P.BOUNDS[:, 1])).all() for x in X)
    ok, d, c = ask_in_bounds(new_strategy(P.START_MEAN, s, 2))
    assert not any(c) and all(1 <= k <= MAX_REDRAWS for k in d)


def test_start_mean_is_injected_told_and_not_counted(tmp_path):
    """Trial 0 of generation 0 of the first target is the start mean: evaluated and told (the
    strategy's new mean is what telling it gives), but in no dataset row or statistic."""
    s = ChainSettings(**{**TINY, "targets": (1.3,), "generations": 1, "chain": "up"})
    assert s.inject_start == 2 and ChainSettings.published("down").inject_start == 3
    assert ChainSettings(**TINY).inject_start == 0
    ds = run_chain(s, tmp_path / "i", workers=1, stream=open(os.devnull, "w"))
    # the same generation by hand
    es = new_strategy(P.START_MEAN, s, _es_seed(s, 0))
    X, _, _ = ask_in_bounds(es)
    X[0] = P.START_MEAN.copy()
    rs = [evaluate(x, 1.3, setup=s.setup, noise_seed=noise_seed(s.seed, 1.3, 0, k)) for k, x in enumerate(X)]
    assert rs[0].walked                            # the start mean walks these 250 steps ...
    assert 0 not in set(ds["index"])               # ... but is not in the dataset
    assert len(ds) == sum(r.walked for r in rs[1:])
    conv = pd.read_csv(tmp_path / "i" / "convergence.csv").iloc[0]
    assert conv.walking == pytest.approx(np.mean([r.walked for r in rs[1:]]))
    assert conv.best_f == min(r.cost for r in rs[1:]) and conv.mean_f == pytest.approx(np.mean([r.cost for r in rs[1:]]))
    assert conv.injected == 1 and conv.steps == sum(r.steps for r in rs)
    with open(tmp_path / "i" / "checkpoint.pkl", "rb") as fh:
        told = pickle.load(fh)["es"]
    es.tell(X, [r.cost for r in rs], check_points=False)
    np.testing.assert_array_equal(told.mean, es.mean)
    assert not np.array_equal(told.mean, _told_without_injection(s, rs))


def _told_without_injection(s, rs):
    es = new_strategy(P.START_MEAN, s, _es_seed(s, 0))
    X, _, _ = ask_in_bounds(es)
    es.tell(X, [r.cost for r in rs], check_points=False)
    return es.mean


# ---- reruns, resumes, damaged folders, one writer -------------------------------------------------

class _StopAt:
    """A progress stream that interrupts the chain (as Ctrl-C would) once ``text`` is printed:
    the checkpoint of that generation is written, the next one is not started."""

    def __init__(self, text):
        self.text, self.lines = text, []

    def write(self, s):
        self.lines.append(s)
        if self.text in s:
            raise KeyboardInterrupt

    def flush(self):
        pass


def _interrupted(out, settings=None):
    """A chain of TINY stopped after generation 1 of its second target (first target finished)."""
    with pytest.raises(KeyboardInterrupt):
        run_chain(settings or ChainSettings(**TINY), out, workers=1, stream=_StopAt("target 1.40 gen   1/"))
    return len(pd.read_csv(out / "convergence.csv"))


# ---- chains several tests start from, each computed once per session (pytest-xdist: once per
# worker that needs it); a test copies the folder (:func:`_copy`) and never changes the original

def _copy(folder, to):
    """A copy of a shared chain folder at ``to`` (which may exist, empty: a test's tmp_path)."""
    shutil.copytree(folder, to, dirs_exist_ok=True)
    return to


@pytest.fixture(scope="session")
def tiny_stopped(tmp_path_factory):
    """A chain of TINY as :func:`_interrupted` leaves it, and its generations logged (4)."""
    out = tmp_path_factory.mktemp("tiny_stopped") / "chain"
    return out, _interrupted(out)


@pytest.fixture(scope="session")
def tiny_whole(tmp_path_factory):
    """A chain of TINY run uninterrupted to its end, and its dataset (the test's own copy each
    time: ``tiny_whole[1]()``)."""
    out = tmp_path_factory.mktemp("tiny_whole") / "chain"
    ds = run_chain(ChainSettings(**TINY), out, workers=1, stream=open(os.devnull, "w"))
    return out, ds.copy


@pytest.fixture(scope="session")
def four_whole(tmp_path_factory):
    """A chain of FOUR run uninterrupted, never flushing a pending file (its folder, and its dataset
    as ``four_whole[1]()``)."""
    import reflexlib.search.pending as pending
    out = tmp_path_factory.mktemp("four_whole") / "chain"
    with pytest.MonkeyPatch.context() as m:
        m.setattr(pending, "PENDING_EVERY", 10 ** 6)
        ds = run_chain(ChainSettings(**FOUR), out, workers=1, stream=open(os.devnull, "w"))
    return out, ds.copy


@pytest.fixture(scope="session")
def four_stopped_flushing(tmp_path_factory):
    """A chain of FOUR flushing after every generation, as :func:`_interrupted` leaves it."""
    import reflexlib.search.pending as pending
    out = tmp_path_factory.mktemp("four_stopped") / "chain"
    with pytest.MonkeyPatch.context() as m:
        m.setattr(pending, "PENDING_EVERY", 1)
        _interrupted(out, ChainSettings(**FOUR))
    return out


def test_finished_chain_run_again_writes_its_files_again(tmp_path):
    """What Snakemake does on a rerun: delete the outputs, run the same command; they come back."""
    args = [sys.executable, "-m", "reflexlib", "chain", "--targets", "1.3", "1.4", "--generations", "2",
            "--popsize", "6", "--mu", "3", "--seed", "4", "--workers", "1", "--steps", "250",
            "--out", str(tmp_path)]
    assert subprocess.run(args, capture_output=True).returncode == 0
    files = {n: (tmp_path / n).read_bytes() for n in ("convergence.csv", "summary.json")}
    for n in files:
        (tmp_path / n).unlink()
    r = subprocess.run(args, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "already complete" in r.stderr
    for n, data in files.items():
        assert (tmp_path / n).read_bytes() == data, n


def test_resumed_chain_says_where_and_ends_like_an_uninterrupted_one(tmp_path, tiny_stopped, tiny_whole):
    assert tiny_stopped[1] == 4
    _copy(tiny_stopped[0], tmp_path / "a")
    log = _StopAt("never")
    resumed = run_chain(ChainSettings(**TINY), tmp_path / "a", workers=1, stream=log)
    assert "resumed at target 1 (1.400 m/s), generation 1" in "".join(log.lines)
    pd.testing.assert_frame_equal(resumed, tiny_whole[1]())


@pytest.mark.parametrize("damage", ["delete", "truncate"])
def test_damaged_part_is_named_before_any_work(tmp_path, damage, tiny_stopped):
    _copy(tiny_stopped[0], tmp_path)
    part = next((tmp_path / "parts").glob("00_*.parquet"))
    if damage == "delete":
        part.unlink()
    else:
        part.write_bytes(part.read_bytes()[:100])
    conv = (tmp_path / "convergence.csv").read_bytes()
    from reflexlib.search import ChainDamaged
    with pytest.raises(ChainDamaged, match=f"{part.name}.*(restore|delete the chain folder)"):
        run_chain(ChainSettings(**TINY), tmp_path, workers=1, stream=open(os.devnull, "w"))
    assert (tmp_path / "convergence.csv").read_bytes() == conv          # no generation ran


@pytest.mark.parametrize("content", [b"", b"\x80\x05truncated", b"not a pickle at all"])
def test_corrupt_checkpoint_names_the_file_and_the_choices(tmp_path, content, tiny_stopped):
    _copy(tiny_stopped[0], tmp_path)
    (tmp_path / "checkpoint.pkl").write_bytes(content)
    from reflexlib.search import ChainDamaged
    with pytest.raises(ChainDamaged, match="checkpoint.pkl cannot be read.*delete the chain folder"):
        run_chain(ChainSettings(**TINY), tmp_path, workers=1, stream=open(os.devnull, "w"))


def test_changed_physics_fingerprint_is_refused(tmp_path, monkeypatch, tiny_stopped):
    """A checkpoint records the bits of two short trials; code that computes others may not resume."""
    import reflexlib.search.chain as S
    _copy(tiny_stopped[0], tmp_path)
    real = S.physics_fingerprint

    def other_physics(setup):
        fp = real(setup)
        fp["noisy"]["distance"] = float.fromhex(fp["noisy"]["distance"]).__add__(1e-12).hex()
        return fp

    monkeypatch.setattr(S, "physics_fingerprint", other_physics)
    with pytest.raises(CheckpointMismatch, match="noisy trial distance.*check out the code that wrote it"
                                                 ".*delete the chain folder"):
        run_chain(ChainSettings(**TINY), tmp_path, workers=1, stream=open(os.devnull, "w"))
    monkeypatch.undo()
    run_chain(ChainSettings(**TINY), tmp_path, workers=1, stream=open(os.devnull, "w"))   # same code: fine


def test_other_blas_kernels_resume_with_a_note(tmp_path, monkeypatch, tiny_stopped):
    """A chain begun on other OpenBLAS kernels resumes (the physics is the same) and says that
    its search's last bits now differ; a checkpoint records the kernels it began with."""
    import reflexlib.search.checkpoint as S
    from reflexlib.environment import blas_core
    _copy(tiny_stopped[0], tmp_path)
    ck = tmp_path / "checkpoint.pkl"
    state = pickle.loads(ck.read_bytes())
    assert state["versions"]["blas core"] == blas_core()
    log = _StopAt("never")
    monkeypatch.setattr(S, "blas_core", lambda: "Prescott")
    run_chain(ChainSettings(**TINY), tmp_path, workers=1, stream=log)
    text = "".join(log.lines)
    assert f"begun with numpy's OpenBLAS on {blas_core()} kernels, this run has Prescott" in text
    assert f"OPENBLAS_CORETYPE={blas_core()}" in text and "resumed at target" in text


@pytest.mark.skipif(not reflexlib._cpu_has("avx2", "fma"), reason="needs an x86-64 CPU with AVX2 and FMA")
def test_reflexlib_pins_the_blas_kernels_before_numpy_loads():
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_CORETYPE", "NPY_DISABLE_CPU_FEATURES")}
    code = ("import reflexlib, numpy, os; from reflexlib.environment import blas_core; "
            "print(blas_core(), os.environ['NPY_DISABLE_CPU_FEATURES'], sep='|')")
    run = lambda e: subprocess.run([sys.executable, "-c", code], env=e, capture_output=True,
                                   text=True, check=True).stdout.strip().split("|")
    assert run(env) == [reflexlib.BLAS_CORE, reflexlib.NUMPY_DISABLED]
    assert run({**env, "OPENBLAS_CORETYPE": "Sandybridge"})[0] == "Sandybridge"     # the user's wins


def test_physics_fingerprint_is_fixed_and_sees_the_setup():
    from reflexlib.physics.fingerprint import physics_fingerprint
    a, b = physics_fingerprint(Setup()), physics_fingerprint(Setup())
    assert a == b and set(a) == {"noise-free", "noisy"}
    assert a["noise-free"] != a["noisy"]
    assert physics_fingerprint(Setup(noise=0.2))["noisy"] != a["noisy"]
    assert physics_fingerprint(Setup.short_body())["noise-free"] != a["noise-free"]


def _hold_lock(out):
    code = ("import sys, time; from pathlib import Path; from reflexlib.search import chain_lock\n"
            f"with chain_lock(Path({str(out)!r})):\n    print('held', flush=True); time.sleep(float(sys.argv[1]))")
    return code


def test_second_writer_is_refused_naming_the_holder(tmp_path):
    from reflexlib.search import ChainLocked
    tmp_path.mkdir(exist_ok=True)
    p = subprocess.Popen([sys.executable, "-c", _hold_lock(tmp_path), "60"], stdout=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "held"
        with pytest.raises(ChainLocked, match=f"pid {p.pid} "):
            run_chain(ChainSettings(**TINY), tmp_path, workers=1, stream=open(os.devnull, "w"))
        assert not (tmp_path / "checkpoint.pkl").exists()
    finally:
        p.kill()
        p.wait()
    # the holder is gone (killed): its lock went with it
    run_chain(ChainSettings(**TINY), tmp_path, workers=1, stream=open(os.devnull, "w"))


def test_second_writer_can_wait(tmp_path):
    p = subprocess.Popen([sys.executable, "-c", _hold_lock(tmp_path), "2"], stdout=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "held"
        log = _StopAt("never")
        run_chain(ChainSettings(**TINY), tmp_path, workers=1, stream=log, wait=True)
        assert f"waiting for pid {p.pid}" in "".join(log.lines)
        assert p.poll() is not None           # it ran after the holder ended
    finally:
        p.kill()
        p.wait()


def test_bad_workers_leave_no_folder(tmp_path):
    with pytest.raises(ValueError, match="workers"):
        run_chain(ChainSettings(**TINY), tmp_path / "c", workers=0)
    assert not (tmp_path / "c").exists()


def test_status_of_a_stopped_and_of_a_finished_chain(tmp_path, tiny_stopped, tiny_whole):
    """`reflexlib status` reads where each chain stands from its files (the study's progress)."""
    from reflexlib.search import chain_status
    runs = tmp_path / "results" / "normal" / "chains"
    _copy(tiny_stopped[0], runs / "seed4_up")
    assert tiny_stopped[1] == 4                           # 3 generations of 1.3, 1 of 1.4
    st = chain_status(runs / "seed4_up")
    assert st["state"] == "running or stopped" and st["trials_done"] == 4 * 6 and st["trials"] == 36
    assert (st["target"], st["generation"]) == (1.4, 1)
    conv = pd.read_csv(runs / "seed4_up" / "convergence.csv")
    first = conv[conv.target == 1.3]
    assert st["per_target"][1.3]["walking_fraction"] == pytest.approx(first.walking.mean())
    assert st["walking_samples"] == round((conv.walking * 6).sum())
    assert st["control_steps"] == conv.steps.sum() and st["trials_per_s"] > 0
    _copy(tiny_whole[0], runs / "seed5_down")             # a finished chain
    assert chain_status(runs / "seed5_down")["state"] == "complete"
    r = subprocess.run([sys.executable, "-m", "reflexlib", "status", str(tmp_path / "results")],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    # no process holds the chain's lock: the command says it is stopped, not running (/proc/locks)
    assert any(l.startswith("normal/chains/seed4_up") and l.split()[1] == "stopped" and "24/36" in l
               for l in lines), r.stdout
    assert any(l.startswith("normal/chains/seed5_down") and l.split()[1] == "done" for l in lines), r.stdout
    assert "1.30 m/s:   3 generations" in r.stdout
    assert subprocess.run([sys.executable, "-m", "reflexlib", "status", str(tmp_path / "none")],
                          capture_output=True, text=True).returncode == 2


def test_each_run_logs_its_machine(tmp_path):
    """The chain's log says where each run computed (the study spans machines): host, CPU, kernels."""
    from reflexlib.environment import blas_core, cpu_model
    log = _StopAt("never")
    run_chain(ChainSettings(**TINY), tmp_path, workers=1, stream=log)
    first = "".join(log.lines).splitlines()[0]
    assert first.startswith("run on ") and cpu_model() in first and f"OpenBLAS {blas_core()} kernels" in first
    assert re.search(r", started \d{4}-\d\d-\d\d \d\d:\d\d UTC$", first)
    # the dataset tables read it back: the run's CPU for each of its generations
    from reflexlib.report.datasets import chain_runs
    conv = pd.read_csv(tmp_path / "convergence.csv")
    runs = chain_runs(f"{ChainSettings(**TINY).trials} trials: {ChainSettings(**TINY)}\n" + "".join(log.lines), conv)
    assert runs == [{"run": 1, "cpu": cpu_model(), "first_row": 0}] and len(conv) > 0


def test_a_target_without_walkers_keeps_the_dataset_numeric(tmp_path):
    """A target at which no trial walked has a part with no rows; it is typed like the others,
    and one written before it was (columns of objects, as 0.8 m/s of normal seed 1 down) is read
    typed, so a dataset with it keeps float parameters and measures. The other parts' bytes are
    those the untyped writer gave (the committed chains' hashes hold)."""
    from reflexlib.search.dataset import DATASET_COLUMNS, DATASET_DTYPES, _frame, read_part, write_parquet
    rows = [[0.5] * len(P.NAMES) + [1.2, 0.5, -10.0, 6.0, 1.2, g, i, 1, "down", "normal"]
            for g in range(2) for i in range(3)]
    write_parquet(_frame(rows), tmp_path / "00_target_1.200.parquet")
    write_parquet(_frame([]), tmp_path / "01_target_1.100.parquet")
    legacy = pd.DataFrame([], columns=DATASET_COLUMNS)
    for c in ("generation", "index", "seed"):
        legacy[c] = legacy[c].astype("int64")
    assert (legacy[P.NAMES[0]].dtype, pd.read_parquet(tmp_path / "01_target_1.100.parquet")[P.NAMES[0]].dtype) \
        == (object, np.float64)
    write_parquet(legacy, tmp_path / "02_target_1.000.parquet")
    ds = pd.concat([read_part(p) for p in sorted(tmp_path.glob("*.parquet"))], ignore_index=True)
    assert len(ds) == 6 and ds.dtypes.to_dict() == pd.DataFrame(rows, columns=DATASET_COLUMNS).astype(DATASET_DTYPES).dtypes.to_dict()
    assert (ds.dtypes == np.float64).sum() == len(P.NAMES) + 5
    # the untyped writer's bytes, for rows
    old = pd.DataFrame(rows, columns=DATASET_COLUMNS)
    for c in ("generation", "index", "seed"):
        old[c] = old[c].astype("int64")
    write_parquet(old, tmp_path / "old.parquet")
    assert (tmp_path / "old.parquet").read_bytes() == (tmp_path / "00_target_1.200.parquet").read_bytes()


def test_status_says_when_a_chain_has_lost_walking(tmp_path):
    """A chain whose last LOST_WALKING generations had no walker is flagged (seed 1 down of the
    normal study at 0.8 m/s); one walker in the last generation clears it."""
    from reflexlib.search import LOST_WALKING, chain_status
    out = tmp_path / "results" / "normal" / "chains" / "seed1_down"
    out.mkdir(parents=True)
    (out / "settings.json").write_text(json.dumps(dict(popsize=4, generations=100, targets=[0.9, 0.8],
                                                       chain="down", seed=1)))
    walking = [0.5] * 100 + [0.25] + [0.0] * (LOST_WALKING + 9)
    log = pd.DataFrame(dict(target=[0.9] * 100 + [0.8] * (LOST_WALKING + 10),
                            generation=list(range(100)) + list(range(LOST_WALKING + 10)),
                            walking=walking, injected=0, steps=100, seconds=1.0))
    log.to_csv(out / "convergence.csv", index=False)
    assert chain_status(out)["without_walker"] == LOST_WALKING + 9

    def status():                       # in this process (tests/cli_in_process.py)
        r = run_reflexlib("status", tmp_path / "results")
        assert r.returncode == 0, r.stderr
        return r.stdout
    assert f"lost walking: no trial walked in the last {LOST_WALKING + 9} generations" in status()
    log.loc[len(log) - 1, "walking"] = 0.25
    log.to_csv(out / "convergence.csv", index=False)
    assert chain_status(out)["without_walker"] == 0 and "lost walking" not in status()


# ---- the unfinished target's samples in files written once (reflexlib.search.pending) --------------

def _quiet():
    return open(os.devnull, "w")


def _chain_files(out):
    return {str(p.relative_to(out)): p.read_bytes() for p in sorted(Path(out).rglob("*"))
            if p.is_file() and p.name != "lock"}



@pytest.fixture
def flush_every(monkeypatch):
    """Set how often a chain flushes its target's samples to a pending file."""
    import reflexlib.search.pending as pending
    return lambda n: monkeypatch.setattr(pending, "PENDING_EVERY", n)


def test_pending_files_keep_every_byte_of_the_parts(tmp_path, flush_every, four_whole):
    """Flushing after every generation or never: the same parts, byte for byte, the same
    convergence log and the same draws; no pending file is left when the chain ends."""
    never_folder, never = four_whole[0], four_whole[1]()        # flushed never
    flush_every(1)
    every = run_chain(ChainSettings(**FOUR), tmp_path / "every", workers=1, stream=_quiet())
    pd.testing.assert_frame_equal(every, never)
    a, b = _chain_files(never_folder), _chain_files(tmp_path / "every")
    parts = [n for n in a if n.startswith("parts/")]
    assert len(parts) == 2 and all(a[n] == b[n] for n in parts)
    assert sorted(a) == sorted(b)                       # no pending/ left, nothing else added
    conv = lambda d: pd.read_csv(d / "convergence.csv").drop(columns="seconds")
    pd.testing.assert_frame_equal(conv(tmp_path / "every"), conv(never_folder))


def test_checkpoint_keeps_only_the_rows_since_the_last_flush(tmp_path, flush_every, four_whole):
    flush_every(2)
    with pytest.raises(KeyboardInterrupt):
        run_chain(ChainSettings(**FOUR), tmp_path / "a", workers=1, stream=_StopAt("target 1.40 gen   3/"))
    state = pickle.loads((tmp_path / "a" / "checkpoint.pkl").read_bytes())
    assert (state["k"], state["gen"]) == (1, 3)
    gens = {int(r[DATASET_COLUMNS.index("generation")]) for r in state["rows"]}
    assert gens <= {2}                                  # generations 0-1 are in their file
    [rec] = state["pending"]
    assert rec["file"].startswith("01_target_1.400_gen_000-00")
    held = pd.read_parquet(tmp_path / "a" / "pending" / rec["file"])
    assert len(held) == rec["rows"] > 0 and set(held.generation) <= {0, 1}
    # resumed with another flush interval: the dataset of an uninterrupted run that never flushed
    flush_every(1)
    resumed = run_chain(ChainSettings(**FOUR), tmp_path / "a", workers=1, stream=_quiet())
    pd.testing.assert_frame_equal(resumed, four_whole[1]())       # uninterrupted, never flushed
    assert not (tmp_path / "a" / "pending").exists()


def test_a_version_4_checkpoint_resumes_with_its_rows(tmp_path, flush_every, four_whole):
    """The format before pending files: every row of the target in the checkpoint."""
    flush_every(10 ** 6)
    _interrupted(tmp_path / "a", ChainSettings(**FOUR))
    ck = tmp_path / "a" / "checkpoint.pkl"
    state = pickle.loads(ck.read_bytes())
    assert state["pending"] == [] and state["rows"]
    del state["pending"]
    ck.write_bytes(pickle.dumps({**state, "version": 4}))
    flush_every(1)
    resumed = run_chain(ChainSettings(**FOUR), tmp_path / "a", workers=1, stream=_quiet())
    pd.testing.assert_frame_equal(resumed, four_whole[1]())       # uninterrupted, never flushed
    assert _chain_files(tmp_path / "a")["parts/01_target_1.400.parquet"] == \
        _chain_files(four_whole[0])["parts/01_target_1.400.parquet"]
    ck.write_bytes(pickle.dumps({**state, "version": 3}))
    with pytest.raises(CheckpointMismatch, match="format 3, this code reads 5"):
        run_chain(ChainSettings(**FOUR), tmp_path / "a", workers=1, stream=_quiet())


def test_a_pending_file_the_checkpoint_does_not_name_is_removed(tmp_path, flush_every, four_stopped_flushing,
                                                                 four_whole):
    """Written after the checkpoint's generation by a killed run (or of a finished target):
    removed and named; the run writes it again."""
    flush_every(1)
    _copy(four_stopped_flushing, tmp_path / "a")
    stray = tmp_path / "a" / "pending" / "01_target_1.400_gen_001-001.parquet"
    stale = tmp_path / "a" / "pending" / "00_target_1.300_gen_000-000.parquet"
    names = {rec["file"] for rec in pickle.loads((tmp_path / "a" / "checkpoint.pkl").read_bytes())["pending"]}
    assert stray.name not in names and stale.name not in names
    stray.write_bytes(b"x")
    stale.write_bytes(b"x")
    log = _StopAt("never")
    resumed = run_chain(ChainSettings(**FOUR), tmp_path / "a", workers=1, stream=log)
    text = "".join(log.lines)
    assert "removed what a stopped run left:" in text and stray.name in text and stale.name in text
    pd.testing.assert_frame_equal(resumed, four_whole[1]())       # uninterrupted


@pytest.mark.parametrize("damage", ["delete", "truncate"])
def test_damaged_pending_file_is_named_before_any_work(tmp_path, flush_every, damage, four_stopped_flushing):
    flush_every(1)
    _copy(four_stopped_flushing, tmp_path)
    [rec] = pickle.loads((tmp_path / "checkpoint.pkl").read_bytes())["pending"]
    p = tmp_path / "pending" / rec["file"]
    p.unlink() if damage == "delete" else p.write_bytes(p.read_bytes()[:50])
    conv = (tmp_path / "convergence.csv").read_bytes()
    from reflexlib.search import ChainDamaged
    with pytest.raises(ChainDamaged, match=f"pending/{rec['file']}.*(restore|delete the chain folder)"):
        run_chain(ChainSettings(**FOUR), tmp_path, workers=1, stream=_quiet())
    assert (tmp_path / "convergence.csv").read_bytes() == conv


def test_write_atomic_that_fails_halfway_leaves_the_old_file_and_no_temporary(tmp_path):
    from reflexlib.io.storage import remove_leftovers, write_atomic
    f = tmp_path / "a.txt"
    f.write_text("old")

    def half(p):
        p.write_text("half")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        write_atomic(f, half)
    assert f.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["a.txt"]
    (tmp_path / "a.txt.tmp123").write_text("left by a kill")
    (tmp_path / "a.tmp.txt").write_text("not a temporary file")
    assert remove_leftovers(tmp_path) == [tmp_path / "a.txt.tmp123"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.tmp.txt", "a.txt"]


def test_counted_and_walking_trials_leave_the_injected_start_out():
    """A chain log's counted trials are λ less the injected start (an old log without the column,
    or a row without a value, counts all λ); its walking trials are the fractions' walkers."""
    from reflexlib.search import counted_trials, walking_trials
    log = pd.DataFrame(dict(walking=[7 / 19, 0.5, 0.25], injected=[1, 0, np.nan]))
    assert counted_trials(log, 20).tolist() == [19, 20, 20]
    assert walking_trials(log, 20).tolist() == pytest.approx([7, 10, 5], abs=1e-12)
    assert counted_trials(log.drop(columns="injected"), 20).tolist() == [20, 20, 20]
