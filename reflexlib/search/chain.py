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
``p_SOL`` … ``c_v``   the 56 parameters (float64, :data:`reflexlib.physics.params.NAMES` order)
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
current target's latest samples) atomically; the target's earlier samples are in pending files
written once (:mod:`reflexlib.search.pending`), finished targets are Parquet parts, and the
checkpoint records the hashes of both. A chain killed at any moment resumes from its last checkpoint and ends with the
same dataset; a finished chain run again writes its ``summary.json`` and convergence log again,
identical. The rows are stored once, in the parts (zstd, :func:`write_parquet`);
:func:`read_dataset` reads a chain's or a seed's two chains' dataset from them.
Before any work a resumed chain checks its checkpoint (settings, format, the physics fingerprint
of :mod:`reflexlib.physics.fingerprint`) and every finished part, and one process at a time writes a chain
folder (:func:`chain_lock`).
"""
from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np
import pandas as pd

from ..environment import code_versions, machine_line
from ..io.parallel import process_pool
from ..io.storage import remove_leftovers, write_atomic
from ..physics.fingerprint import physics_fingerprint
from ..physics.trial import evaluate
from .checkpoint import (CHECKPOINT_VERSION, _checkpoint, _file_digest, _stream, _write_convergence,
                         chain_lock, load_checkpoint, verify_parts)
from .dataset import _part_path, read_part, write_parquet
from .pending import drop_pending, due, flush_pending, pending_frame
from .sampler import _es_seed, ask_in_bounds, carry_over, injected, new_strategy, noise_seed
from .settings import ChainSettings

__all__ = ["run_chain", "start_chain", "finish_target", "finish_chain"]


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
        # each run's machine and start, in the log (reflexlib.search.status.chain_runs reads them)
        print(f"run {machine_line()}, started {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}",
              file=stream, flush=True)
        state = start_chain(out, settings, fingerprint, stream=stream)
        # atomic: the workflow reads it while planning (chain_recorded_settings)
        write_atomic(out / "settings.json", lambda p: p.write_text(json.dumps(ident, indent=1)))
        _run_generations(settings, out, state, workers, progress_every, stream)
        return finish_chain(out, settings, state)


def start_chain(out: Path, settings: ChainSettings, fingerprint: dict, *, stream=None) -> dict:
    """The state a run of the chain starts from: its checked checkpoint (:func:`load_checkpoint`,
    :func:`verify_parts`) with a line saying where it resumes, or a new search; what a stopped
    run left beside it is removed (:func:`_remove_leftovers`)."""
    ck, ident, stream = out / "checkpoint.pkl", settings.identity(), _stream(stream)
    if not ck.exists():
        es = new_strategy(settings.setup.start_mean, settings, _es_seed(settings, 0))
        state = dict(version=CHECKPOINT_VERSION, settings=ident, k=0, gen=0, es=es,
                     rows=[], pending=[], convergence=[], complete=False, elapsed=0.0, parts={},
                     fingerprint=fingerprint, versions=code_versions())
    else:
        state = load_checkpoint(ck, ident, fingerprint, stream=stream)
        verify_parts(out, settings, state)
        if state["complete"]:
            print(f"chain already complete: writing its dataset again from {out / 'parts'}",
                  file=stream, flush=True)
        else:
            print(f"resumed at target {state['k']} ({settings.targets[state['k']]:.3f} m/s), "
                  f"generation {state['gen']}", file=stream, flush=True)
    _remove_leftovers(out, state, stream)
    return state


def _remove_leftovers(out: Path, state: dict, stream) -> None:
    """What a killed run left that its checkpoint does not know: :func:`write_atomic`'s temporary
    files, and pending files written after the checkpoint's generation (the resumed run writes
    them again) or of a finished target. Called under the chain's lock, by its one writer."""
    gone = remove_leftovers(out, out / "parts", out / "pending")
    gone += drop_pending(out, keep=[rec["file"] for rec in state["pending"]])
    if gone:
        print(f"removed what a stopped run left: {', '.join(str(p.relative_to(out)) for p in gone)}",
              file=stream, flush=True)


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
                if due(state["gen"], G):
                    flush_pending(out, state, _file_digest)
                _checkpoint(out, ck, state)
                prog.line(done, target, gen, G, [f[i] for i in counted], [res[i][0] for i in counted])
            # the target is finished: its part first, then a checkpoint pointing past it, then
            # the pending files, which that checkpoint no longer names
            finish_target(out, settings, state)
            _checkpoint(out, ck, state)
            drop_pending(out)
    finally:
        if pool is not None:
            pool.shutdown(cancel_futures=True)


def finish_target(out: Path, settings: ChainSettings, state: dict) -> None:
    """Write the finished target's part from its pending files and the checkpoint's rows, record
    its hash, move the state to the next target. The pending files stay until a checkpoint
    that no longer names them is written."""
    k = state["k"]
    part = _part_path(out, k, settings.targets[k])
    samples = pending_frame(out, state)
    write_atomic(part, lambda p: write_parquet(samples, p))
    state["parts"][k] = {"sha256": _file_digest(part), "bytes": part.stat().st_size}
    if k + 1 < len(settings.targets):
        state.update(k=k + 1, gen=0, rows=[], pending=[],
                     es=carry_over(state["es"], settings, _es_seed(settings, k + 1)))
    else:
        state.update(complete=True, rows=[], pending=[])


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
