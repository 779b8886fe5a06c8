"""Dataset collection: resumable, parallel CMA-ES speed chains, and the start search.

Modules by concern: :mod:`~reflexlib.search.sampler` (pycma, bounds by rejection, the carry-over),
:mod:`~reflexlib.search.settings` (:class:`ChainSettings`), :mod:`~reflexlib.search.chain` (the
chain loop, :func:`run_chain`), :mod:`~reflexlib.search.checkpoint` (checkpoints and the lock),
:mod:`~reflexlib.search.dataset` (the Parquet parts and :func:`read_dataset`),
:mod:`~reflexlib.search.convergence` (a chain's log: its counted and walking trials),
:mod:`~reflexlib.search.pending` (the unfinished target's samples, in files written once),
:mod:`~reflexlib.search.status` (a chain's state from its files), :mod:`~reflexlib.search.progress`
(the study's progress, ``reflexlib status``), :mod:`~reflexlib.search.start` (a start gait for a
condition the paper did not run). The names below are the package's API (``reflexlib.search.run_chain``).
"""
from .chain import finish_chain, finish_target, run_chain, start_chain
from .checkpoint import CHECKPOINT_VERSION, chain_lock, load_checkpoint, verify_parts
from .convergence import counted_trials, walking_trials
from .dataset import DATASET_COLUMNS, DATASET_DTYPES, read_dataset, read_part, write_parquet
from .errors import ChainDamaged, ChainError, ChainLocked, CheckpointMismatch
from .sampler import (MAX_REDRAWS, MIN_POPSIZE, ask_in_bounds, carry_over, cma_strategy, injected,
                      new_strategy, noise_seed, sampling_covariance)
from .settings import INJECT_START, ChainSettings, chain_targets, speed_targets
from .status import LOST_WALKING, RATE_WINDOW, chain_runs, chain_status

__all__ = ["ChainSettings", "run_chain", "chain_targets", "speed_targets", "carry_over", "sampling_covariance",
           "DATASET_COLUMNS", "DATASET_DTYPES", "read_part", "ChainError", "CheckpointMismatch",
           "ChainDamaged", "ChainLocked", "read_dataset", "new_strategy", "cma_strategy", "ask_in_bounds",
           "injected", "MAX_REDRAWS", "MIN_POPSIZE", "LOST_WALKING", "INJECT_START",
           "chain_lock", "load_checkpoint", "verify_parts", "start_chain", "finish_target", "chain_status",
           "finish_chain", "noise_seed", "write_parquet", "RATE_WINDOW", "CHECKPOINT_VERSION", "chain_runs",
           "counted_trials", "walking_trials"]
