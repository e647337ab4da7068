"""`exobench evaluate`, `exobench learners` and `exobench gridworld` as a user runs them."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap

import h5py
import pytest
from conftest import PAPER_METHODS, tiny_dataset


def exobench(*args: str, env=None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "exobench.cli.main", *args],
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, **(env or {})},
    )


@pytest.fixture(scope="module")
def root(tmp_path_factory):
    folder = tmp_path_factory.mktemp("datasets")
    tiny_dataset(folder, "hard-video", "random")
    return folder


def test_learners_lists_every_method():
    out = exobench("learners")
    assert out.returncode == 0
    for name in PAPER_METHODS:
        assert f"\n{name} " in "\n" + out.stdout


def test_evaluate_writes_the_report_and_resumes(root, tmp_path):
    out = tmp_path / "results"
    args = [
        "evaluate",
        "--method",
        "acro,state",
        "--suite",
        "smoke",
        "--root",
        str(root),
        "--protocol",
        "test",
        "--out",
        str(out),
        "--quiet",
    ]
    first = exobench(*args)
    assert first.returncode == 0, first.stderr
    for name in ("results.csv", "leaderboard.md", "scores.png", "probes.png", "curves.png", "evaluate.log"):
        assert (out / name).is_file(), name
    board = (out / "leaderboard.md").read_text()
    assert "acro" in board and "state" in board and "cartpole-swingup-hard-video-random" in board
    rows = (out / "results.csv").read_text().splitlines()
    assert len(rows) == 3 and "normalized" in rows[0] and "exo_asset_id_accuracy" in rows[0]
    result = next(out.glob("runs/*/acro/seed0/result.json"))
    stamp = result.stat().st_mtime_ns
    again = exobench(*args)
    assert again.returncode == 0 and result.stat().st_mtime_ns == stamp  # finished runs are not redone


def test_a_users_learner_by_module_path(root, tmp_path):
    (tmp_path / "my_learner.py").write_text(
        textwrap.dedent('''
        from exobench.harness import Learner

        class Mine(Learner):
            """Predict the reward from phi(x_t): a user's own objective."""
            needs = ("obs", "reward")

            def __init__(self, spec):
                super().__init__(spec)
                import torch
                self.head = torch.nn.Linear(self.encoder.feature_dim, 1)

            def loss(self, batch):
                pred = self.head(self.encoder(batch["obs"])).squeeze(-1)
                loss = ((pred - batch["reward"]) ** 2).mean()
                return loss, {"loss": loss.item()}
    ''')
    )
    out = exobench(
        "evaluate",
        "--method",
        "my_learner:Mine",
        "--dataset",
        "cartpole-swingup-hard-video-random",
        "--root",
        str(root),
        "--protocol",
        "test",
        "--out",
        str(tmp_path / "r"),
        "--quiet",
        env={"PYTHONPATH": str(tmp_path)},
    )
    assert out.returncode == 0, out.stderr
    assert list((tmp_path / "r" / "runs").glob("*/my_learner_Mine/seed0/result.json"))


def test_bad_input_is_one_line_and_exit_2(root, tmp_path):
    cases = [
        (["--method", "acor", "--suite", "smoke", "--root", str(root)], "Did you mean 'acro'"),
        (["--method", "acro", "--dataset", "nope", "--root", str(root)], "not found"),
        (
            ["--method", "acro", "--suite", "hard-exo", "--root", str(root)],
            "exobench generate --suite hard-exo",
        ),
        (["--method", "acro"], "either --dataset"),
    ]
    import torch

    if not torch.cuda.is_available():
        cases.append(
            (["--method", "acro", "--suite", "smoke", "--root", str(root), "--device", "cuda"], "no CUDA")
        )
    for args, message in cases:
        out = exobench("evaluate", *args, "--protocol", "test", "--out", str(tmp_path / "x"))
        assert out.returncode == 2, (args, out.stderr)
        assert message in out.stderr and "Traceback" not in out.stderr, out.stderr


def test_a_dataset_without_a_field_the_learner_needs(root, tmp_path):
    broken = tmp_path / "broken"
    shutil.copytree(root / "cartpole-swingup-hard-video-random", broken)
    for shard in broken.glob("shard_*.h5"):
        with h5py.File(shard, "a") as f:
            del f["observations/state"]
    out = exobench(
        "evaluate",
        "--method",
        "state",
        "--dataset",
        str(broken),
        "--protocol",
        "test",
        "--out",
        str(tmp_path / "x"),
    )
    assert out.returncode == 2 and "observations/state" in out.stderr and "Traceback" not in out.stderr


def test_gridworld_short_run_beats_chance_widely(tmp_path):
    out = exobench(
        "gridworld",
        "--task",
        "push",
        "--size",
        "4",
        "--method",
        "acro",
        "--samples",
        "3000",
        "--steps",
        "120",
        "--root",
        str(tmp_path / "d"),
        "--out",
        str(tmp_path / "g"),
        "--quiet",
    )
    assert out.returncode == 0, out.stderr
    rows = json.loads((tmp_path / "g" / "gridworld.json").read_text())["rows"]
    (row,) = rows
    assert row["task"] == "push" and row["size"] == 4 and row["paper"] == [100.0, 100.0, 6.24]
    assert row["agent"] > 50 > 100 / 16  # chance is 6.25%
    assert (tmp_path / "g" / "gridworld.png").is_file() and "| push | 4x4 | acro |" in out.stdout
    bad = exobench("gridworld", "--task", "push", "--size", "9", "--method", "acro")
    assert bad.returncode == 2 and "4 to 8" in bad.stderr
