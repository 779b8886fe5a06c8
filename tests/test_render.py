"""Tests of reflexlib.viz.render (headless frames, strips, videos) and reflexlib.modulator.live.LiveWalker.

Rendering tests skip, with the reason, when no headless OpenGL backend works here
(``RenderUnavailable``); the LiveWalker tests need no GL and no window.
"""
import math
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from reflexlib.physics import params as P
from reflexlib.viz import gl as GL
from reflexlib.viz import render as R
from reflexlib.modulator.gait import GaitProtocol, generated_gait
from reflexlib.modulator.pwls import Modulator
from reflexlib.physics.sim import CONTROL_DT
from reflexlib.viz.view import KEY_DOWN, KEY_R, KEY_SPACE, KEY_UP, LiveWalker

SHORT = GaitProtocol(switch_x=1.0, measure_from=1.5, measure_to=3.5)   # about 3 s of walking


def constant_modulator() -> Modulator:
    """P(v) = the reference gait at every speed (walks at about 1.2 m/s)."""
    df = pd.DataFrame(0.0, index=list(P.NAMES), columns=[f"w{k}" for k in range(7)])
    df["w0"] = P.REFERENCE_GAIT
    return Modulator.from_coefficients(df)


def sloped_modulator(slope=0.02, v0=1.251) -> Modulator:
    """P(v0) = reference, each parameter changing by ``slope`` of itself per m/s: the
    parameters really move with the target, gently enough to keep walking."""
    ref = P.REFERENCE_GAIT
    W = np.zeros((P.N, 2))
    W[:, 0], W[:, 1] = ref - v0 * slope * ref, slope * ref
    return Modulator(W)


@pytest.fixture(scope="module")
def trace():
    r = generated_gait(constant_modulator(), 1.25, protocol=SHORT, trace=True)
    assert r.steady, r
    return r.trace


@pytest.fixture(scope="module")
def gl():
    try:
        return R.gl_backend()
    except R.RenderUnavailable as e:
        pytest.skip(f"no headless OpenGL backend here: {e}")


def fixed_camera(x, z=0.9, distance=3.5):
    import mujoco
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = [x, 0.0, z]
    cam.azimuth, cam.elevation, cam.distance = 90.0, -5.0, distance
    return cam


# ---- frames -------------------------------------------------------------------------------------
def test_frames_show_the_walker(trace, gl):
    t = [1.0, 2.0]
    frames = R.render_frames(trace, t, width=160, height=96)
    assert len(frames) == 2
    for f in frames:
        assert f.shape == (96, 160, 3) and f.dtype == np.uint8
        assert f.std() > 10, "frame is (nearly) uniform: black or blank"
    # The same scene with the walker 100 m away, from a fixed camera at the walker: only the
    # walker (and its shadow / reflection) differs, and it is in view, near the middle.
    i = int(R.nearest_rows(trace, [2.0])[0])
    x = float(trace["x"].iloc[i])
    away = trace.copy()
    away["x"] += 100.0
    cam = fixed_camera(x)
    w, h = 160, 120
    near = R.render_frames(trace, [2.0], width=w, height=h, camera=cam)[0].astype(int)
    far = R.render_frames(away, [2.0], width=w, height=h, camera=cam)[0].astype(int)
    diff = np.abs(near - far).sum(axis=2) > 30
    assert 0.03 < diff.mean() < 0.6, f"walker covers {diff.mean():.1%} of the frame"
    rows, cols = np.nonzero(diff)
    assert abs(cols.mean() - w / 2) < 0.25 * w and abs(rows.mean() - h / 2) < 0.35 * h


def test_frames_at_nearest_rows(trace):
    t = trace["time"].to_numpy()
    rows = R.nearest_rows(trace, [t[0] - 1, t[10] + 0.4 * CONTROL_DT, t[10] + 0.6 * CONTROL_DT,
                                  t[-1] + 5])
    assert rows.tolist() == [0, 10, 11, len(t) - 1]


def test_missing_columns_are_reported():
    with pytest.raises(ValueError, match="lacks columns"):
        R.render_frames(pd.DataFrame({"time": [0.0], "x": [0.0]}), [0.0])


