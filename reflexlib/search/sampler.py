"""The chains' sampler: pycma without a bound transform, bounds by whole-vector rejection, the
start gait injected, the carry-over between targets (docs/protocol.md §1 "How the published run
sampled"; :mod:`reflexlib.search.chain` has the whole story). The start search
(:mod:`reflexlib.search.start`) samples the same way.
"""
from __future__ import annotations

import copy
from typing import TYPE_CHECKING

import numpy as np

from ..physics import params as P
from .settings import MIN_POPSIZE, ChainSettings

if TYPE_CHECKING:
    # pycma is imported where a strategy is made (cma_strategy), not here: it imports
    # matplotlib.pyplot, and every process that plans the workflow imports this module (a
    # Snakemake dry run, each cluster job, each notebook's kernel) and never makes a strategy. A
    # checkpoint's strategy imports pycma by itself when it is unpickled.
    import cma

__all__ = ["new_strategy", "cma_strategy", "ask_in_bounds", "injected", "sampling_covariance", "carry_over",
           "noise_seed", "MAX_REDRAWS", "MIN_POPSIZE"]

#: Draws per candidate before the bounds are enforced by clipping (docs/protocol.md §1).
MAX_REDRAWS = 100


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
    import cma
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


def _es_seed(settings: ChainSettings, k: int) -> int:
    """The sampling seed of the search at target k of a chain."""
    return int(np.random.SeedSequence([settings.seed, 7919, k]).generate_state(1)[0] % (2**31 - 1)) + 1
