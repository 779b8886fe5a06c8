"""Generated gaits and speed control; the fidelity test of the whole core against the paper's data."""
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from reflexlib.physics import params as P
from reflexlib.modulator.gait import (SPEED_CONTROL_A, SPEED_CONTROL_B, GaitProtocol, Schedule, gait_sweep, generated_gait,
                            retry_offset, speed_control)
from reflexlib.modulator.pwls import Modulator
from reflexlib.physics.trace import QPOS_COLUMNS, TRACE_COLUMNS

PUBLISHED = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "published"


def published(name):
    p = PUBLISHED / name
    if not p.exists():
        pytest.skip(f"the published data is not here ({p}); it comes with the project's shared/ folder")
    return p


def constant(vector=P.REFERENCE_GAIT):
    """A modulator whose P(v) is the same vector at every speed."""
    df = pd.DataFrame(0.0, index=list(P.NAMES), columns=[f"w{k}" for k in range(7)])
    df["w0"] = vector
    return Modulator.from_coefficients(df)


SHORT = GaitProtocol(switch_x=1.0, measure_from=2.0, measure_to=5.0, max_steps=3000)


@pytest.mark.parametrize("A, file", [(1, "modulator_normal1_A1.csv"), (1e6, "modulator_normal1_A1e6.csv")])
def test_published_modulators_reproduce_the_published_gaits(A, file, published_gait):
    """Speed and CoT at every target 0.75-1.6 m/s within 0.5% of the paper's runs, with the
    published protocol's retry (0.75 m/s falls at r = 0 and walks with a shifted window). The
    gaits are the session's (tests/conftest.py), which the golden and transitions tests read too;
    the retried one is computed again here."""
    mod = Modulator.read_csv(published(file))
    ref = pd.read_csv(published("gaits_normal1.csv"))
    ref = ref[ref.A == A]
    assert len(ref) == 10 and ref.target.min() == 0.75
    for _, r in ref.iterrows():
        g = published_gait(published(file), r.target)
        assert g.steady, f"A={A} v_tar={r.target} fell ({g.fell_reason}) at x={g.distance:.2f}"
        assert g.speed == pytest.approx(r.speed, rel=0.005), (A, r.target)
        assert g.cot == pytest.approx(r.cot, rel=0.005), (A, r.target)
        assert (g.offset == 0.0) == (g.attempts == 1)
        assert 50.0 + g.offset < g.distance < 50.02 + g.offset      # steady at 50 + r
    slow, again = published_gait(published(file), 0.75), generated_gait(mod, 0.75)
    assert slow.attempts > 1 and slow == again                       # retried, the same bits again
    assert slow.speed == again.speed


def test_retry_is_seeded_and_can_be_switched_off():
    mod = Modulator.read_csv(published("modulator_normal1_A1.csv"))
    once = generated_gait(mod, 0.75, protocol=GaitProtocol(retries=0))
    assert not once.steady and once.attempts == 1 and once.offset == 0.0   # falls at r = 0
    # a gait steady at no attempt reports its r = 0 run and how many runs were made
    lazy = constant(P.BOUNDS[:, 0])                # all stimulations off after the switch
    short = GaitProtocol(switch_x=1.0, measure_from=2.0, measure_to=5.0, max_steps=3000, offset_range=0.5)
    never = generated_gait(lazy, 1.0, protocol=replace(short, retries=2))
    first = generated_gait(lazy, 1.0, protocol=replace(short, retries=0))
    assert not never.steady and never.attempts == 3 and never.offset == 0.0
    assert never == replace(first, attempts=3)
    p = GaitProtocol()
    assert (p.retries, p.offset_range, p.seed) == (20, 2.0, 0)
    r = [retry_offset(p, 0.75, k) for k in range(1, 200)]
    assert retry_offset(p, 0.75, 0) == 0.0 and all(-2.0 <= x <= 2.0 for x in r)
    assert min(r) < -1.5 and max(r) > 1.5 and len(set(r)) == len(r)
    assert r[0] == retry_offset(GaitProtocol(), 0.75, 1)                       # seeded
    assert r[0] != retry_offset(GaitProtocol(seed=1), 0.75, 1) != retry_offset(p, 0.8, 1)
    with pytest.raises(ValueError, match="retries"):
        GaitProtocol(retries=-1)
    with pytest.raises(ValueError, match="offset_range"):
        GaitProtocol(offset_range=float("nan"))


