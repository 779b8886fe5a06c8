"""A start gait for a condition the paper did not run (beyond the paper; docs/protocol.md §1, §3).

Every chain starts its search from a start mean that walks, and every generated gait walks the
same vector as its reference gait until x = 5 m (docs/controller.md "Start mean and reference gait of
the robustness conditions", docs/protocol.md §3). The paper gives three: the normal body's, the short
body's and the doubled delays'. On any other body or delay none walks (on a body scaled by 0.9
the normal start falls within a second), and a chain started there finds next to no walking
sample. :func:`find_start` finds one:

1. **The nearest known start** (:func:`nearest_start`): the three published starts and their
   linear interpolation at the condition's body scale and delay factor (normal at scale 1,
   delays x1; short body at 0.8; doubled delays at x2), clipped to the bounds, each walked once
   without noise at the target; the one that walks farthest (then: lowest cost f) is the
   search's mean. If it passes the check (4.) it is the start.
2. **CMA-ES** (pycma with :mod:`reflexlib.search`'s sampler: bounds by whole-vector rejection,
   :func:`~reflexlib.search.ask_in_bounds`; its own seeded RandomState; told with
   ``check_points=False``; start stds sqrt(cov_factor·|mean|), σ0), λ candidates per
   generation, each one full noisy trial (docs/objective.md) at the target. The candidates of a
   generation meet the same noise (common random numbers: seed, 1, generation), so they are
   ranked by their parameters, not by their noise draws.
3. **First survival, then cost.** The fitness is lexicographic: a trial that walked its T steps
   scores its cost f; one that fell scores ``cost_cap + 1000 − distance`` m, worse than any that
   walked. Until a candidate walks, the search maximises the distance walked ("survival"
   generations in the log); once some walk, it minimises the cost of the chain's first target
   among them ("cost" generations), which pulls the speed toward the target.
4. **The check** (:func:`check_start`): the generation's best candidate that walked is walked
   again without noise (the generated gaits walk the reference gait without noise until x = 5 m)
   and with ``checks`` noise seeds (seed, 2, i) of its own; it is the start when the noise-free
   trial and at least ``need`` of the noisy ones walk the full trial (default 8 of 10). Its speed
   is not constrained: like the paper's short-body start (0.95 m/s), it may walk slower than the
   target; the log gives it.

No start within ``generations`` raises :class:`StartNotFound`, whose message names the budget,
the best distance reached and the best check. The search is not checkpointed (it takes minutes);
the same settings give the same start (every draw is seeded).

A start file is a parameter CSV, ``parameter,value`` rows in :data:`reflexlib.physics.params.NAMES`
order with every float written to round-trip (:func:`write_start`, :func:`read_start`); give it
to a :class:`reflexlib.physics.trial.Setup` as ``Setup(start="path/to/start.csv")``.
"""
from __future__ import annotations

import sys
import time
from dataclasses import asdict, dataclass, field

import numpy as np

from ..physics import params as P
from ..physics.controller import delay_factor
from ..physics.model import BODIES
from ..physics.paramfile import read_start, write_start
from ..io.parallel import process_pool
from .sampler import MIN_POPSIZE, ask_in_bounds, cma_strategy
from ..physics.trial import STARTS, Setup, TrialResult, evaluate

__all__ = ["StartSettings", "StartResult", "StartNotFound", "find_start", "nearest_start",
           "check_start", "known_starts", "read_start", "write_start", "SURVIVAL_SCALE"]

#: Fitness of a trial that fell: ``cost_cap + SURVIVAL_SCALE − distance`` (m), above any walker's f.
SURVIVAL_SCALE = 1000.0


@dataclass(frozen=True)
class StartSettings:
    """What a start search depends on. ``target``: v_tar of the trials' cost (m/s; the workflow
    uses the mean of the condition's two first chain targets); ``generations`` × ``popsize``
    trials at most, plus the checks."""

    setup: Setup = field(default_factory=Setup)
    target: float = 1.25
    generations: int = 200
    popsize: int = 20
    mu: int = 10
    sigma0: float = 0.1
    cov_factor: float = 0.2
    seed: int = 1
    checks: int = 10
    need: int = 8

    def __post_init__(self):
        if not isinstance(self.setup, Setup):
            raise TypeError("StartSettings.setup must be a reflexlib.physics.trial.Setup, got "
                            f"{type(self.setup).__name__}")
        P.check_number(self.target, "StartSettings.target", 0, unit=" m/s")
        for k, low in (("generations", 0), ("popsize", MIN_POPSIZE), ("mu", 1), ("checks", 1), ("need", 1)):
            v = getattr(self, k)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < low:
                raise ValueError(f"StartSettings.{k} must be a whole number >= {low}, got {v!r}")
        if self.mu > self.popsize:
            raise ValueError(f"StartSettings.mu ({self.mu}) exceeds popsize ({self.popsize})")
        if self.need > self.checks:
            raise ValueError(f"StartSettings.need ({self.need}) exceeds checks ({self.checks})")
        P.check_number(self.sigma0, "StartSettings.sigma0", 0, strict=True)
        P.check_number(self.cov_factor, "StartSettings.cov_factor", 0, strict=True)

    def identity(self) -> dict:
        """The settings as plain data (the setup's start, which the search writes, left out)."""
        d = asdict(self)
        d["setup"] = {k: v for k, v in self.setup.to_dict().items() if k != "start"}
        return d


