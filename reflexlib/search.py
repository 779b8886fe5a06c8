"""Dataset collection: CMA-ES chains over target speed, resumable and parallel (docs/protocol.md §1).

A *chain* walks a list of target speeds (up: 1.3 → 2.0, down: 1.2 → 0.4 m/s, step 0.1). At each
target it runs G generations of CMA-ES (pycma, λ = 20, μ = 10 with pycma's active negative weights
for the other half, σ0 = 0.1), started from the start mean (docs/controller.md) with covariance diag(0.2·|mean|).

Sampling is the published run's (docs/protocol.md §1 "How the published run sampled"):

* **bounds by rejection** (:func:`ask_in_bounds`): each candidate is redrawn whole from the search
  distribution until all 56 coordinates are inside the bounds table, at most
  :data:`MAX_REDRAWS` = 100 draws, then clipped. The in-bounds vector is what is evaluated, stored
  and told. pycma runs without a bound transform (its default transform shrinks the spread of
  parameters near a bound 2–5×); the vectors are told with ``check_points=False`` so that pycma
  does not rescale the clipped ones (it would clip a foreign vector's Mahalanobis length), i.e.
  every told vector enters the update as it is, as in CyberAgent's ``cmaes`` 0.8.2. Active
  (negative) weights are normalised by n/‖C^-1/2 y‖² in both libraries.
* **the start gait injected** (:func:`injected`): in the first target of a chain, trial 0 of the
  first ``inject_start`` generations (published: 2 up, 3 down) is the start mean itself. It is
  evaluated and told, but not stored in the dataset nor counted in the walking fraction or
  best/mean f of the convergence log. When the target moves on, the mean and
covariance carry over, σ resets to σ0 and the evolution paths are emptied: a fresh
``CMAEvolutionStrategy`` at the old mean whose sampler (C and its eigen-decomposition) is the old
one, so the new search samples from σ0²·C_old (:func:`carry_over`).

Every walking sample of every generation joins the chain's dataset, a Parquet table with the
columns of :data:`DATASET_COLUMNS`:

====================  ======================================================================
``p_SOL`` … ``c_v``   the 56 parameters (float64, :data:`reflexlib.params.NAMES` order)
``speed``             measured mean v_x of the trial (m/s)
``cot``               cost of transport of the trial
``cost``              f, the value CMA-ES minimised
``distance``          x at the end of the trial (m)
``target``            v_tar of the generation (m/s)
``generation``        generation index within the target (0-based)
``index``             index of the sample in its generation (0 … λ−1)
``seed``              the chain's seed
``chain``             "up" or "down" (or "custom")
``condition``         the Setup's name
====================  ======================================================================

Trials of a generation run in worker processes; each trial's noise seed derives from (seed,
target, generation, index), so the dataset does not depend on the number of workers. After every
generation the chain writes a checkpoint (optimizer state with its own random generator, the
current target's samples) atomically; finished targets are Parquet parts, whose hashes the
checkpoint records. A chain killed at any moment resumes from its last checkpoint and ends with the
same dataset; a finished chain run again writes its ``summary.json`` and convergence log again,
identical. The rows are stored once, in the parts (zstd, :func:`write_parquet`);
:func:`read_dataset` reads a chain's or a seed's two chains' dataset from them.
Before any work a resumed chain checks its checkpoint (settings, format, the physics fingerprint
of :mod:`reflexlib.fingerprint`) and every finished part, and one process at a time writes a chain
folder (:func:`chain_lock`).
"""
from __future__ import annotations

import copy
import fcntl
import hashlib
import json
import math
import os
import pickle
import socket
import sys
import time
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path

import cma
import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from . import params as P
from .fingerprint import (blas_core, code_versions, fingerprint_difference, machine_line,
                          physics_fingerprint)
from .parallel import process_pool
from .storage import write_atomic
from .trial import Setup, evaluate

__all__ = ["ChainSettings", "run_chain", "chain_targets", "speed_targets", "carry_over", "sampling_covariance",
           "DATASET_COLUMNS", "DATASET_DTYPES", "read_part", "ChainError", "CheckpointMismatch",
           "ChainDamaged", "ChainLocked", "read_dataset", "new_strategy", "cma_strategy", "ask_in_bounds",
           "injected", "MAX_REDRAWS", "MIN_POPSIZE", "LOST_WALKING", "INJECT_START",
           "chain_lock", "load_checkpoint", "verify_parts", "start_chain", "finish_target", "chain_status",
           "finish_chain", "noise_seed"]