# ---- strips -------------------------------------------------------------------------------------
def test_snapshot_strip_overlay_and_tile(trace, gl, tmp_path):
    img = R.snapshot_strip(trace, n=4, every=0.25, height=120, label="1.25 m/s")
    assert img.ndim == 3 and img.shape[0] == 120 and img.shape[1] % 2 == 0
    # width = the poses' x-span plus 0.6 m margins, at 120 px per 2.3 m
    assert 120 * (0.75 * 1.0 + 1.2) / 2.3 < img.shape[1] < 120 * (0.75 * 1.6 + 1.2) / 2.3 + 2
    assert img.std() > 10
    tiles = R.snapshot_strip(trace, n=3, height=100, mode="tile", tile_width=60)
    assert tiles.shape == (100, 3 * 60 + 2 * 2, 3)
    both = R.stack_images([img, tiles], labels=["a", None])
    assert both.shape == (120 + 4 + 100, max(img.shape[1], tiles.shape[1]), 3)
    p = R.save_image(tmp_path / "fig" / "strip.png", both)
    import imageio.v3 as iio
    assert iio.imread(p).shape == both.shape


# ---- videos -------------------------------------------------------------------------------------
def test_mp4_has_expected_frames(trace, gl, tmp_path):
    import imageio.v3 as iio
    path = tmp_path / "walk.mp4"
    n = R.write_video(path, trace, fps=30, start=1.0, end=2.0, width=160, height=96,
                      shadows=False, reflection=False)
    assert n == 30
    frames = iio.imread(path)
    assert frames.shape == (30, 96, 160, 3)
    assert frames.std() > 10
    # the overlay (dark box with text, top-left) is there
    assert frames[:, 5:15, 5:40].mean() < frames[:, 5:15, 120:155].mean() - 30


def test_gif_has_expected_frames(trace, gl, tmp_path):
    import imageio.v3 as iio
    path = tmp_path / "walk.gif"
    n = R.write_video(path, trace, fps=10, speedup=2.0, start=0.5, end=2.5, width=96, height=64,
                      shadows=False, reflection=False)
    assert n == 10
    frames = iio.imread(path, index=None)
    assert frames.shape[:3] == (10, 64, 96)


def test_bad_video_suffix(trace):
    with pytest.raises(ValueError, match="suffix"):
        R.write_video("walk.avi", trace)


def test_measured_speed(trace):
    from reflexlib.analysis import gait_cycles
    v = R.measured_speed(trace)
    assert v.shape == (len(trace),) and np.isfinite(v).all()
    t, x, vx = (trace[c].to_numpy() for c in ("time", "x", "vx"))
    cycles = gait_cycles(trace, "r")
    assert len(cycles) >= 1
    a, b = int(cycles["start"].iloc[-1]), int(cycles["end"].iloc[-1])
    # from the end of the last complete stride on: that stride's mean speed
    assert np.all(v[b:] == pytest.approx((x[b] - x[a]) / (t[b] - t[a])))
    assert 0.9 < v[-1] < 1.6
    # before the first complete stride: the mean v_x over the last second
    first_end = int(cycles["end"].iloc[0])
    k = first_end - 1
    assert v[k] == pytest.approx(vx[max(0, k - 199):k + 1].mean())


def test_backend_error_names_packages(monkeypatch):
    monkeypatch.setitem(GL._state, "backend", None)
    monkeypatch.setitem(GL._state, "error", None)
    monkeypatch.setenv("MUJOCO_GL", "disable")
    with pytest.raises(R.RenderUnavailable, match="libegl1.*libosmesa6"):
        R.gl_backend()
    assert issubclass(R.RenderUnavailable, RuntimeError)


# ---- the live walker (no window) ----------------------------------------------------------------
def test_live_walker_ramps_target_after_switch():
    lw = LiveWalker(constant_modulator(), speed=1.25)
    start = lw.protocol.start_target
    lw.command(0.9)
    before = []
    while lw.x <= 5.0:
        assert lw.tick() is None
        before.append(lw.target)
    assert set(before) == {start}, "the target moved before x > 5 m"
    history = []
    for _ in range(300):
        j = lw.steps
        old = lw.target
        assert lw.tick() is None
        history.append((j, lw.target - old))
    changes = [(j, d) for j, d in history if d != 0]
    assert changes, "the target never moved"
    assert all(j % 10 == 0 for j, _ in changes)
    assert all(d == pytest.approx(-0.005, abs=1e-12) for _, d in changes)
    assert len(changes) == 30
    assert lw.target == pytest.approx(start - 0.005 * len(changes), abs=1e-9)
    # Up/Down keys change the command by 0.05 m/s; the target then turns around
    lw.key(KEY_UP), lw.key(KEY_UP)
    assert lw.commanded == pytest.approx(1.0)
    lw.command(1.5)
    t0 = lw.target
    lw.run(0.5)     # 100 steps: 10 changes of +0.005
    assert lw.target == pytest.approx(t0 + 0.05, abs=1e-9)
    lw.key(KEY_DOWN)
    assert lw.commanded == pytest.approx(1.45)


