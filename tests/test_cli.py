"""The command line as a user runs it: help, listings, rendering to files, one-line errors."""

from __future__ import annotations

import json
import subprocess
import sys

import cv2
import pytest


def exobench(*args: str, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "exobench.cli.main", *args],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=cwd,
    )


def test_help_lists_commands():
    out = exobench("--help")
    assert out.returncode == 0
    for command in ("envs", "distractors", "render", "demo"):
        assert command in out.stdout


def test_listings():
    out = exobench("distractors")
    assert out.returncode == 0
    assert "multi-agent-grid" in out.stdout and "hard-exo" in out.stdout
    out = exobench("envs", "--all")
    assert out.returncode == 0 and "exobench/walker-walk-hard-grid-v0" in out.stdout


def test_render_writes_mp4_png_and_provenance(tmp_path):
    clip = tmp_path / "clip.mp4"
    out = exobench("render", "-d", "hard-video", "--steps", "8", "--size", "32", "--out", str(clip))
    assert out.returncode == 0, out.stderr
    capture = cv2.VideoCapture(str(clip))
    assert int(capture.get(cv2.CAP_PROP_FRAME_COUNT)) == 9
    assert cv2.imread(str(clip.with_suffix(".png"))) is not None
    meta = json.loads(clip.with_suffix(".json").read_text())
    assert meta["distractor"]["kind"] == "background-video-episode" and meta["steps"] == 8
    assert meta["assets"][0]["licence"]


def test_demo_renders_every_variant(tmp_path):
    out = exobench("demo", "--steps", "3", "--size", "24", "--out", str(tmp_path / "d"))
    assert out.returncode == 0, out.stderr
    meta = json.loads((tmp_path / "d" / "provenance.json").read_text())
    from exobench.envs import VARIANTS

    assert len(meta) == len(VARIANTS) and meta["hard-grid"]["distractor"]["kind"] == "multi-agent-grid"
    assert meta["shift-hard"]["distractor"]["params"]["camera"]["scale"] == 0.3
    assert cv2.imread(str(tmp_path / "d" / "kinds.png")).shape[0] > len(VARIANTS) * 24


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("render", "--task", "cheetah-fly"), "error: unknown task 'cheetah-fly'"),
        (("render", "-d", "video"), "error: unknown distractor 'video'"),
        (("render", "--size", "3"), "error: frame height 3 cannot be rendered"),
        (("render", "--profile", "ultra"), "Invalid value for '--profile'"),
    ],
)
def test_bad_input_exits_2_with_one_line(args, message, tmp_path):
    out = exobench(*args, "--out", str(tmp_path / "x.mp4"))
    assert out.returncode == 2
    assert message in out.stderr
    assert "Traceback" not in out.stderr
    assert not (tmp_path / "x.mp4").exists()