DATASET_COLUMNS = (list(P.NAMES) + ["speed", "cot", "cost", "distance", "target", "generation",
                                    "index", "seed", "chain", "condition"])
#: The dataset's column types: the parameters and measures float64, three integers, two names.
DATASET_DTYPES = {c: "int64" if c in ("generation", "index", "seed")
                  else "str" if c in ("chain", "condition") else "float64" for c in DATASET_COLUMNS}
#: 4: rejection sampling without pycma's bound transform (docs/protocol.md §1, "How the published run sampled"), and the checkpoint
#: records its parts' hashes and the physics fingerprint of the code.
CHECKPOINT_VERSION = 4
#: Generations in a row without a walking trial after which `reflexlib status` says a chain has
#: lost walking (seed 1 down of the normal study: none of 300 at 0.8 m/s; the slowest recovery
#: seen, seed 2 down at 0.9 m/s, had walkers in 1.8% of its first 50 generations' trials).
LOST_WALKING = 50
#: Seconds of a chain's own latest generations its rate (and ETA) is measured over: a study carried
#: across sessions runs on other machines and shares the cores with other work at times, so the
#: rate that predicts the rest is the recent one, not the chain's mean since its start.
RATE_WINDOW = 3600.0
#: Draws per candidate before the bounds are enforced by clipping (docs/protocol.md §1).
MAX_REDRAWS = 100
#: The smallest λ a chain or start search takes: pycma's update needs 3 told candidates once
#: mirrored sampling is off (:func:`cma_strategy`).
MIN_POPSIZE = 3
#: Generations of the first target whose trial 0 is the start mean, per published chain (§1).
INJECT_START = {"up": 2, "down": 3}


def speed_targets(first: float, last: float, step: float) -> tuple:
    """The targets first, first ± step, … last (m/s, rounded to 1e-6); ``step`` must divide the
    span."""
    if not step > 0:
        raise ValueError(f"the step between targets must be > 0 m/s, got {step}")
    n = abs(last - first) / step
    if abs(n - round(n)) > 1e-6:
        raise ValueError(f"step {step:g} does not divide the span [{first:g}, {last:g}]")
    s = step if last >= first else -step
    return tuple(round(first + i * s, 6) for i in range(int(round(n)) + 1))


def chain_targets(direction: str, *, up=(1.3, 2.0), down=(1.2, 0.4), step=0.1) -> tuple:
    """The published target lists: "up" 1.3 … 2.0, "down" 1.2 … 0.4 m/s in steps of 0.1."""
    if direction not in ("up", "down"):
        raise ValueError(f"direction must be 'up' or 'down', got {direction!r}")
    return speed_targets(*(up if direction == "up" else down), step)


@dataclass(frozen=True)
class ChainSettings:
    """Everything a chain's dataset depends on (the number of workers is not among it)."""

    targets: tuple
    generations: int = 300
    popsize: int = 20
    mu: int = 10
    sigma0: float = 0.1
    cov_factor: float = 0.2        # start covariance diag(cov_factor · |mean|)
    seed: int = 1
    chain: str = "custom"
    setup: Setup = field(default_factory=Setup)
    #: generations of the first target whose trial 0 is the start mean; None: INJECT_START of
    #: the chain's direction (0 for a custom chain)
    inject_start: int | None = None

    def __post_init__(self):
        t = tuple(float(x) for x in self.targets)
        if not t or any(not (math.isfinite(x) and x >= 0) for x in t):
            raise ValueError(f"chain targets must be speeds >= 0 m/s, got {self.targets}")
        object.__setattr__(self, "targets", t)
        if self.generations < 1:
            raise ValueError(f"generations must be >= 1, got {self.generations}")
        if self.popsize < MIN_POPSIZE or not (1 <= self.mu <= self.popsize):
            raise ValueError(f"need popsize >= {MIN_POPSIZE} (pycma's update without mirrored "
                             f"sampling) and 1 <= mu <= popsize, got {self.popsize}, {self.mu}")
        if not self.sigma0 > 0 or not self.cov_factor > 0:
            raise ValueError("sigma0 and cov_factor must be > 0")
        if self.inject_start is None:
            object.__setattr__(self, "inject_start", INJECT_START.get(self.chain, 0))
        if not (isinstance(self.inject_start, int) and self.inject_start >= 0):
            raise ValueError(f"inject_start must be a whole number of generations >= 0, got {self.inject_start!r}")

    @classmethod
    def published(cls, direction: str, seed: int = 1, setup: Setup | None = None, **kw):
        return cls(targets=chain_targets(direction), seed=seed, chain=direction,
                   setup=setup or Setup(), **kw)

    def identity(self, *, start_vector: bool = True) -> dict:
        """The settings as plain data, the start mean's values included (``start_vector=False``
        leaves them out: for a start file that is still to be written, the file names it)."""
        d = asdict(self)
        d["targets"] = list(self.targets)
        d["setup"] = self.setup.to_dict()
        if start_vector:
            d["start_mean"] = [float(x) for x in self.setup.start_mean]
        return d

    @property
    def trials(self) -> int:
        return len(self.targets) * self.generations * self.popsize


