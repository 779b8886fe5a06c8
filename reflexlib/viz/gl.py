"""The OpenGL backend of off-screen rendering: chosen once per process, with a clear error.

``gl_backend()`` is the backend in use ("egl", "osmesa", or the user's ``MUJOCO_GL``); it raises
:class:`RenderUnavailable` (a ``RuntimeError``) naming the backends tried and the Debian packages
to install when no GL context can be made. :func:`renderer` is a ``mujoco.Renderer`` on it.
Importing this module needs no GL, and it imports MuJoCo's rendering only when asked (MuJoCo
picks its GL context class when first imported: see :func:`_activate`).
"""
from __future__ import annotations

import os
import subprocess
import sys
from contextlib import contextmanager

__all__ = ["RenderUnavailable", "gl_backend", "renderer", "PACKAGES", "AUTO_BACKENDS"]

#: Debian packages that make each headless backend work.
PACKAGES = {
    "egl": "libegl1 libegl-mesa0 libgl1-mesa-dri libgbm1 libopengl0",
    "osmesa": "libosmesa6",
}
#: Backends tried, in order, when MUJOCO_GL is not set.
AUTO_BACKENDS = ("egl", "osmesa")


class RenderUnavailable(RuntimeError):
    """No OpenGL context could be made for off-screen rendering."""


def _help() -> str:
    return ("Install a headless OpenGL backend, e.g. on Debian/Ubuntu "
            f"`apt-get install -y {PACKAGES['egl']}` (MUJOCO_GL=egl, Mesa on the CPU or a GPU) "
            f"or `apt-get install -y {PACKAGES['osmesa']}` (MUJOCO_GL=osmesa, software), "
            "or set MUJOCO_GL to a backend that works here.")


# ---- choosing the GL backend ---------------------------------------------------------------------
_PROBE = r"""
import mujoco
m = mujoco.MjModel.from_xml_string(
    "<mujoco><worldbody><light pos='0 0 1'/><geom type='sphere' size='0.1'/></worldbody></mujoco>")
d = mujoco.MjData(m)
mujoco.mj_forward(m, d)
with mujoco.Renderer(m, 8, 8) as r:
    r.update_scene(d)
    img = r.render()
print("ok", img.shape)
"""

_state: dict = {"backend": None, "error": None}


def _probe(backend: str, user_platform: str | None) -> str | None:
    """Try ``backend`` in a fresh interpreter (PyOpenGL binds one platform per process, so a
    failed attempt here cannot spoil the next). Returns None if it rendered, else the reason."""
    env = dict(os.environ, MUJOCO_GL=backend)
    if user_platform is None:
        env.pop("PYOPENGL_PLATFORM", None)
    try:
        p = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True,
                           text=True, timeout=120)
    except (OSError, subprocess.TimeoutExpired) as e:
        return f"probe failed: {e}"
    if p.returncode == 0 and "ok" in p.stdout:
        return None
    lines = [ln.strip() for ln in (p.stderr or p.stdout).splitlines() if ln.strip()]
    return lines[-1] if lines else f"exit code {p.returncode}"


def _activate(backend: str) -> None:
    """Make ``mujoco.Renderer`` in this process use ``backend``.

    MuJoCo picks its GL context class when it is first imported, from MUJOCO_GL; if that happened
    before the choice was made here, swap the class (possible while PyOpenGL has not bound a
    different platform)."""
    try:
        from mujoco.rendering.classic import gl_context as glc
    except ImportError:                                    # older layouts
        import mujoco.gl_context as glc
    import mujoco
    os.environ["MUJOCO_GL"] = backend                     # for child processes
    if getattr(glc, "_MUJOCO_GL", None) == backend and getattr(glc, "GLContext", None):
        return
    try:
        if backend == "egl":
            from mujoco.egl import GLContext
        elif backend == "osmesa":
            from mujoco.osmesa import GLContext
        else:
            from mujoco.glfw import GLContext
    except (ImportError, RuntimeError, OSError, AttributeError) as e:
        raise RenderUnavailable(
            f"MUJOCO_GL={backend} works in a fresh Python, but this process cannot switch to it "
            f"({type(e).__name__}: {e}); set MUJOCO_GL={backend} before starting Python.") from e
    glc.GLContext = GLContext
    mujoco.GLContext = GLContext


def gl_backend(*, refresh: bool = False) -> str:
    """The OpenGL backend for off-screen rendering, chosen once per process.

    A non-empty ``MUJOCO_GL`` is the user's choice and is the only one tried; otherwise EGL, then
    OSMesa. Each is tried by rendering a tiny scene in a subprocess (about a second, once). Raises
    :class:`RenderUnavailable` naming the backends tried, why they failed, and what to install.
    """
    if not refresh:
        if _state["backend"]:
            return _state["backend"]
        if _state["error"]:
            raise RenderUnavailable(_state["error"])
    _state["backend"] = _state["error"] = None
    user = os.environ.get("MUJOCO_GL", "").strip().lower()
    if user in ("disable", "disabled", "off", "false", "0"):
        _state["error"] = f"rendering is disabled (MUJOCO_GL={user}). " + _help()
        raise RenderUnavailable(_state["error"])
    candidates = (user,) if user else AUTO_BACKENDS
    user_platform = os.environ.get("PYOPENGL_PLATFORM") or None
    if not user and user_platform and user_platform.lower() in AUTO_BACKENDS:
        # PyOpenGL is already bound to one of them (e.g. mujoco.egl was imported): keep it.
        candidates = (user_platform.lower(),)
    failures = []
    for b in candidates:
        why = _probe(b, user_platform)
        if why is None:
            _activate(b)
            _state["backend"] = b
            return b
        failures.append(f"MUJOCO_GL={b}: {why}")
    tried = ", ".join(candidates)
    origin = (f"tried MUJOCO_GL={user}, as set in the environment" if user
              else f"MUJOCO_GL is unset; tried {tried}")
    _state["error"] = (f"no OpenGL context for off-screen rendering ({origin}): "
                       + "; ".join(failures) + ". " + _help())
    raise RenderUnavailable(_state["error"])


@contextmanager
def renderer(model, height: int, width: int, *, shadows: bool = True, reflection: bool = True):
    """A ``mujoco.Renderer`` (closed afterwards), the model's offscreen buffer grown if needed."""
    backend = gl_backend()
    import mujoco
    height, width = int(height), int(width)
    if height < 1 or width < 1:
        raise ValueError(f"image size must be positive, got {width}x{height}")
    g = model.vis.global_
    g.offwidth, g.offheight = max(g.offwidth, width), max(g.offheight, height)
    try:
        r = mujoco.Renderer(model, height, width)
    except Exception as e:              # noqa: BLE001 - any failure to make a context
        raise RenderUnavailable(f"could not create a GL context with MUJOCO_GL={backend}: "
                                f"{type(e).__name__}: {e}. " + _help()) from e
    with r:
        r.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = bool(shadows)
        r.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = bool(reflection)
        yield r
