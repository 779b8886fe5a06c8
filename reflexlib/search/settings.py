"""What a chain's dataset depends on: its targets, CMA-ES's numbers, the seed and the Setup
(:class:`ChainSettings`; docs/protocol.md §1)."""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

from ..physics.trial import Setup

__all__ = ["ChainSettings", "chain_targets", "speed_targets", "INJECT_START", "MIN_POPSIZE"]

#: The smallest λ a chain or start search takes: pycma's update needs 3 told candidates once
#: mirrored sampling is off (:func:`reflexlib.search.sampler.cma_strategy`).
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
