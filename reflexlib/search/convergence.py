"""A chain's convergence log (``convergence.csv``, written by :func:`reflexlib.search.run_chain`):
one row per generation with its target, best and mean f, the walking fraction of its counted
trials, σ, the control steps simulated, ``injected``, ``redraws``, ``clipped`` and wall seconds.

The counted trials of a generation are λ less the start mean injected as its trial 0 in a chain's
first target (docs/protocol.md §1: that sample is not stored, and the log's walking fraction
leaves it out); logs written before ``injected`` was recorded count all λ.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

__all__ = ["counted_trials", "walking_trials"]


def counted_trials(log: pd.DataFrame, popsize: int) -> np.ndarray:
    """The counted trials of each logged generation of ``log`` (λ = ``popsize``)."""
    injected = log["injected"].fillna(0).to_numpy(float) if "injected" in log else np.zeros(len(log))
    return popsize - injected


def walking_trials(log: pd.DataFrame, popsize: int) -> np.ndarray:
    """The walking trials of each logged generation: its walking fraction times its counted
    trials (:func:`counted_trials`); whole numbers up to the rounding of the logged fraction
    (round them to count)."""
    return log["walking"].to_numpy(float) * counted_trials(log, popsize)