def new_strategy(mean, settings: ChainSettings, seed: int) -> cma.CMAEvolutionStrategy:
    """A fresh CMA-ES at ``mean`` with σ0, start stds sqrt(cov_factor·|start mean|), λ, μ.

    No bounds are given to pycma (no bound transform): :func:`ask_in_bounds` keeps the candidates
    inside the bounds table. It samples from a RandomState of its own (pycma's ``randn``
    option), seeded with ``seed``: the generator is part of the strategy, travels with it into a
    checkpoint and back, and no global RNG is involved.
    """
    stds = np.sqrt(settings.cov_factor * np.abs(settings.setup.start_mean))
    return cma_strategy(mean, stds, settings.sigma0, settings.popsize, settings.mu, seed)


def cma_strategy(mean, stds, sigma0: float, popsize: int, mu: int, seed: int) -> cma.CMAEvolutionStrategy:
    """pycma at ``mean`` with start stds ``stds``, σ0, λ, μ, no bounds, no stopping rule and its
    own RandomState seeded with ``seed`` (the sampler conventions of :func:`new_strategy`).

    Mirrored sampling is off: :func:`ask_in_bounds` asks one candidate at a time, which pycma's
    mirrors (its default below λ = 6) cannot serve. At λ >= 6 this is pycma's default, so the
    paper's λ = 20 samples the same bits; pycma's update then needs λ >= :data:`MIN_POPSIZE`."""
    opts = {"popsize": popsize, "CMA_mu": mu, "CMA_stds": stds, "seed": np.nan,
            "randn": np.random.RandomState(seed).randn, "CMA_mirrors": 0,
            "verbose": -9, "verb_disp": 0, "verb_log": 0, "maxiter": np.inf, "tolfun": 0,
            "tolfunhist": 0, "tolflatfitness": np.inf, "tolx": 0, "tolstagnation": np.inf}
    return cma.CMAEvolutionStrategy(np.asarray(mean, float).tolist(), sigma0, opts)


def ask_in_bounds(es: cma.CMAEvolutionStrategy, bounds=P.BOUNDS, max_draws: int = MAX_REDRAWS):
    """λ candidates inside ``bounds`` (docs/protocol.md §1): each is redrawn whole from ``es`` until
    every coordinate is inside, at most ``max_draws`` draws, and the last draw is then clipped.

    Returns (X, draws, clipped): X a list of λ arrays, ``draws[i]`` the draws candidate i took,
    ``clipped[i]`` whether none of them was inside and the last one was clipped.
    """
    lo, hi = np.asarray(bounds, float)[:, 0], np.asarray(bounds, float)[:, 1]
    X, draws, clipped = [], [], []
    for _ in range(es.popsize):
        for d in range(1, max_draws + 1):
            x = np.asarray(es.ask(1)[0], float)
            if np.all((x >= lo) & (x <= hi)):
                clipped.append(False)
                break
        else:
            x = np.clip(x, lo, hi)
            clipped.append(True)
        X.append(x)
        draws.append(d)
    return X, draws, clipped


def injected(settings: ChainSettings, k: int, generation: int) -> bool:
    """Is trial 0 of this generation the start mean? (first target, generation < inject_start)."""
    return k == 0 and generation < settings.inject_start


def sampling_covariance(es: cma.CMAEvolutionStrategy) -> np.ndarray:
    """The covariance ES samples from: σ² · S C S, S = sigma_vec."""
    s = np.asarray(es.sigma_vec.scaling, float) * np.ones(es.N)
    return es.sigma**2 * s[:, None] * es.sm.covariance_matrix * s[None, :]


