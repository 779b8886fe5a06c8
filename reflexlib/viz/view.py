"""The reflex walker live in MuJoCo's interactive viewer, its speed set from the keyboard.

``reflexlib view [--modulator CSV] [--speed V] [--setup NAME]`` calls :func:`main`. The walker
starts on the setup's reference gait; once the pelvis passes x = 5 m the parameters are the
modulator's P(target), with the target moved toward the commanded speed by 0.005 m/s every 10
control steps, the rule of :mod:`reflexlib.modulator.gait` (same
:class:`~reflexlib.modulator.gait.GaitProtocol` numbers, same compiled
:func:`~reflexlib.modulator.gait.ramp_toward` and :func:`~reflexlib.modulator.gait.modulate`,
same control step). Without a
modulator it walks the reference gait and the speed keys do nothing.

Keys: Up / Down command ±0.05 m/s, Space pauses, Backspace or R resets. The overlay shows the
commanded speed, the current target, the speed over the last stride and the running CoT
(energy / (distance · 9.8 · body mass) over the last strides). The stepping logic is
:class:`reflexlib.modulator.live.LiveWalker`, usable without a window (tests, scripts).

With no display (no DISPLAY / WAYLAND_DISPLAY) or when the viewer cannot open, :func:`main`
prints how to render a video with :func:`reflexlib.viz.render.write_video` instead and returns 1.
"""
from __future__ import annotations

import os
import sys
import threading
import time

from ..modulator.live import (KEY_BACKSPACE, KEY_DOWN, KEY_R, KEY_SPACE, KEY_UP, SPEED_RANGE, SPEED_STEP,
                              LiveWalker)
from ..physics.trial import Setup

__all__ = ["LiveWalker", "main", "run_viewer", "KEY_UP", "KEY_DOWN", "KEY_SPACE", "KEY_BACKSPACE", "KEY_R",
           "SPEED_STEP", "SPEED_RANGE"]


# ---- the viewer ---------------------------------------------------------------------------------
def _video_hint(args) -> str:
    mod = getattr(args, "modulator", None)
    speed = float(getattr(args, "speed", 1.25))
    setup = getattr(args, "setup", "normal") or "normal"
    mod_expr = f"Modulator.read_csv({str(mod)!r})" if mod else "Modulator.read_csv('MODULATOR.csv')"
    return (
        "Render a video instead, e.g. (headless rendering uses MUJOCO_GL=egl or osmesa):\n"
        "  python -c \"from reflexlib.modulator.pwls import Modulator; "
        "from reflexlib.modulator.gait import generated_gait; from reflexlib.physics.trial import Setup; "
        "from reflexlib.viz.render import write_video; "
        f"s = Setup.named({setup!r}); "
        f"r = generated_gait({mod_expr}, {speed:g}, setup=s, trace=True); "
        "print(write_video('walk.mp4', r.trace, body=s.body, start=20, end=40))\"\n"
        "or a Fig 7 strip with reflexlib.viz.render.snapshot_strip(r.trace) and save_image.")


def _no_display() -> str | None:
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY")
                                                 or os.environ.get("WAYLAND_DISPLAY")):
        return "no display (DISPLAY and WAYLAND_DISPLAY are unset)"
    return None


def _launch(model, data, key_callback, timeout: float = 30.0):
    """``mujoco.viewer.launch_passive``, guarded: on Linux the viewer starts in a thread, and
    when it fails there ``launch_passive`` would wait forever; here it gives up after
    ``timeout`` s. Raises RuntimeError with the reason."""
    import mujoco.viewer
    kw = dict(key_callback=key_callback, show_left_ui=False, show_right_ui=False)
    if sys.platform == "darwin":                      # needs mjpython; raises if not
        return mujoco.viewer.launch_passive(model, data, **kw)
    try:
        import glfw
        if not glfw.init():
            raise RuntimeError("GLFW could not initialise (no usable display)")
        glfw.terminate()
    except ImportError as e:
        raise RuntimeError(f"GLFW is not available: {e}") from e
    box: dict = {}

    def start():
        try:
            box["handle"] = mujoco.viewer.launch_passive(model, data, **kw)
        except BaseException as e:            # noqa: BLE001 - reported to the caller
            box["error"] = e

    th = threading.Thread(target=start, daemon=True, name="reflexlib-viewer-launch")
    th.start()
    th.join(timeout)
    if "handle" in box:
        return box["handle"]
    err = box.get("error")
    raise RuntimeError(f"{type(err).__name__}: {err}" if err
                       else f"the viewer did not open within {timeout:g} s")


