"""reflexlib.modulator.swaps: the samples per chain target and per speed that say which chain a dataset's
modulator falls by (the refits themselves run generated gaits: the workflow's rule chain_swaps)."""
import numpy as np
import pandas as pd
import pytest

from reflexlib.physics import params as P
from reflexlib.modulator.swaps import samples_by_target, speed_bins


def samples(chain, target, n, speed, cot, at=0.5):
    """n samples of one chain target, every parameter at fraction ``at`` of its search box."""
    lo, hi = P.BOUNDS[:, 0], P.BOUNDS[:, 1]
    X = np.tile(lo + at * (hi - lo), (n, 1))
    d = pd.DataFrame(X, columns=list(P.NAMES))
    return d.assign(speed=np.linspace(*speed, n), cot=cot, chain=chain, target=target)


def test_samples_by_target_measure_the_step_between_targets():
    ds = pd.concat([samples("down", 1.0, 10, (0.98, 1.02), 0.47),
                    samples("down", 0.9, 20, (0.86, 0.90), 0.58, at=0.6),      # costlier, moved
                    samples("up", 1.3, 10, (1.22, 1.26), 0.48)])
    t = samples_by_target({1: ds}).set_index(["chain", "target"])
    assert t.loc[("down", 0.9), "n"] == 20 and t.loc[("down", 0.9), "cot_median"] == pytest.approx(0.58)
    assert t.loc[("down", 0.9), "jump"] == pytest.approx(0.1)        # every parameter moved 10% of its box
    assert np.isnan(t.loc[("down", 1.0), "jump"]) and np.isnan(t.loc[("up", 1.3), "jump"])   # first targets
    assert t.loc[("down", 0.9), "spread"] == pytest.approx(0.0, abs=1e-12)
    assert t.loc[("down", 0.9), "speed_max"] == pytest.approx(0.90)


def test_speed_bins_name_the_targets_that_share_a_speed():
    ds = pd.concat([samples("up", 1.8, 10, (1.50, 1.54), 0.55, at=0.4),
                    samples("up", 1.9, 10, (1.50, 1.54), 0.55, at=0.6)])
    b = speed_bins({1: ds}, [1.45, 1.5, 1.55]).set_index("v_lo")
    assert list(b.index) == [1.5] and b.loc[1.5, "n"] == 20 and b.loc[1.5, "targets"] == 2
    assert b.loc[1.5, "sources"] in ("up 1.8 up 1.9", "up 1.9 up 1.8")
    assert b.loc[1.5, "spread"] == pytest.approx(0.1)                 # two parameter sets at one speed