def test_live_walker_matches_generated_gait():
    """Same rule, same controller: the live walker reproduces generated_gait step for step."""
    mod = sloped_modulator()
    g = generated_gait(mod, 1.0, protocol=GaitProtocol(switch_x=1.0, measure_from=2.0,
                                                       measure_to=3.0), trace=True)
    assert g.steady
    lw = LiveWalker(mod, speed=1.0, protocol=GaitProtocol(switch_x=1.0, measure_from=2.0,
                                                          measure_to=3.0))
    x, target = [], []
    for _ in range(len(g.trace)):
        assert lw.tick() is None
        x.append(lw.x)
        target.append(lw.target)
    np.testing.assert_allclose(x, g.trace["x"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(target, g.trace["target"], rtol=0, atol=1e-12)
    assert min(target) < 1.2     # the parameters really were modulated
    assert lw.stride_speed == pytest.approx(g.trace["vx"].iloc[-200:].mean(), abs=0.15)
    assert 0.1 < lw.cot < 2.0 and 0.1 < lw.cot_total < 2.0


def test_live_walker_keys_pause_and_reset():
    lw = LiveWalker(None, speed=1.25)        # reference gait only
    lw.run(0.5)
    assert lw.steps == 100 and lw.x > 0.3
    assert lw.key(KEY_SPACE) and lw.paused
    assert lw.key(KEY_SPACE) and not lw.paused
    assert not lw.key(ord("Q"))
    lw.key(KEY_R)
    lw.tick()                                # the reset is carried out before the step
    assert lw.steps == 1 and lw.x < 0.1
    assert lw.target == lw.protocol.start_target
    status = dict(lw.status())
    assert "reference gait" in status["state"]
    assert lw.command(99) == 3.0 and lw.command(-1) == 0.05
    with pytest.raises(ValueError):
        lw.command(math.nan)


def test_view_main_without_display(monkeypatch, capsys):
    from reflexlib.viz import view
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(view.sys, "platform", "linux")
    rc = view.main(SimpleNamespace(modulator=None, speed=1.1, setup="normal"))
    assert rc == 1
    err = capsys.readouterr().err
    assert "no display" in err and "write_video" in err and "1.1" in err


class FakeViewer:
    """Stands in for mujoco.viewer.Handle: runs the real-time loop for ``frames`` syncs."""

    def __init__(self, frames, on_sync=None):
        import contextlib
        import mujoco
        self.cam = mujoco.MjvCamera()
        self.frames, self.synced, self.texts, self.on_sync = frames, 0, [], on_sync
        self._lock = contextlib.nullcontext

    def lock(self):
        return self._lock()

    def is_running(self):
        return self.synced < self.frames

    def set_texts(self, texts):
        self.texts.append(texts)

    def sync(self):
        self.synced += 1
        if self.on_sync:
            self.on_sync(self)


def test_viewer_loop_paces_in_real_time():
    import time
    from reflexlib.viz import view
    lw = LiveWalker(constant_modulator(), speed=1.25)
    fake = FakeViewer(frames=30)                 # 30 frames at 60 Hz: 0.5 s
    t0 = time.perf_counter()
    view.run_viewer(lw, fake)
    wall = time.perf_counter() - t0
    assert lw.fell is None
    assert lw.time == pytest.approx(wall, abs=0.15), "simulated time should follow the wall clock"
    assert fake.texts and "commanded" in fake.texts[0][0][2]
    import mujoco
    assert fake.cam.type == mujoco.mjtCamera.mjCAMERA_TRACKING


def test_viewer_loop_follows_a_viewer_reset():
    import mujoco
    from reflexlib.viz import view
    lw = LiveWalker(None)

    def backspace(v):        # the viewer's own Backspace: mj_resetData behind the controller
        if v.synced == 20:
            mujoco.mj_resetData(lw.model, lw.data)

    view.run_viewer(lw, FakeViewer(frames=22, on_sync=backspace))
    assert lw.steps < 15 and lw.x < 0.1     # reset at frame 20, then at most 2 frames walked