def _setup_view(viewer, lw: LiveWalker) -> None:
    import mujoco
    m = lw.model
    for i in range(m.nlight):     # the sun follows the walker (it is fixed at x = 0 in the model)
        if m.light_bodyid[i] == 0 and m.light_mode[i] == mujoco.mjtCamLight.mjCAMLIGHT_FIXED:
            m.light_mode[i] = mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM
    with viewer.lock():
        cam = viewer.cam
        cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        cam.trackbodyid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "pelvis")
        cam.distance, cam.azimuth, cam.elevation = 4.0, 90.0, -10.0


def _set_texts(viewer, lw: LiveWalker, slow: bool) -> None:
    import mujoco
    if not hasattr(viewer, "set_texts"):
        return
    rows = lw.status()
    if slow:
        rows.append(("", "slower than real time"))
    keys = "Up/Down  speed -/+0.05 m/s\nSpace  pause\nR / Backspace  reset"
    viewer.set_texts([
        (mujoco.mjtFontScale.mjFONTSCALE_150, mujoco.mjtGridPos.mjGRID_TOPLEFT,
         "\n".join(t for t, _ in rows), "\n".join(v for _, v in rows)),
        (mujoco.mjtFontScale.mjFONTSCALE_100, mujoco.mjtGridPos.mjGRID_BOTTOMLEFT, keys, ""),
    ])


def run_viewer(lw: LiveWalker, viewer, *, fps: float = 60.0, text_hz: float = 10.0) -> None:
    """The real-time loop: step the walker to keep up with the wall clock, sync the viewer at
    ``fps``, refresh the overlay at ``text_hz``; until the window closes."""
    _setup_view(viewer, lw)
    frame = 1.0 / fps
    wall0, sim0 = time.perf_counter(), lw.time
    next_text = 0.0
    slow = False
    while viewer.is_running():
        now = time.perf_counter()
        if lw.apply_pending():
            wall0, sim0 = now, lw.time
        if lw.paused or lw.fell is not None:
            wall0, sim0 = now, lw.time
        else:
            due = sim0 + (now - wall0)
            budget = now + 0.8 * frame
            while lw.time < due and time.perf_counter() < budget:
                if lw.tick() is not None:
                    break
            slow = lw.time < due - 0.1
            if slow:                                   # cannot keep up: do not pile up a backlog
                wall0, sim0 = time.perf_counter(), lw.time
        if now >= next_text:
            _set_texts(viewer, lw, slow)
            next_text = now + 1.0 / text_hz
        viewer.sync()
        # The viewer's own Backspace resets MjData behind our back: reset the controller too.
        if lw.data.time < lw.time - 1e-3:
            lw.reset()
            wall0, sim0 = time.perf_counter(), lw.time
        time.sleep(max(0.0, now + frame - time.perf_counter()))


def main(args) -> int:
    """``reflexlib view``: ``args.modulator`` (CSV path or None), ``args.speed`` (m/s),
    ``args.setup`` (a setup name). Returns 0 when the window is closed, 1 without a display."""
    from ..modulator.pwls import Modulator
    setup = Setup.named(getattr(args, "setup", "normal") or "normal")
    path = getattr(args, "modulator", None)
    modulator = Modulator.read_csv(path) if path else None
    speed = float(getattr(args, "speed", 1.25))
    problem = _no_display()
    if problem is None:
        lw = LiveWalker(modulator, setup=setup, speed=speed)
        try:
            viewer = _launch(lw.model, lw.data, lw.key)
        except Exception as e:                    # noqa: BLE001 - any failure to open a window
            problem = f"the viewer could not open ({e})"
    if problem is not None:
        print(f"reflexlib view: {problem}, so the interactive viewer cannot run.\n"
              + _video_hint(args), file=sys.stderr)
        return 1
    print("reflexlib view: Up/Down change the commanded speed by 0.05 m/s, Space pauses, "
          "R or Backspace resets; close the window to quit.")
    with viewer:
        run_viewer(lw, viewer)
    return 0