def carry_over(old: cma.CMAEvolutionStrategy, settings: ChainSettings, seed: int):
    """A new search at the old mean and covariance with σ = σ0 and empty evolution paths.

    The mean carries over as it is, like the sampler's C and the coordinate scaling.
    """
    new = new_strategy(old.mean, settings, seed)
    new.mean = np.array(old.mean, copy=True)
    new.sm = copy.deepcopy(old.sm)
    new.sm.randn = new.opts["randn"]          # the new search's own generator, not a copy of the old
    new.sigma_vec = copy.deepcopy(old.sigma_vec)
    return new


def noise_seed(seed: int, target: float, generation: int, index: int) -> np.random.SeedSequence:
    """The optimisation-noise seed of trial ``index`` of ``generation`` at ``target`` in a chain
    of seed ``seed`` (docs/objective.md's noise; the benchmarks replay a chain's next trials with it)."""
    return np.random.SeedSequence([int(seed), int(round(target * 1000)), int(generation), int(index)])


def _trial(args):
    x, target, setup, seedseq = args
    r = evaluate(x, target, setup=setup, noise_seed=seedseq)
    return r.walked, r.speed, r.cot, r.cost, r.distance, r.steps


def _generation_log(target, gen, res, counted, es, draws, clipped, seconds) -> dict:
    """One convergence row: best/mean f and walking fraction over the counted trials (the
    injected start mean is not counted), σ, the control steps all trials simulated, the
    candidates' extra draws and clips, wall seconds."""
    f = [res[i][3] for i in counted]
    return dict(target=target, generation=gen, best_f=float(np.min(f)), mean_f=float(np.mean(f)),
                walking=float(np.mean([res[i][0] for i in counted])), sigma=float(es.sigma),
                steps=int(sum(r[5] for r in res)), injected=len(res) - len(counted),
                redraws=int(sum(draws) - len(draws)), clipped=int(sum(clipped)),
                seconds=seconds)


def chain_status(out) -> dict:
    """Where a chain folder stands, from its files alone (no lock taken, nothing written):
    ``state`` ("not started", "running or stopped", "complete"), trials done of the total,
    walking samples of the counted trials (the injected start mean is not counted), the walking
    fraction per target (counted trials, as the published logs),
    simulated control steps and chain wall seconds (sums of ``convergence.csv``), trials per
    second of chain time over its latest generations (:data:`RATE_WINDOW` s of them, at least
    one; ``rate_window_s`` the seconds they took), the chain's ETA at that rate, and
    ``without_walker``: how many of its
    last generations had no walking trial (a chain that has lost walking, see
    :data:`LOST_WALKING`, gains no sample again: nothing in the protocol brings it back)."""
    out = Path(out)
    settings = json.loads((out / "settings.json").read_text()) if (out / "settings.json").exists() else None
    conv = pd.read_csv(out / "convergence.csv") if (out / "convergence.csv").exists() else pd.DataFrame()
    if settings is None:
        return dict(folder=str(out), state="not started")
    lam, G = settings["popsize"], settings["generations"]
    total = lam * G * len(settings["targets"])
    done = lam * len(conv)
    counted = (lam - conv["injected"]) if "injected" in conv else lam
    walking = (conv["walking"] * counted).round() if len(conv) else pd.Series(dtype=float)
    per_target = {}
    for t, g in conv.assign(w=walking, n=counted).groupby("target", sort=False) if len(conv) else []:
        per_target[float(t)] = dict(generations=len(g), walking_fraction=float(g.w.sum() / g.n.sum()),
                                    first_walker=(int(g.generation[g.w > 0].iloc[0]) + 1   # 1-based
                                                  if (g.w > 0).any() else None))
    seconds = float(conv["seconds"].sum()) if len(conv) else 0.0
    latest = np.cumsum(conv["seconds"].to_numpy()[::-1]) if len(conv) else np.zeros(0)
    recent = max(1, int(np.searchsorted(latest, RATE_WINDOW, side="right"))) if len(conv) else 0
    window = float(latest[recent - 1]) if recent else 0.0
    rate = lam * recent / window if window > 0 else float("nan")
    walked = np.flatnonzero(walking.to_numpy() > 0) if len(conv) else np.zeros(0, int)
    without = len(conv) - 1 - int(walked[-1]) if len(walked) else len(conv)
    complete = (out / "summary.json").exists() and done == total
    return dict(folder=str(out), state="complete" if complete else "running or stopped",
                chain=settings["chain"], seed=settings["seed"], trials_done=done, trials=total,
                target=float(conv["target"].iloc[-1]) if len(conv) else settings["targets"][0],
                generation=int(conv["generation"].iloc[-1]) + 1 if len(conv) else 0,
                generations_done=len(conv),
                trials_counted=int(counted.sum()) if isinstance(counted, pd.Series) else done,
                walking_samples=int(walking.sum()) if len(conv) else 0, per_target=per_target,
                control_steps=int(conv["steps"].sum()) if "steps" in conv else None,
                seconds=seconds, trials_per_s=rate, rate_window_s=window, without_walker=without,
                eta_s=(total - done) / rate if rate == rate and rate > 0 else float("nan"))


