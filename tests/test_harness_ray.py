"""`exobench evaluate --backend ray`: the run grid as Ray tasks on a local cluster, in one report."""

from __future__ import annotations

import json

import pytest
from conftest import tiny_dataset

ray = pytest.importorskip("ray", reason="the Ray backend needs `pip install 'exobench[ray]'`")

from exobench.harness import get_protocol  # noqa: E402
from exobench.harness.evaluate import evaluate  # noqa: E402


def test_evaluate_on_ray_matches_the_local_grid(tmp_path):
    dataset = tiny_dataset(tmp_path / "d", "medium-corner", "expert")
    protocol = get_protocol("test")
    lines: list[str] = []
    paths = evaluate(
        ["acro", "state"],
        [dataset],
        [0],
        protocol,
        tmp_path / "ray",
        device="cpu",
        progress=False,
        echo=lines.append,
        backend="ray",
        workers=2,
    )
    if ray.is_initialized():
        ray.shutdown()
    results = sorted(tmp_path.glob("ray/runs/*/*/seed*/result.json"))
    assert len(results) == 2 and sum("[" in line for line in lines) == 2
    board = paths["leaderboard"].read_text()
    assert "acro" in board and "state" in board
    # The state learner has no training: its probes must agree exactly with a local run's.
    evaluate(
        ["state"],
        [dataset],
        [0],
        protocol,
        tmp_path / "local",
        device="cpu",
        progress=False,
        echo=lambda _: None,
    )
    ray_state = json.loads(next(tmp_path.glob("ray/runs/*/state/seed0/result.json")).read_text())
    local_state = json.loads(next(tmp_path.glob("local/runs/*/state/seed0/result.json")).read_text())
    assert ray_state["probes"]["invariance"] == local_state["probes"]["invariance"]
    assert ray_state["probes"]["endogenous"]["state"]["ridge_r2"] == pytest.approx(
        local_state["probes"]["endogenous"]["state"]["ridge_r2"], abs=1e-6
    )
