"""Backend choice, in fresh processes: honour MUJOCO_GL, else EGL then OSMesa, else a clear error."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from exobench.render.backend import probe


def _python(code: str, **env: str) -> subprocess.CompletedProcess:
    environ = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")}
    environ.update(env)
    return subprocess.run(
        [sys.executable, "-c", code], env=environ, capture_output=True, text=True, timeout=120
    )


def test_unset_mujoco_gl_picks_egl_first_and_exports_it():
    out = _python(
        "import os, exobench; env = exobench.make('cheetah-run', size=16); env.reset(seed=0);"
        "print(os.environ['MUJOCO_GL'], env.provenance()['renderer']['mujoco_gl'])"
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["egl", "egl"]


@pytest.mark.parametrize("backend", ["egl", "osmesa"])
def test_requested_backend_is_honoured_and_renders(backend):
    assert probe(backend) is None, f"{backend} does not render here: run `make system-deps` as root"
    out = _python(
        "import exobench; env = exobench.make('cheetah-run', size=16); obs, _ = env.reset(seed=0);"
        "print(env.provenance()['renderer']['mujoco_gl'], int(obs['pixels'].std() > 0))",
        MUJOCO_GL=backend,
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == [backend, "1"]


def test_no_working_backend_names_the_packages():
    out = _python(
        "import exobench.render.backend as b; b.CANDIDATES = ('nope',);"
        "from exobench.cli.main import main;"
        "main(['render', '--steps', '1', '--size', '16', '--out', '/tmp/x.mp4'])"
    )
    assert out.returncode == 2
    message = out.stderr.strip().splitlines()
    assert len(message) == 1 and message[0].startswith("error: no offscreen OpenGL backend works")
    assert "libegl1 libegl-mesa0 libgl1-mesa-dri libopengl0" in message[0] and "libosmesa6" in message[0]


def test_mujoco_and_dm_control_imported_first_still_render_offscreen():
    out = _python(
        "import mujoco, dm_control.suite, exobench; env = exobench.make('cheetah-run', size=16);"
        "obs, _ = env.reset(seed=0);"
        "print(env.provenance()['renderer']['mujoco_gl'], int(obs['pixels'].std() > 0))"
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["egl", "1"]


def test_pyopengl_imported_first_is_a_clear_error():
    out = _python("import OpenGL.GL, exobench; exobench.make('cheetah-run', size=16)")
    assert out.returncode != 0
    assert "PyOpenGL was imported before exobench chose the egl backend" in out.stderr