def _part_path(out: Path, k: int, target: float) -> Path:
    return out / "parts" / f"{k:02d}_target_{target:.3f}.parquet"


def _frame(rows: list) -> pd.DataFrame:
    """A part's rows as a table of :data:`DATASET_DTYPES`, also when there are none (a target
    at which no trial walked)."""
    return pd.DataFrame(rows, columns=DATASET_COLUMNS).astype(DATASET_DTYPES)


def read_part(path) -> pd.DataFrame:
    """A dataset part, typed as :data:`DATASET_DTYPES`. A part with no rows written before
    :func:`_frame` typed empty tables has columns of objects, and a dataset concatenated with it
    would have only columns of objects; the rows and their bits are those stored. (Columns it
    does not know keep their type.)"""
    df = pd.read_parquet(path)
    return df.astype({c: t for c, t in DATASET_DTYPES.items() if c in df.columns})


def write_parquet(df: pd.DataFrame, path) -> None:
    """A dataset table as Parquet, losslessly and small: zstd, with the float columns in byte
    streams (``BYTE_STREAM_SPLIT``: the sign/exponent bytes of the 56 parameters compress, their
    mantissas do not), about 0.75 of plain zstd; the read-back frame equals ``df``."""
    floats = [c for c in df.columns if df[c].dtype == np.float64]
    table = pa.Table.from_pandas(df, preserve_index=False)
    pq.write_table(table, path, compression="zstd",
                   use_dictionary=[c for c in df.columns if c not in floats],
                   use_byte_stream_split=floats)


def read_dataset(*chains) -> pd.DataFrame:
    """A dataset: the finished parts of one or more chain folders, concatenated in target order
    (docs/protocol.md §1: a dataset is both chains of one seed). Each folder must be a finished chain
    (its ``summary.json`` lists the parts, with their hashes checked when the chain finished)."""
    frames = []
    for out in map(Path, chains):
        summary = out / "summary.json"
        if not summary.exists():
            raise ChainError(f"{out} is not a finished chain (no summary.json): run the chain first")
        for name in json.loads(summary.read_text())["parts"]:
            frames.append(read_part(out / "parts" / name))
    if not frames:
        raise ValueError("read_dataset needs at least one chain folder")
    return pd.concat(frames, ignore_index=True)


class _Progress:
    """A line per generation: target, generation, best and mean f, walking fraction, trials/s, ETA."""

    def __init__(self, total: int, done: int, stream, every: int = 1):
        self.total, self.done0, self.t0 = total, done, time.time()
        self.stream, self.every = stream, every

    def line(self, done, target, gen, G, f, walked):
        rate = (done - self.done0) / max(time.time() - self.t0, 1e-9)
        eta = (self.total - done) / rate if rate > 0 else float("inf")
        if gen % self.every == 0 or gen == G - 1:
            print(f"target {target:.2f} gen {gen + 1:3d}/{G} best f {np.min(f):9.1f} "
                  f"mean f {np.mean(f):9.1f} walking {np.mean(walked):4.0%} "
                  f"{rate:5.1f} trials/s ETA {eta / 60:6.1f} min ({done}/{self.total})",
                  file=self.stream, flush=True)


def _stream(stream):
    """``stream``, or the current ``sys.stderr`` for ``None`` (read at the call, not at import)."""
    return sys.stderr if stream is None else stream