@dataclass(frozen=True)
class StartResult:
    """A start found: the vector, where the search began (``origin``), the generations and trials
    it took, the check's noise-free trial and noisy trials, the wall seconds."""

    x: np.ndarray
    origin: str
    generations: int
    trials: int
    noise_free: TrialResult
    checks: tuple
    seconds: float

    @property
    def walked(self) -> int:
        return sum(r.walked for r in self.checks)


class StartNotFound(RuntimeError):
    """No candidate passed the check within the budget; the message names the best reached."""


# ---- the nearest known start -----------------------------------------------------------------

def known_starts() -> dict:
    """The published starts by name: (body scale, delay factor, vector)
    (:data:`reflexlib.physics.trial.STARTS`)."""
    return {name: (float(BODIES[s.body].scale), float(s.delay_factor), s.start_mean) for name, s in STARTS.items()}


def _coordinates(setup: Setup) -> tuple:
    """(body scale, delay factor) of a setup; the factor is the mean one over the three delays."""
    body = BODIES[setup.body] if isinstance(setup.body, str) else setup.body
    return float(body.scale), delay_factor(setup.delays)


def _candidates(setup: Setup) -> dict:
    """The known starts and their linear interpolation (extrapolation) at the setup's
    coordinates, clipped to the bounds."""
    known = known_starts()
    scale, factor = _coordinates(setup)
    n = known["normal"][2]
    s_scale, _, s = known["short_body"]
    _, d_factor, d = known["double_delay"]
    a, b = (1.0 - scale) / (1.0 - s_scale), (factor - 1.0) / (d_factor - 1.0)
    out = {name: np.asarray(v, float) for name, (_, _, v) in known.items()}
    mix = np.clip(n + a * (s - n) + b * (d - n), P.BOUNDS[:, 0], P.BOUNDS[:, 1])
    if not any(np.array_equal(mix, v) for v in out.values()):
        out[f"interpolated (scale {scale:g}, delays x{factor:g})"] = mix
    return out


def nearest_start(setup: Setup, target: float, *, stream=None) -> tuple:
    """(name, vector, trials) of the candidate (:func:`_candidates`) that walks farthest without
    noise at ``target`` under ``setup`` (ties: the lower cost f)."""
    rows = []
    for name, x in _candidates(setup).items():
        r = evaluate(x, target, setup=setup)
        rows.append((name, x, r))
        _say(stream, f"  {name:40s} {'walks' if r.walked else 'falls':5s} {r.distance:7.2f} m in "
                     f"{r.steps * 0.005:5.2f} s, {r.speed:.3f} m/s, f {r.cost:9.1f}")
    name, x, _ = max(rows, key=lambda row: (row[2].distance, -row[2].cost))
    return name, x, len(rows)


# ---- the check -------------------------------------------------------------------------------

def _check_seed(settings: StartSettings, i: int) -> np.random.SeedSequence:
    return np.random.SeedSequence([int(settings.seed), 2, int(i)])


def _trial(job) -> TrialResult:
    x, target, setup, seed = job
    return evaluate(x, target, setup=setup, noise_seed=seed)


def check_start(x, settings: StartSettings, *, pool=None, workers: int = 1) -> tuple:
    """(noise-free trial, noisy trials) of ``x``: the noise-free trial, then the ``checks`` noisy
    ones in batches of ``workers``, stopped early once more than ``checks − need`` fell."""
    setup, v = settings.setup, settings.target
    free = evaluate(x, v, setup=setup)
    noisy = []
    if not free.walked:
        return free, ()
    for i in range(0, settings.checks, workers):
        jobs = [(x, v, setup, _check_seed(settings, k)) for k in range(i, min(i + workers, settings.checks))]
        noisy += list(pool.map(_trial, jobs)) if pool else [_trial(j) for j in jobs]
        if sum(not r.walked for r in noisy) > settings.checks - settings.need:
            break
    return free, tuple(noisy)


def _passes(free: TrialResult, noisy: tuple, settings: StartSettings) -> bool:
    return free.walked and sum(r.walked for r in noisy) >= settings.need


# ---- the search ------------------------------------------------------------------------------

def _say(stream, text: str) -> None:
    if stream is not None:
        print(text, file=stream, flush=True)


def _fitness(r: TrialResult, setup: Setup) -> float:
    """Lexicographic: a walker's f; a fall ranks below every walker, by distance walked."""
    return r.cost if r.walked else setup.cost_cap + SURVIVAL_SCALE - r.distance