def test_protocol_measures_20_to_50_m():
    g = generated_gait(constant(), 1.251)       # the target never moves: the reference gait
    assert g.steady and g.fell_reason is None
    assert 50.0 < g.distance < 50.02
    # speed is (x − 20)/(time since x first passed 20): the reference gait walks at about 1.2 m/s
    assert g.speed == pytest.approx(1.2, abs=0.05)
    assert 0.4 < g.cot < 0.55


def test_trace_holds_the_whole_state_and_physical_grf():
    g = generated_gait(constant(), 1.25, protocol=SHORT, trace=True)
    t = g.trace
    assert list(t.columns) == list(TRACE_COLUMNS) and len(t) == g.steps
    assert t.x.iloc[-1] == pytest.approx(g.distance, abs=0.02)
    assert set(QPOS_COLUMNS) <= set(t.columns)
    np.testing.assert_allclose(np.diff(t.time), 0.005)
    # averaged over whole strides the feet carry the body weight
    late = t[t.x > 2.0]
    assert (late.grf_z_r + late.grf_z_l).mean() == pytest.approx(1.0, abs=0.05)
    assert ((late.stance_r == 1) | (late.stance_l == 1)).mean() > 0.95     # walking, not running


def test_speed_control_follows_a_schedule():
    sched = Schedule(((4, 1.2), (4, 1.3)))
    cmd = sched.samples()
    assert cmd[0] == 1.2 and cmd[-1] == 1.3 and len(cmd) == 800 + 400 + 800
    g = speed_control(constant(), sched)
    assert g.steady
    tr = g.trace
    after = tr[tr.x > 5.0]
    # the internal target passes through the 0.005 m/s per 10 steps limiter toward the command
    assert after.target.iloc[-1] == pytest.approx(1.3)
    assert np.all(np.abs(np.diff(after.target)) <= 0.005 + 1e-12)


def test_fig9_schedule_b_walks_with_the_published_modulator():
    g = speed_control(Modulator.read_csv(published("modulator_normal1_A1.csv")), SPEED_CONTROL_B)
    assert g.steady, g.fell_reason


def test_fig9_schedule_a_walks_with_the_retry():
    """Schedule (a) starts at 0.75 m/s, where the published gaits fall at r = 0: so does speed
    control; the generated gaits' shifted-window retry walks it to the end, as the paper's Fig 9."""
    mod = Modulator.read_csv(published("modulator_normal1_A1.csv"))
    plain = speed_control(mod, SPEED_CONTROL_A)
    assert not plain.steady and plain.attempts == 1 and plain.offset == 0.0
    g = speed_control(mod, SPEED_CONTROL_A, retry=True)
    assert g.steady, g.fell_reason
    assert g.attempts > 1 and g.offset == retry_offset(GaitProtocol(), 0.75, g.attempts - 1)
    tr = g.trace
    assert tr.time.iloc[-1] > SPEED_CONTROL_A.duration       # the whole schedule, after the switch


def test_speed_control_retry_bookkeeping():
    """A run that walks is the same with or without the retry; one that falls at every attempt
    reports its r = 0 run with attempts = 1 + retries."""
    sched = Schedule(((2, 1.2), (2, 1.25)))
    a, b = speed_control(constant(), sched), speed_control(constant(), sched, retry=True)
    assert a.steady and b.steady and b.attempts == 1 and b.offset == 0.0
    pd.testing.assert_frame_equal(a.trace, b.trace)
    prot = GaitProtocol(retries=2)
    lame = constant(np.asarray(P.REFERENCE_GAIT) * 0.0)      # no reflexes at all: falls
    plain = speed_control(lame, sched, protocol=prot)
    g = speed_control(lame, sched, protocol=prot, retry=True)
    assert not g.steady and g.attempts == 3 and g.offset == 0.0
    assert g.distance == plain.distance and g.steps == plain.steps


