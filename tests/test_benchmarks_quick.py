"""Every benchmark's ``--quick`` mode runs as a user runs it and writes its JSON and markdown results."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BENCHMARKS = ["bench_distractors", "bench_generate", "bench_peer"]


@pytest.mark.parametrize("name", BENCHMARKS)
def test_quick_benchmark_writes_its_results(name, tmp_path):
    out = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / f"{name}.py"), "--quick", "--results", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=240,
        cwd=ROOT,
    )
    assert out.returncode == 0, out.stderr[-3000:]
    record = json.loads((tmp_path / f"{name}-quick.json").read_text())
    assert record["benchmark"] == name and record["args"]["quick"] is True
    assert record["machine"]["cores"] >= 1 and record["machine"]["gl"]["mujoco_gl"] in ("egl", "osmesa")
    assert record["machine"]["cpu"]
    markdown = (tmp_path / f"{name}-quick.md").read_text()
    assert "| loop | frames/s" in markdown and "Machine:" in markdown
    if name == "bench_generate":
        assert record["scaling"] > 0
        if "ray_ratio" in record:  # Ray installed: the two backends were measured side by side
            assert record["ray_ratio"] > 0 and record["ray_median"]["startup_s"] > 0
    if name == "bench_peer":
        assert record["exobench_fps"] > 0
        if record["dcs"]["runs"]:
            assert record["ratio"] > 0 and record["background_change_at_step_20"]["dcs"] > 0
        else:
            assert record["dcs"]["reason"]


def test_quick_loader_benchmark_writes_its_results(tmp_path):
    out = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "bench_loader.py"), "--quick", "--results", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=240,
        cwd=ROOT,
    )
    assert out.returncode == 0, out.stderr[-3000:]
    record = json.loads((tmp_path / "bench_loader-quick.json").read_text())
    assert [r["encoder"] for r in record["loader"]] == ["quick", "paper"]
    assert all(r["ratio"] > 0 for r in record["loader"])
    assert [r["label"] for r in record["memory"]] == ["small", "large"] and record["anon_growth"] > 0
    assert "sampler batches/s" in (tmp_path / "bench_loader-quick.md").read_text()
