"""Headless pictures and videos of gait traces: frames, Fig 7 snapshot strips, MP4/GIF videos.

A trace (``GaitResult.trace``, columns :data:`reflexlib.physics.trace.TRACE_COLUMNS`) holds the full qpos
of every control step in :data:`reflexlib.physics.trace.QPOS_COLUMNS`, so a frame is: set ``qpos`` from a
row, ``mj_forward``, render. Nothing here steps the simulation.

Public API
----------
``gl_backend()``
    The OpenGL backend in use (:mod:`reflexlib.viz.gl`, which chooses it); raises
    :class:`RenderUnavailable` when no GL context can be made. Importing this module needs no GL.
``render_frames(trace, times, ...)``
    RGB frames (``uint8``, ``(height, width, 3)``) at the trace rows nearest ``times``.
``snapshot_strip(trace, every=0.25, start=None, n=8, ...)``
    One Fig 7 image: ``n`` poses ``every`` seconds apart. ``mode="overlay"`` (default) is a
    chronophotograph: one render, fixed side camera, all poses in the same 3-D scene, older poses
    faded, so a faster gait spreads further; its scale (pixels per metre) depends only on
    ``height`` and ``extent``, so strips of different speeds stack to a comparable figure
    (:func:`stack_images`). ``mode="tile"`` puts tracking-camera frames side by side.
``write_video(path, trace, fps=30, speedup=1.0, overlay=True, ...)``
    MP4 (libx264 through imageio-ffmpeg, streamed) or GIF (Pillow) by the file suffix, with time,
    target speed and measured speed (last complete stride; a 1 s running mean of v_x before the
    first one, see :func:`measured_speed`) written on the frames. Returns the frames written.
``save_image(path, img)``, ``stack_images(images, labels=None)``, ``measured_speed(trace)``,
``nearest_rows(trace, times)``.

Rendering cost on this project's machines (2 cores, Mesa llvmpipe through EGL or OSMesa, no
GPU, other jobs running): about 0.07 s a 640x360 frame without shadows and floor reflection,
0.15-0.2 s with both (the default); ``shadows=False, reflection=False`` makes long videos faster.
The renders make the model's world light follow the walker (the model's sun sits at x = 0 and
casts shadows only a few metres around it).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..analysis import gait_cycles
from .gl import RenderUnavailable, gl_backend, renderer
from ..physics.model import build_model
from ..physics.trace import QPOS_COLUMNS

__all__ = ["RenderUnavailable", "gl_backend", "render_frames", "snapshot_strip", "stack_images",
           "save_image", "write_video", "measured_speed", "nearest_rows", "draw_text"]

VIDEO_SUFFIXES = (".mp4", ".m4v", ".mov", ".mkv")


# ---- traces -------------------------------------------------------------------------------------
def _qpos(trace) -> np.ndarray:
    missing = [c for c in QPOS_COLUMNS if c not in trace.columns]
    if missing or "time" not in trace.columns:
        if "time" not in trace.columns:
            missing = missing + ["time"]
        raise ValueError(f"trace lacks columns {missing} (expected reflexlib.physics.trace.TRACE_COLUMNS)")
    if len(trace) == 0:
        raise ValueError("trace is empty")
    return trace[list(QPOS_COLUMNS)].to_numpy(dtype=float)


def nearest_rows(trace, times) -> np.ndarray:
    """Positional rows of ``trace`` whose ``time`` is nearest each of ``times``."""
    t = trace["time"].to_numpy(dtype=float)
    q = np.atleast_1d(np.asarray(times, dtype=float))
    if len(t) == 0:
        raise ValueError("trace is empty")
    if not np.isfinite(q).all():
        raise ValueError("times must be finite")
    i = np.clip(np.searchsorted(t, q), 1, max(len(t) - 1, 1))
    if len(t) == 1:
        return np.zeros(len(q), dtype=int)
    left = t[i - 1]
    return np.where(np.abs(q - left) <= np.abs(t[i] - q), i - 1, i).astype(int)


def _set_pose(model, data, qpos) -> None:
    import mujoco
    data.qpos[:] = qpos
    data.qvel[:] = 0.0
    mujoco.mj_forward(model, data)


def measured_speed(trace, *, leg: str = "r", window: float = 1.0) -> np.ndarray:
    """The walking speed a viewer would measure, per trace row (m/s).

    Stride-averaged: from the end of each complete gait cycle of ``leg`` (heel strike to heel
    strike, :func:`reflexlib.analysis.gait_cycles`) on, Δx/Δt over that cycle. Before the first
    complete cycle, the mean v_x over the preceding ``window`` seconds.
    """
    t = trace["time"].to_numpy(dtype=float)
    x = trace["x"].to_numpy(dtype=float)
    vx = trace["vx"].to_numpy(dtype=float)
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.005
    k = max(1, int(round(window / dt)))
    c = np.concatenate([[0.0], np.cumsum(vx)])
    idx = np.arange(len(vx))
    lo = np.maximum(0, idx + 1 - k)
    out = (c[idx + 1] - c[lo]) / (idx + 1 - lo)
    if f"stance_{leg}" in trace.columns:
        for a, b in gait_cycles(trace, leg)[["start", "end"]].itertuples(index=False):
            if t[b] > t[a]:
                out[b:] = (x[b] - x[a]) / (t[b] - t[a])
    return out


# ---- frames -------------------------------------------------------------------------------------
def _camera(model, camera):
    import mujoco
    if isinstance(camera, mujoco.MjvCamera):
        return camera
    if isinstance(camera, str):
        cid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if cid < 0:
            raise ValueError(f"no camera {camera!r} in the model")
        return cid
    return int(camera)


def _model(body):
    """The body's model for rendering: world lights follow the walker (the model's sun sits at
    x = 0, and its shadow map covers only a few metres around it)."""
    import mujoco
    m = build_model(body)
    for i in range(m.nlight):
        if m.light_bodyid[i] == 0 and m.light_mode[i] == mujoco.mjtCamLight.mjCAMLIGHT_FIXED:
            m.light_mode[i] = mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM
    return m


def render_frames(trace, times, *, body="normal", width: int = 640, height: int = 360,
                  camera="side", shadows: bool = True, reflection: bool = True) -> list[np.ndarray]:
    """RGB frames (``uint8`` arrays ``(height, width, 3)``) of ``trace`` at the rows nearest
    ``times`` (s, trace time), rendered with ``camera`` (a model camera name, id, or an
    ``mujoco.MjvCamera``). ``body`` must be the body the trace was walked with."""
    import mujoco
    q = _qpos(trace)
    rows = nearest_rows(trace, times)
    m = _model(body)
    d = mujoco.MjData(m)
    cam = _camera(m, camera)
    frames = []
    with renderer(m, height, width, shadows=shadows, reflection=reflection) as r:
        for i in rows:
            _set_pose(m, d, q[i])
            r.update_scene(d, cam)
            frames.append(r.render().copy())
    return frames


# ---- text ---------------------------------------------------------------------------------------
def _font(size: int):
    from PIL import ImageFont
    try:
        return ImageFont.load_default(size=size)
    except TypeError:                  # Pillow < 10.1: fixed-size bitmap font
        return ImageFont.load_default()


def draw_text(img: np.ndarray, lines, *, size: int | None = None, corner: str = "topleft",
              box: bool = True) -> np.ndarray:
    """A copy of ``img`` with ``lines`` of text in a corner, on a translucent dark box."""
    from PIL import Image, ImageDraw
    if isinstance(lines, str):
        lines = [lines]
    h, w = img.shape[:2]
    size = size or max(10, int(round(h / 22)))
    font = _font(size)
    base = Image.fromarray(np.ascontiguousarray(img[..., :3])).convert("RGBA")
    layer = Image.new("RGBA", base.size, (0, 0, 0, 0))
    dr = ImageDraw.Draw(layer)
    text = "\n".join(lines)
    spacing = max(2, size // 4)
    l, t, r, b = dr.multiline_textbbox((0, 0), text, font=font, spacing=spacing)
    pad = max(3, size // 3)
    bw, bh = r - l + 2 * pad, b - t + 2 * pad
    x0 = pad if "left" in corner else w - bw - pad
    y0 = pad if "top" in corner else h - bh - pad
    if box:
        dr.rectangle([x0, y0, x0 + bw, y0 + bh], fill=(0, 0, 0, 140))
        color = (255, 255, 255, 255)
    else:
        color = (20, 20, 20, 255)
    dr.multiline_text((x0 + pad - l, y0 + pad - t), text, font=font, fill=color, spacing=spacing)
    return np.asarray(Image.alpha_composite(base, layer).convert("RGB"))


# ---- Fig 7: snapshot strips ----------------------------------------------------------------------
def _strip_times(trace, every: float, start, n: int) -> np.ndarray:
    t = trace["time"].to_numpy(dtype=float)
    span = every * (n - 1)
    if start is None:
        # the last right heel strike that leaves room for n poses (a generated gait is steady at
        # its end), else the end of the trace minus the span
        latest = t[-1] - span
        start = max(t[0], latest)
        if "stance_r" in trace.columns:
            st = trace["stance_r"].to_numpy() > 0.5
            strikes = t[1:][np.diff(st.astype(int)) == 1]
            ok = strikes[strikes <= latest + 1e-9]
            if len(ok):
                start = float(ok[-1])
    return float(start) + every * np.arange(n)


def snapshot_strip(trace, *, every: float = 0.25, start: float | None = None, n: int = 8,
                   body="normal", height: int = 360, mode: str = "overlay", extent: float = 2.3,
                   fade: float = 0.7, margin: float = 0.6, tendons: bool = False,
                   tile_width: int | None = None, shadows: bool = True,
                   label: str | None = None, camera="side") -> np.ndarray:
    """Fig 7: ``n`` poses of ``trace`` ``every`` seconds apart from ``start`` in one image.

    ``start=None`` takes the last right heel strike that leaves room for the ``n`` poses (the end
    of a generated gait is its steady part), so strips of different speeds start at the same
    gait phase. ``mode="overlay"``: a fixed side camera (narrow 20° field of view, so little
    perspective) sees ``extent`` metres vertically at the walking plane; the width is what the
    poses need plus ``margin`` m either side; older poses are made translucent (opacity down to
    1 − ``fade`` for the first) and later ones drawn in front; attachment sites and (unless
    ``tendons``) the muscle paths are hidden for clean silhouettes. ``mode="tile"``: each pose
    from the tracking ``camera``, ``tile_width`` px wide (default 0.6 × height), side by side
    with thin gaps.
    ``label`` (e.g. "1.25 m/s") is written in the top-left corner.
    """
    import mujoco
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n}")
    if not every > 0:
        raise ValueError(f"every must be > 0 s, got {every}")
    q = _qpos(trace)
    rows = nearest_rows(trace, _strip_times(trace, every, start, n))
    if mode == "tile":
        tw = tile_width or int(round(0.6 * height / 2)) * 2
        frames = render_frames(trace, trace["time"].to_numpy(float)[rows], body=body, width=tw,
                               height=height, camera=camera, shadows=shadows)
        gap = np.full((height, max(2, height // 120), 3), 255, np.uint8)
        parts = []
        for i, f in enumerate(frames):
            parts += [gap, f] if i else [f]
        img = np.concatenate(parts, axis=1)
    elif mode == "overlay":
        m = _model(body)
        d = mujoco.MjData(m)
        xs = q[rows, 0]
        x0, x1 = float(xs.min()) - margin, float(xs.max()) + margin
        fovy = 20.0
        m.vis.global_.fovy = fovy
        width = int(round(height * (x1 - x0) / extent / 2)) * 2
        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        cam.lookat[:] = [(x0 + x1) / 2, 0.0, 0.42 * extent]
        cam.azimuth, cam.elevation = 90.0, -4.0
        cam.distance = extent / 2 / math.tan(math.radians(fovy / 2))
        for j in range(m.nlight):            # the sun over the middle of the strip
            if m.light_bodyid[j] == 0:
                m.light_mode[j] = mujoco.mjtCamLight.mjCAMLIGHT_FIXED
                m.light_pos[j, 0] = (x0 + x1) / 2
        opt = mujoco.MjvOption()
        opt.sitegroup[:] = 0                 # hide the attachment sites: cleaner silhouettes
        if not tendons:
            opt.tendongroup[:] = 0
        pert = mujoco.MjvPerturb()
        with renderer(m, height, width, shadows=shadows) as r:
            scn = r.scene
            for k, i in enumerate(rows):
                _set_pose(m, d, q[i])
                n0 = scn.ngeom
                if k == 0:
                    r.update_scene(d, cam, scene_option=opt)
                    n0 = 0
                else:
                    mujoco.mjv_addGeoms(m, d, opt, pert, mujoco.mjtCatBit.mjCAT_DYNAMIC, scn)
                f = fade * (n - 1 - k) / (n - 1) if n > 1 else 0.0
                for j in range(n0, scn.ngeom):
                    g = scn.geoms[j]
                    if g.category != mujoco.mjtCatBit.mjCAT_DYNAMIC:
                        continue
                    g.pos[1] -= 0.004 * k       # later poses a hair nearer: no z-fighting
                    g.rgba[3] *= 1 - f
            img = r.render().copy()
    else:
        raise ValueError(f"mode must be 'overlay' or 'tile', got {mode!r}")
    if label:
        img = draw_text(img, [label], size=max(12, height // 16))
    return img


def stack_images(images, labels=None, *, gap: int = 4, background: int = 255) -> np.ndarray:
    """Images one above the other (left-aligned, narrower ones padded), optional labels written
    in their top-left corners: e.g. one :func:`snapshot_strip` per speed for Fig 7."""
    images = [np.asarray(a, dtype=np.uint8)[..., :3] for a in images]
    if not images:
        raise ValueError("no images to stack")
    if labels is not None:
        if len(labels) != len(images):
            raise ValueError("labels and images differ in number")
        images = [draw_text(a, [str(lb)], size=max(12, a.shape[0] // 16)) if lb else a
                  for a, lb in zip(images, labels)]
    w = max(a.shape[1] for a in images)
    out = []
    for k, a in enumerate(images):
        if k:
            out.append(np.full((gap, w, 3), background, np.uint8))
        pad = np.full((a.shape[0], w - a.shape[1], 3), background, np.uint8)
        out.append(np.concatenate([a, pad], axis=1))
    return np.concatenate(out, axis=0)


def save_image(path, img) -> Path:
    """Write an RGB image (PNG, JPEG, ... by suffix); creates the directory. Returns the path."""
    import imageio.v3 as iio
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    iio.imwrite(path, np.asarray(img, dtype=np.uint8))
    return path


# ---- videos -------------------------------------------------------------------------------------
def _mp4_writer(path: Path, width: int, height: int, fps: float):
    import imageio_ffmpeg
    if width % 2 or height % 2:
        raise ValueError(f"MP4 (yuv420p) needs an even width and height, got {width}x{height}")
    w = imageio_ffmpeg.write_frames(str(path), (width, height), fps=fps, codec="libx264",
                                    pix_fmt_out="yuv420p", macro_block_size=2, quality=7,
                                    ffmpeg_log_level="error")
    w.send(None)
    return w


def write_video(path, trace, *, fps: float = 30, speedup: float = 1.0, overlay: bool = True,
                body="normal", width: int = 640, height: int = 360, camera="side",
                start: float | None = None, end: float | None = None, shadows: bool = True,
                reflection: bool = True, label: str | None = None) -> int:
    """Render ``trace`` to a video at ``path``: ``.mp4``/``.m4v``/``.mov``/``.mkv`` (libx264,
    frames streamed to ffmpeg, so long videos need little memory) or ``.gif`` (Pillow; frames held
    in memory; GIF stores delays in 1/100 s, and Pillow merges identical consecutive frames).

    Frame k shows trace time ``start + k · speedup / fps`` (``start``/``end`` default to, and are
    clipped to, the trace's first and last time; ``(end − start) · fps / speedup`` frames, at
    least one). With ``overlay``, the
    time, the target speed and the measured speed (:func:`measured_speed`) are written on each
    frame, plus ``label`` if given. Returns the number of frames written.
    """
    import mujoco
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in VIDEO_SUFFIXES + (".gif",):
        raise ValueError(f"video suffix must be one of {VIDEO_SUFFIXES + ('.gif',)}, "
                         f"got {path.name!r}")
    if not (fps > 0 and speedup > 0):
        raise ValueError(f"fps and speedup must be > 0, got fps={fps}, speedup={speedup}")
    q = _qpos(trace)
    t = trace["time"].to_numpy(dtype=float)
    t0 = float(t[0]) if start is None else max(float(start), float(t[0]))
    t1 = float(t[-1]) if end is None else min(float(end), float(t[-1]))
    if not t1 >= t0:
        raise ValueError(f"end ({t1}) must not be before start ({t0})")
    n = max(1, int(round((t1 - t0) * fps / speedup)))
    times = t0 + np.arange(n) * speedup / fps
    rows = nearest_rows(trace, times)
    if overlay:
        target = trace["target"].to_numpy(float) if "target" in trace.columns else None
        speed = measured_speed(trace)
    m = _model(body)
    d = mujoco.MjData(m)
    cam = _camera(m, camera)
    path.parent.mkdir(parents=True, exist_ok=True)
    gif_frames = []
    writer = _mp4_writer(path, width, height, fps) if suffix != ".gif" else None
    written = 0
    try:
        with renderer(m, height, width, shadows=shadows, reflection=reflection) as r:
            for k, i in enumerate(rows):
                _set_pose(m, d, q[i])
                r.update_scene(d, cam)
                img = r.render()
                if overlay:
                    lines = ([label] if label else []) + [f"t = {times[k]:6.2f} s"]
                    if target is not None:
                        lines.append(f"target {target[i]:.3f} m/s")
                    lines.append(f"speed  {speed[i]:.3f} m/s")
                    if speedup != 1:
                        lines.append(f"{speedup:g}x")
                    img = draw_text(img, lines)
                if writer is not None:
                    writer.send(np.ascontiguousarray(img))
                else:
                    gif_frames.append(np.array(img))
                written += 1
    finally:
        if writer is not None:
            writer.close()
    if gif_frames:
        from PIL import Image
        ims = [Image.fromarray(f) for f in gif_frames]
        ims[0].save(path, save_all=True, append_images=ims[1:], duration=max(20, round(1000 / fps)),
                    loop=0, optimize=False)
    return written