def test_gait_sweep_caches(tmp_path):
    mods = {"ref": constant(), "start": constant(P.START_MEAN)}
    a = gait_sweep(mods, [1.2, 1.3], protocol=SHORT, cache_dir=tmp_path)
    assert list(a.variant) == ["ref", "ref", "start", "start"] and len(list(tmp_path.iterdir())) == 4
    calls = []
    b = gait_sweep(mods, [1.2, 1.3], protocol=SHORT, cache_dir=tmp_path,
                   progress=lambda d, n: calls.append((d, n)))
    pd.testing.assert_frame_equal(a, b)
    assert calls == [(4, 4)]               # everything came from the cache
    c = gait_sweep(mods, [1.2, 1.3, 1.4], protocol=SHORT, cache_dir=tmp_path, workers=2)
    pd.testing.assert_frame_equal(c[c.target < 1.35].reset_index(drop=True), a)


def test_bad_input():
    with pytest.raises(ValueError, match="v_tar"):
        generated_gait(constant(), -1.0)
    with pytest.raises(ValueError, match="GaitProtocol"):
        GaitProtocol(measure_from=60.0)
    with pytest.raises(ValueError, match="schedule"):
        Schedule(((1, 0.0),))
    with pytest.raises(TypeError, match="coefficients"):
        generated_gait(object(), 1.0)



# ---- the gait cache follows the code; a bad entry is computed again ------------------------------

def test_gait_cache_key_follows_code_and_mujoco(tmp_path, monkeypatch):
    import mujoco
    import reflexlib.modulator.gait as G
    mods = {"ref": constant()}
    a = gait_sweep(mods, [1.2], protocol=SHORT, cache_dir=tmp_path)

    def computed(*patch):
        with monkeypatch.context() as m:
            for owner, name, value in patch:
                m.setattr(owner, name, value, raising=False)
            calls = []
            gait_sweep(mods, [1.2], protocol=SHORT, cache_dir=tmp_path, progress=lambda d, n: calls.append(d))
        return calls[0] == 0                  # nothing came from the cache

    assert not computed()
    assert computed((G, "source_hash", lambda: "edited"))
    assert computed((mujoco, "__version__", "9.9.9"))
    assert computed((G, "physics_fingerprint", lambda setup: {"edited": {}}))
    pd.testing.assert_frame_equal(gait_sweep(mods, [1.2], protocol=SHORT, cache_dir=tmp_path), a)


def test_gait_cache_key_has_every_protocol_field():
    from dataclasses import fields
    from reflexlib.modulator.gait import _gait_key
    from reflexlib.physics.trial import Setup
    W = np.zeros((56, 1))
    base = _gait_key(W, False, 1.0, Setup(), SHORT, "code")
    for f in fields(GaitProtocol):
        v = getattr(SHORT, f.name)
        other = GaitProtocol(**{**{g.name: getattr(SHORT, g.name) for g in fields(GaitProtocol)},
                                f.name: 1.5 if f.name == "switch_x" else (v * 2 if v else 1)})
        assert _gait_key(W, False, 1.0, Setup(), other, "code") != base, f.name


@pytest.mark.parametrize("content", ["", '{"steady": tru', "[1, 2]", '{"steady": true}'])
def test_bad_gait_cache_entry_is_computed_again(tmp_path, content):
    mods = {"ref": constant()}
    a = gait_sweep(mods, [1.2], protocol=SHORT, cache_dir=tmp_path)
    (entry,) = tmp_path.glob("*.json")
    entry.write_text(content)
    with pytest.warns(UserWarning, match=f"{entry.name}.*computing that gait again"):
        b = gait_sweep(mods, [1.2], protocol=SHORT, cache_dir=tmp_path)
    pd.testing.assert_frame_equal(a, b)
    assert gait_sweep(mods, [1.2], protocol=SHORT, cache_dir=tmp_path).equals(a)   # and stored again