def run_chain(settings: ChainSettings, out, *, workers: int | None = None,
              progress_every: int = 1, stream=None, wait: bool = False) -> pd.DataFrame:
    """Run (or resume, or finish again) one chain into directory ``out``; returns its dataset.

    ``out`` receives ``checkpoint.pkl`` (every generation), ``parts/*.parquet`` (finished
    targets), ``convergence.csv`` (per generation: best and mean f and walking fraction of the
    counted trials, σ, ``steps`` = control steps simulated by all its trials, ``injected``,
    ``redraws``, ``clipped`` and wall seconds) and, at the end, ``summary.json``. Run again on
    a finished chain, it writes ``convergence.csv`` and ``summary.json`` again from the
    checkpoint and the parts (identical files, nothing computed). One process writes a chain at a
    time (:func:`chain_lock`; with ``wait`` a second one waits instead of being refused). Before
    any work an existing checkpoint is checked (:func:`load_checkpoint`, :func:`verify_parts`):
    other settings or other physics raise :class:`CheckpointMismatch`, a damaged checkpoint or
    part :class:`ChainDamaged`. Progress and notes go to ``stream`` (``None``: the
    ``sys.stderr`` of the moment of the call, so a redirected one is honoured).
    """
    out, stream = Path(out), _stream(stream)
    workers = (os.cpu_count() or 1) if workers is None else workers
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
    workers = int(workers)
    ident = settings.identity()
    fingerprint = physics_fingerprint(settings.setup)       # once per call, before any file
    (out / "parts").mkdir(parents=True, exist_ok=True)
    with chain_lock(out, wait=wait, stream=stream):
        # each run's machine and start, in the log (reflexlib.datasets.chain_runs reads them)
        print(f"run {machine_line()}, started {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}",
              file=stream, flush=True)
        state = start_chain(out, settings, fingerprint, stream=stream)
        # atomic: the workflow reads it while planning (chain_recorded_settings)
        write_atomic(out / "settings.json", lambda p: p.write_text(json.dumps(ident, indent=1)))
        _run_generations(settings, out, state, workers, progress_every, stream)
        return finish_chain(out, settings, state)


def start_chain(out: Path, settings: ChainSettings, fingerprint: dict, *, stream=None) -> dict:
    """The state a run of the chain starts from: its checked checkpoint (:func:`load_checkpoint`,
    :func:`verify_parts`) with a line saying where it resumes, or a new search."""
    ck, ident, stream = out / "checkpoint.pkl", settings.identity(), _stream(stream)
    if not ck.exists():
        es = new_strategy(settings.setup.start_mean, settings, _es_seed(settings, 0))
        return dict(version=CHECKPOINT_VERSION, settings=ident, k=0, gen=0, es=es,
                    rows=[], convergence=[], complete=False, elapsed=0.0, parts={},
                    fingerprint=fingerprint, versions=code_versions())
    state = load_checkpoint(ck, ident, fingerprint, stream=stream)
    verify_parts(out, settings, state)
    if state["complete"]:
        print(f"chain already complete: writing its dataset again from {out / 'parts'}",
              file=stream, flush=True)
    else:
        print(f"resumed at target {state['k']} ({settings.targets[state['k']]:.3f} m/s), "
              f"generation {state['gen']}", file=stream, flush=True)
    return state


