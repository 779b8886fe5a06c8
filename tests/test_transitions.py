"""The transitions study (reflexlib.modulator.transitions) and the run_gait options it adds.

The golden values below were taken from ``gait.run_gait`` *before* the transitions study added its
options to it (commit of this file): every existing path (generated gaits, speed control) must
stay bit-identical.
"""
import hashlib
from pathlib import Path

import numpy as np
import pytest

from reflexlib.modulator.gait import GaitProtocol, Schedule, speed_control
from reflexlib.modulator.pwls import Modulator

PUBLISHED = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "published"


def published(name):
    p = PUBLISHED / name
    if not p.exists():
        pytest.skip(f"the published data is not here ({p}); it comes with the project's shared/ folder")
    return Modulator.read_csv(p)


def trace_digest(trace) -> str:
    return hashlib.sha256(np.ascontiguousarray(trace.to_numpy()).tobytes()).hexdigest()[:16]


# (file, v_tar) -> (speed, cot, distance as float.hex, steps)
GOLDEN_GAITS = {
    ("modulator_normal1_A1.csv", 1.0): ("0x1.ff56c95f253a2p-1", "0x1.d002508fcf428p-2",
                                        "0x1.900cb8e5019ddp+5", 9857),
    ("modulator_normal1_A1e6.csv", 1.4): ("0x1.6ddbf40430421p+0", "0x1.0914f751b46edp-1",
                                          "0x1.9009b5bcd3fb6p+5", 7256),
}
# schedule knots -> (distance as float.hex, steps, sha256 of the whole trace)
GOLDEN_SPEED_CONTROL = {
    ((3, 1.0), (2, 1.3)): ("0x1.1fdfc3bea2711p+4", 3129, "cda09f1615c663f0"),
    ((2, 1.2), (3, 0.9)): ("0x1.08ebb5b585c7bp+4", 3129, "814b6eb398e5fb39"),
}


@pytest.mark.parametrize("key", list(GOLDEN_GAITS))
def test_generated_gait_is_bit_identical(key, published_gait):
    """(The session's gaits of the published modulators, tests/conftest.py.)"""
    file, v = key
    published(file)                                   # skips where the file is not here
    g = published_gait(PUBLISHED / file, v)
    assert g.steady
    assert (g.speed.hex(), g.cot.hex(), g.distance.hex(), g.steps) == GOLDEN_GAITS[key]


@pytest.mark.parametrize("knots", list(GOLDEN_SPEED_CONTROL))
def test_speed_control_is_bit_identical(knots):
    g = speed_control(published("modulator_normal1_A1.csv"), Schedule(knots))
    assert g.steady
    assert (g.distance.hex(), g.steps, trace_digest(g.trace)) == GOLDEN_SPEED_CONTROL[knots]


# ---- the transitions study ------------------------------------------------------------------

import math  # noqa: E402

import pandas as pd  # noqa: E402

from reflexlib.modulator import transitions as T  # noqa: E402
from reflexlib.modulator.gait import STRIKE_MIN_SWING  # noqa: E402

#: a short study: 5 s to walk after the target reached v2, shorter baselines
TINY = T.TransitionSettings(pairs=((0.8, 1.2),), both_directions=False, rates=(0.05, T.STEP),
                            strategies=("ramp",), phases=1, hold=5.0, baseline_measure=8.0)


def test_a_slow_ramp_succeeds_and_a_step_fails():
    """The published A = 1 modulator: 0.8 → 1.2 m/s at the paper's 0.05 m/s² walks on, settled;
    the same change as an instantaneous step falls within a stride or two."""
    mod = published("modulator_normal1_A1.csv")
    b = T.baseline(mod, 0.8, TINY)
    assert b["walks"] and b["k_hs"] > 0 and 250 < b["stride_steps"] < 450
    slow = T.transition_run(mod, 0.8, 1.2, 0.05, "ramp", b["k_hs"], TINY)
    assert slow["success"] and slow["fell_reason"] is None
    assert slow["command_reach_s"] == pytest.approx(8.0, abs=0.01)
    assert 8.0 - 1.0 < slow["settling_s"] < 8.0 + 5.0         # about when the ramp ends
    step = T.transition_run(mod, 0.8, 1.2, T.STEP, "ramp", b["k_hs"], TINY)
    assert not step["success"] and step["fell_reason"] in ("contact", "pelvis_low")
    assert step["walked_s"] < 3.0
    assert math.isnan(step["settling_s"]) and step["strides"] is None