def _tally(free: TrialResult, noisy: tuple, settings: StartSettings) -> str:
    if not free.walked:
        return f"falls without noise at {free.distance:.2f} m"
    return (f"walks without noise ({free.speed:.3f} m/s) and {sum(r.walked for r in noisy)} of "
            f"{len(noisy)} noisy trials")


def find_start(settings: StartSettings, *, workers: int = 1, stream=sys.stderr) -> StartResult:
    """Find a start gait under ``settings.setup`` (module docstring); raise :class:`StartNotFound`
    when none passes the check within ``settings.generations`` generations."""
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
    t0 = time.time()
    s, setup, lam = settings, settings.setup, settings.popsize
    scale, factor = _coordinates(setup)
    _say(stream, f"start search for {setup.name}: body scale {scale:g}, delays {list(setup.delays)} "
                 f"(x{factor:g}), target {s.target:g} m/s, T = {setup.T} steps; budget {s.generations} "
                 f"generations x {lam}; a start walks the full trial without noise and in at least "
                 f"{s.need} of {s.checks} noisy trials")
    _say(stream, "nearest known start (noise-free trials):")
    origin, mean, trials = nearest_start(setup, s.target, stream=stream)
    pool = process_pool(workers) if workers > 1 else None
    try:
        free, noisy = check_start(mean, s, pool=pool, workers=workers)
        trials += 1 + len(noisy)
        _say(stream, f"from {origin}: {_tally(free, noisy, s)}")
        if _passes(free, noisy, s):
            return _found(mean, origin, 0, trials, free, noisy, t0, stream)
        best = dict(distance=free.distance, walkers=0, check=(_score(free, noisy), _tally(free, noisy, s)))
        stds = np.sqrt(s.cov_factor * np.abs(mean))
        es = cma_strategy(mean, stds, s.sigma0, lam, s.mu,
                          int(np.random.SeedSequence([s.seed, 3]).generate_state(1)[0] % (2**31 - 1)) + 1)
        for gen in range(s.generations):
            X, _, _ = ask_in_bounds(es)
            seed = np.random.SeedSequence([int(s.seed), 1, gen])        # common to the generation
            jobs = [(x, s.target, setup, seed) for x in X]
            res = list(pool.map(_trial, jobs)) if pool else [_trial(j) for j in jobs]
            trials += lam
            fit = [_fitness(r, setup) for r in res]
            es.tell(X, fit, check_points=False)
            walkers = [i for i in range(lam) if res[i].walked]
            far = max(r.distance for r in res)
            best.update(distance=max(best["distance"], far), walkers=best["walkers"] + len(walkers))
            line = (f"gen {gen + 1:3d}/{s.generations} {'cost    ' if walkers else 'survival'} "
                    f"walking {len(walkers):2d}/{lam}, farthest {far:6.2f} m, "
                    f"best fitness {min(fit):9.1f}, sigma {es.sigma:.4f}")
            if walkers:
                i = min(walkers, key=lambda k: fit[k])
                free, noisy = check_start(X[i], s, pool=pool, workers=workers)
                trials += 1 + len(noisy)
                best["check"] = max(best["check"], (_score(free, noisy), _tally(free, noisy, s)))
                line += f"; check of candidate {i} ({res[i].speed:.3f} m/s): {_tally(free, noisy, s)}"
                _say(stream, line)
                if _passes(free, noisy, s):
                    return _found(X[i], origin, gen + 1, trials, free, noisy, t0, stream)
            else:
                _say(stream, line)
    finally:
        if pool is not None:
            pool.shutdown(cancel_futures=True)
    msg = (f"no start gait found for {setup.name} (body scale {scale:g}, delays x{factor:g}) within "
           f"its budget of {s.generations} generations x {lam} trials from the {origin} start: the "
           f"best distance reached was {best['distance']:.2f} m, {best['walkers']} trials walked "
           f"the full {setup.T * 0.005:g} s, and the best candidate checked {best['check'][1]} "
           f"(a start walks the full trial without noise and in {s.need} of {s.checks} noisy "
           f"trials). Raise start_search.generations, or give the condition a start (a name or a "
           f"parameter CSV)")
    _say(stream, msg)
    raise StartNotFound(msg)


def _score(free: TrialResult, noisy: tuple) -> tuple:
    """How close a check came: noise-free walk, noisy walks, noise-free distance."""
    return (free.walked, sum(r.walked for r in noisy), free.distance)


def _found(x, origin, generations, trials, free, noisy, t0, stream) -> StartResult:
    r = StartResult(x=np.array(x, float), origin=origin, generations=generations, trials=trials,
                    noise_free=free, checks=tuple(noisy), seconds=time.time() - t0)
    speeds = [c.speed for c in noisy if c.walked]
    _say(stream, f"start found after {generations} generations, {trials} trials, {r.seconds:.0f} s: "
                 f"without noise {free.distance:.2f} m, {free.speed:.3f} m/s, CoT {free.cot:.3f}; "
                 f"noisy: {r.walked} of {len(noisy)} walk, {np.mean(speeds):.3f} m/s mean")
    return r