def _run_generations(settings: ChainSettings, out: Path, state: dict, workers: int,
                     progress_every: int, stream) -> None:
    """The generations still to run, each followed by a checkpoint; nothing for a complete chain."""
    ck = out / "checkpoint.pkl"
    G, lam = settings.generations, settings.popsize
    done = (state["k"] * G + state["gen"]) * lam
    prog = _Progress(settings.trials, done, stream, progress_every)
    pool = None
    if workers > 1 and not state["complete"]:
        pool = process_pool(workers)
    try:
        while not state["complete"]:
            k, target, es = state["k"], settings.targets[state["k"]], state["es"]
            while state["gen"] < G:
                t0 = time.time()
                gen = state["gen"]
                X, draws, clipped = ask_in_bounds(es)
                counted = list(range(lam))
                if injected(settings, k, gen):
                    X[0] = np.array(settings.setup.start_mean, float)
                    counted = counted[1:]
                jobs = [(x, target, settings.setup, noise_seed(settings.seed, target, gen, i))
                        for i, x in enumerate(X)]
                res = list(pool.map(_trial, jobs, chunksize=max(1, lam // (4 * workers)))) if pool \
                    else [_trial(j) for j in jobs]
                f = [r[3] for r in res]
                es.tell(X, f, check_points=False)       # told as they are (module docstring)
                for i in counted:
                    r = res[i]
                    if r[0]:
                        state["rows"].append(list(map(float, X[i])) + [r[1], r[2], r[3], r[4], target, gen, i,
                                                                        settings.seed, settings.chain,
                                                                        settings.setup.name])
                state["convergence"].append(_generation_log(target, gen, res, counted, es, draws,
                                                            clipped, time.time() - t0))
                state["gen"] = gen + 1
                state["elapsed"] += time.time() - t0
                done += lam
                _checkpoint(out, ck, state)
                prog.line(done, target, gen, G, [f[i] for i in counted], [res[i][0] for i in counted])
            # the target is finished: its part first, then a checkpoint pointing past it
            finish_target(out, settings, state)
            _checkpoint(out, ck, state)
    finally:
        if pool is not None:
            pool.shutdown(cancel_futures=True)


class ChainError(RuntimeError):
    """A chain folder that cannot be used as it is; the message names the file and what to do."""


class CheckpointMismatch(ChainError):
    """A checkpoint written with other settings or by code with other physics than this run's."""


class ChainDamaged(ChainError):
    """A checkpoint or a finished part that cannot be read or is not what was written."""


class ChainLocked(ChainError):
    """Another process is writing the chain folder."""


_START_OVER = "delete the chain folder {out} to start the chain over"


def load_checkpoint(ck: Path, ident: dict, fingerprint: dict, *, stream=None) -> dict:
    """The state in checkpoint ``ck``, checked against this run's settings and physics.

    A file that does not unpickle into a checkpoint raises :class:`ChainDamaged`; another format
    version, other settings, or (for an unfinished chain) another physics fingerprint
    (:func:`reflexlib.fingerprint.physics_fingerprint`) raise :class:`CheckpointMismatch`. A
    finished chain whose fingerprint differs is only noted on ``stream``: its dataset is complete
    and computed by one code, and finishing it computes nothing.
    """
    start_over, stream = _START_OVER.format(out=ck.parent), _stream(stream)
    try:
        with open(ck, "rb") as fh:
            state = pickle.load(fh)
        if not isinstance(state, dict):
            raise TypeError(f"holds a {type(state).__name__}, not a checkpoint")
    except Exception as e:     # noqa: BLE001  (truncated, corrupt or not a pickle at all)
        raise ChainDamaged(f"{ck} cannot be read ({type(e).__name__}: {e}); it may have been "
                           f"truncated or overwritten. Restore it from a copy, or {start_over}") from None
    if state.get("version") != CHECKPOINT_VERSION:
        raise CheckpointMismatch(
            f"{ck} has checkpoint format {state.get('version')!r}, this code reads "
            f"{CHECKPOINT_VERSION}: resume it with the code that wrote it, or {start_over}")
    if state["settings"] != ident:
        old = state["settings"]
        diff = sorted(k for k in set(old) | set(ident) if old.get(k) != ident.get(k))
        raise CheckpointMismatch(
            f"{ck} was written with other settings (differing: {', '.join(diff)}); "
            f"use another output directory, or {start_over}")
    diff = fingerprint_difference(state["fingerprint"], fingerprint)
    if diff:
        then, now = state.get("versions", {}), code_versions()
        moved = [f"{k} {then.get(k)} -> {now.get(k)}" for k in now if then.get(k) != now.get(k)]
        what = (f"{ck}: this code computes other physics than the code that wrote the chain "
                f"({'; '.join(diff)}; versions: {', '.join(moved) or 'the same'})")
        if not state["complete"]:
            raise CheckpointMismatch(
                f"{what}. A chain must not mix two physics: check out the code that wrote it "
                f"(commit {then.get('commit')}, with the same packages), or {start_over}")
        print(f"note: {what}; the chain is complete, so its dataset is written again as it was",
              file=stream, flush=True)
    then, now = state.get("versions", {}).get("blas core"), blas_core()
    if then and then != now and not state["complete"]:
        # not refused: the physics is the same (fingerprinted); only the search's numerics move
        print(f"note: {ck} was begun with numpy's OpenBLAS on {then} kernels, this run has "
              f"{now}: pycma's linear algebra differs in its last bits, so the rest of the chain "
              f"is a valid search but not the bits of an uninterrupted run. Set "
              f"OPENBLAS_CORETYPE={then} before Python starts to keep them (reflexlib.BLAS_CORE)",
              file=stream, flush=True)
    return state


def verify_parts(out: Path, settings: ChainSettings, state: dict) -> None:
    """Check every finished target's part against the size and hash the checkpoint recorded.

    Raises :class:`ChainDamaged` naming each missing or changed part: the checkpoint keeps only the
    current target's samples, so a lost part can be restored from a copy but not recomputed.
    """
    finished = len(settings.targets) if state["complete"] else state["k"]
    bad = []
    for k in range(finished):
        p = _part_path(out, k, settings.targets[k])
        rec = state["parts"].get(k)
        if not p.exists():
            bad.append(f"{p.name} is missing")
        elif rec is None or _file_digest(p) != rec["sha256"]:
            bad.append(f"{p.name} is not the file that was written (size {p.stat().st_size} bytes, "
                       f"written {rec['bytes'] if rec else '?'})")
    if bad:
        raise ChainDamaged(
            f"{out}: {len(bad)} finished part(s) damaged: {'; '.join(bad)}. The checkpoint keeps only "
            f"the current target's samples, so they cannot be computed again from it: restore the "
            f"part(s) from a copy, or {_START_OVER.format(out=out)}")


def finish_target(out: Path, settings: ChainSettings, state: dict) -> None:
    """Write the finished target's part, record its hash, move the state to the next target."""
    k = state["k"]
    part = _part_path(out, k, settings.targets[k])
    write_atomic(part, lambda p: write_parquet(_frame(state["rows"]), p))
    state["parts"][k] = {"sha256": _file_digest(part), "bytes": part.stat().st_size}
    if k + 1 < len(settings.targets):
        state.update(k=k + 1, gen=0, rows=[],
                     es=carry_over(state["es"], settings, _es_seed(settings, k + 1)))
    else:
        state.update(complete=True, rows=[])


def finish_chain(out: Path, settings: ChainSettings, state: dict) -> pd.DataFrame:
    """The products of a complete chain, written (again) from its state and parts:
    ``convergence.csv`` and ``summary.json`` (its parts with their hashes, trials, walking
    samples, speed span, simulated control steps, wall seconds, the physics fingerprint and code
    versions). The rows stay in the parts, stored once; :func:`read_dataset` reads them."""
    _write_convergence(out, state)
    parts = [_part_path(out, k, t) for k, t in enumerate(settings.targets)]
    ds = pd.concat([read_part(p) for p in parts], ignore_index=True)
    conv = pd.DataFrame(state["convergence"])
    summary = dict(
        chain=settings.chain, seed=settings.seed, condition=settings.setup.name,
        targets=list(settings.targets), trials=settings.trials, walking_samples=len(ds),
        walking_fraction=len(ds) / settings.trials,
        speed_min=float(ds.speed.min()) if len(ds) else None,
        speed_max=float(ds.speed.max()) if len(ds) else None,
        control_steps=int(conv["steps"].sum()) if "steps" in conv else None,
        wall_seconds=float(state["elapsed"]),
        parts={p.name: state["parts"][k]["sha256"] for k, p in enumerate(parts)},
        fingerprint=state.get("fingerprint"), versions=state.get("versions"))
    write_atomic(out / "summary.json",
                  lambda p: p.write_text(json.dumps(summary, indent=1, sort_keys=True) + "\n"))
    return ds


@contextmanager
def chain_lock(out: Path, *, wait: bool = False, stream=None):
    """One writer per chain folder: an exclusive ``fcntl`` lock on ``out/lock``.

    The lock file names its holder (pid, host, start time). A second writer is refused with
    :class:`ChainLocked` naming the holder, or with ``wait`` waits for it. The lock goes with the
    process (a killed writer holds nothing), and POSIX locks also hold between hosts on NFS.
    """
    path, stream = Path(out) / "lock", _stream(stream)
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.lockf(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = path.read_text().strip() or "another process"
            if not wait:
                raise ChainLocked(
                    f"{out} is being written by {holder}; one writer per chain: wait for it to end "
                    f"(or end it), then run again") from None
            print(f"waiting for {holder} to finish writing {out}", file=stream, flush=True)
            fcntl.lockf(fd, fcntl.LOCK_EX)
        os.ftruncate(fd, 0)
        os.write(fd, f"pid {os.getpid()} on {socket.gethostname()} since "
                     f"{time.strftime('%Y-%m-%d %H:%M:%S')}\n".encode())
        yield
    finally:
        os.close(fd)                # releases the lock


def _es_seed(settings: ChainSettings, k: int) -> int:
    """The sampling seed of the search at target k of a chain."""
    return int(np.random.SeedSequence([settings.seed, 7919, k]).generate_state(1)[0] % (2**31 - 1)) + 1


def _checkpoint(out: Path, ck: Path, state: dict) -> None:
    write_atomic(ck, lambda p: p.write_bytes(pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL)))
    _write_convergence(out, state)


def _write_convergence(out: Path, state: dict) -> None:
    conv = pd.DataFrame(state["convergence"])
    write_atomic(out / "convergence.csv", lambda p: conv.to_csv(p, index=False))


def _file_digest(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()
