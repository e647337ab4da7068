"""Choose the offscreen OpenGL backend before MuJoCo or dm_control are imported.

MuJoCo reads ``MUJOCO_GL`` once, when it is first imported. With the variable
unset it picks GLFW, which fails without a display, so exobench decides first:
``MUJOCO_GL`` when the user set it, else EGL, else OSMesa, each checked by
rendering one frame in a child process (a failed GL load can abort a process).
The choice is written back to ``os.environ`` so that worker processes inherit it
and skip the check.
"""

from __future__ import annotations

import os
import subprocess
import sys

from exobench.errors import RenderBackendError

CANDIDATES = ("egl", "osmesa")
DEBIAN_PACKAGES = {
    "egl": "libegl1 libegl-mesa0 libgl1-mesa-dri libopengl0",
    "osmesa": "libosmesa6",
}
_PROBE = """
import mujoco, numpy
m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom size=".1"/></worldbody></mujoco>')
r = mujoco.Renderer(m, 8, 8)
d = mujoco.MjData(m)
r.update_scene(d)
assert r.render().shape == (8, 8, 3)
"""

_chosen: str | None = None


def _pyopengl_platform(backend: str) -> str | None:
    return {"egl": "egl", "osmesa": "osmesa"}.get(backend)


def probe(backend: str, timeout: float = 60.0) -> str | None:
    """Render one frame with ``backend`` in a child process; return None or the error."""
    env = dict(os.environ, MUJOCO_GL=backend)
    platform = _pyopengl_platform(backend)
    if platform:
        env["PYOPENGL_PLATFORM"] = platform
    try:
        out = subprocess.run(
            [sys.executable, "-c", _PROBE],
            env=env,
            capture_output=True,
            text=True,
            timeout=timeout,
        )
    except subprocess.TimeoutExpired:
        return f"timed out after {timeout:.0f}s"
    if out.returncode == 0:
        return None
    lines = [ln for ln in out.stderr.strip().splitlines() if ln.strip()]
    return lines[-1] if lines else f"exit code {out.returncode}"


def ensure_backend() -> str:
    """Return the GL backend in use, choosing and exporting one on first call.

    Raises:
        RenderBackendError: when no backend works; the message names the
            Debian packages that provide EGL and OSMesa.
    """
    global _chosen
    if _chosen is not None:
        return _chosen
    requested = os.environ.get("MUJOCO_GL", "").strip().lower()
    if requested:
        _chosen = requested
        platform = _pyopengl_platform(requested)
        if platform:
            os.environ.setdefault("PYOPENGL_PLATFORM", platform)
        return _chosen
    failures = []
    for backend in CANDIDATES:
        error = probe(backend)
        if error is None:
            _check_pyopengl(backend)
            os.environ["MUJOCO_GL"] = backend
            os.environ["PYOPENGL_PLATFORM"] = _pyopengl_platform(backend) or backend
            _chosen = backend
            return backend
        failures.append(f"{backend}: {error}")
    packages = "; ".join(f"{k.upper()}: {v}" for k, v in DEBIAN_PACKAGES.items())
    raise RenderBackendError(
        "no offscreen OpenGL backend works (" + " | ".join(failures) + "). "
        f"Install one (on Debian/Ubuntu, apt-get install ... {packages}) "
        "or set MUJOCO_GL to a backend that works here."
    )


def _check_pyopengl(backend: str) -> None:
    """PyOpenGL fixes its platform when first imported: it must not be imported with another one.

    MuJoCo itself may be imported before exobench (it only loads GLFW then); the
    renderer takes the chosen backend's GLContext class directly.
    """
    if "OpenGL" in sys.modules and os.environ.get("PYOPENGL_PLATFORM", "") != _pyopengl_platform(backend):
        raise RenderBackendError(
            f"PyOpenGL was imported before exobench chose the {backend} backend, "
            f"so it cannot render offscreen. Set MUJOCO_GL={backend} PYOPENGL_PLATFORM={backend} "
            "in the environment, or import exobench (and render once) before anything that imports OpenGL."
        )


def gl_context_class(backend: str):
    """MuJoCo's GLContext for ``backend`` (``mujoco.GLContext`` follows MUJOCO_GL at its import)."""
    if backend == "egl":
        from mujoco.egl import GLContext
    elif backend == "osmesa":
        from mujoco.osmesa import GLContext
    else:
        from mujoco import GLContext
    return GLContext


def backend_info() -> dict[str, str]:
    """The backend and the OpenGL renderer string, for dataset metadata."""
    backend = ensure_backend()
    info = {"mujoco_gl": backend}
    try:
        from OpenGL import GL

        renderer = GL.glGetString(GL.GL_RENDERER)
        version = GL.glGetString(GL.GL_VERSION)
        if renderer:
            info["gl_renderer"] = renderer.decode()
        if version:
            info["gl_version"] = version.decode()
    except Exception:
        pass
    return info
