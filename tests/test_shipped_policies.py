"""The policies exobench ships: complete cards, loadable weights, replay cut at the medium checkpoint."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import exobench
from exobench.collectors import Policy
from exobench.collectors.trajectories import episode_files, load_episode

SHIPPED = sorted(p.parent for p in (Path(exobench.__file__).parent / "policies").glob("*/card.json"))


def test_the_cheap_task_is_shipped():
    assert "cartpole-swingup" in [p.name for p in SHIPPED]


@pytest.mark.parametrize("folder", SHIPPED, ids=[p.name for p in SHIPPED])
def test_shipped_policy_folder(folder):
    card = json.loads((folder / "card.json").read_text())
    assert card["task"] == folder.name and card["command"] and card["versions"]["exobench"]
    q = card["qualities"]
    assert q["expert"]["step"] == card["steps"] and q["medium"]["step"] <= q["expert"]["step"]
    assert q["medium"]["return_mean"] >= 0.5 * q["expert"]["return_mean"]
    for name in ("medium", "expert"):
        policy = Policy.load(folder / "policies" / f"{name}.npz")
        assert policy.meta["task"] == folder.name
        action = policy.act(np.zeros(len(policy.layers[0][0][0])), np.random.default_rng(0))
        assert np.all(np.abs(action) <= 1)
    replay = episode_files(folder / "replay")
    assert replay and all(int(load_episode(p)["end_step"]) <= q["medium"]["step"] for p in replay)
    assert q["medium-replay"]["episodes"] == len(replay)