def test_runs_share_the_walk_up_to_the_start_and_strike_switches_only_at_heel_strikes():
    mod = published("modulator_normal1_A1.csv")
    k0 = 1200                                    # 6 s after the switch: v1 reached, walking
    cmd, _ = T.transition_command(1.0, 1.2, 0.1, "ramp", k0, TINY)
    ramp = speed_control(mod, cmd, follow_from=k0).trace
    strike = speed_control(mod, cmd, follow_from=k0, at_strike=True).trace
    plain = speed_control(mod, cmd[:k0]).trace                # no transition at all
    js = T._switch_row(plain, GaitProtocol())
    n = js + k0                                  # rows before the first step with the new command
    np.testing.assert_array_equal(ramp.to_numpy()[:n], plain.to_numpy()[:n])
    np.testing.assert_array_equal(strike.to_numpy()[:n], plain.to_numpy()[:n])
    # ramp: the parameters follow the command at every step
    np.testing.assert_array_equal(ramp.target.to_numpy()[n:n + 20], cmd[k0:k0 + 20])
    # strike: they change only on the step after a touch-down that ended >= STRIKE_MIN_SWING steps of swing
    v = strike.target.to_numpy()
    changes = np.flatnonzero(np.diff(v[n - 1:]) != 0) + n
    assert len(changes) >= 2
    for c in changes:
        for leg in ("r", "l"):
            st = strike[f"stance_{leg}"].to_numpy()
            if st[c - 1] == 1 and (st[c - 1 - STRIKE_MIN_SWING:c - 1] == 0).all():
                break
        else:
            pytest.fail(f"parameters changed at row {c} without a heel strike")


def test_transition_commands():
    S = T.TransitionSettings(filter_tau=0.5, hold=1.0)
    cmd, k = T.transition_command(1.0, 1.4, 0.2, "ramp", 100, S)
    assert (cmd[:100] == 1.0).all() and k == 100 + 399 and cmd[k] == pytest.approx(1.4)
    np.testing.assert_allclose(np.diff(cmd[100:k + 1]), 0.2 * 0.005, rtol=1e-9)
    assert len(cmd) == k + 1 + 600 and (cmd[k + 1:] == 1.4).all()
    step, k = T.transition_command(1.4, 1.0, T.STEP, "strike", 10, S)
    assert (step[:10] == 1.4).all() and k == 10 and (step[10:] == 1.0).all()
    f, k = T.transition_command(1.0, 1.4, T.STEP, "filter", 10, S)
    assert (f[:10] == 1.0).all() and np.all(np.diff(f[9:]) > 0) and f[-1] < 1.4
    assert abs(f[k] - 1.4) <= S.reach_tolerance < abs(f[k - 1] - 1.4)
    assert (k - 10) * 0.005 == pytest.approx(0.5 * math.log(0.4 / 0.01), abs=0.01)


def test_headline_is_the_fastest_rate_where_every_transition_succeeds():
    rows = []
    for t, ok in (("a", {0.05: 5, 0.1: 5, 0.2: 3, math.inf: 5}), ("b", {0.05: 5, 0.1: 5, 0.2: 5, math.inf: 5})):
        for r, n in ok.items():
            rows += [dict(v1=1.0, v2=1.2, rate=T.rate_label(r), rate_value=r, strategy="ramp",
                          transition=t, phase=i, success=i < n, settling_s=1.0, overshoot=0.0,
                          excess_J=0.0) for i in range(5)]
    h = T.headline(T.summarise(pd.DataFrame(rows)))
    assert h.fastest_rate.iloc[0] == "step" and h.fastest_rate_all_slower.iloc[0] == "0.1"


@pytest.mark.parametrize("kw, names", [(dict(strategies=("ramp", "fast")), "fast"),
                                       (dict(rates=(0.1, 0)), "rates"),
                                       (dict(pairs=((1.0, 1.0),)), "pairs"),
                                       (dict(phases=0), "phases")])
def test_bad_settings_name_the_culprit(kw, names):
    with pytest.raises(ValueError, match=names):
        T.TransitionSettings(**kw)
    with pytest.raises(ValueError, match="follow_from"):
        speed_control(None, np.ones(10), at_strike=True)


def test_settings_from_config_and_speeds():
    s = T.TransitionSettings.from_config({"A": [1], "pairs": [[0.8, 1.1]], "rates": [0.1, "step"]})
    assert s.pairs == ((0.8, 1.1),) and s.rates == (0.1, "step")
    assert s.transitions == ((0.8, 1.1), (1.1, 0.8)) and s.speeds == (0.8, 0.9, 1.0, 1.1)
    with pytest.raises(ValueError, match="ratez"):
        T.TransitionSettings.from_config({"ratez": [1]})
