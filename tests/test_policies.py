"""Behaviour policies with real SB3 SAC on real dm_control: files, cards, trajectories, resume."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from exobench.collectors import Policy, TrainConfig, train_policy
from exobench.collectors.cards import select_qualities
from exobench.collectors.policy import save_weights
from exobench.collectors.trajectories import episode_files, load_episode
from exobench.envs.task_env import TaskEnv
from exobench.errors import ConfigError

TINY = dict(task="cartpole-swingup", eval_episodes=1, learning_starts=100, action_repeat=4)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("sac") / "run"
    card = train_policy(TrainConfig(steps=300, eval_every=150, **TINY), out, progress=False, command="test")
    return out, card


def test_card_and_files(run):
    out, card = run
    assert card["final"] and card["steps"] == 300
    assert [c["step"] for c in card["checkpoints"]] == [150, 300]
    q = card["qualities"]
    assert {"random", "medium", "expert", "medium-replay", "medium-expert"} <= set(q)
    assert q["expert"]["step"] == 300 and q["medium"]["step"] in (150, 300)
    assert (out / "policies" / "expert.npz").is_file() and (out / "card.md").read_text().startswith(
        "# Behaviour"
    )
    assert card["versions"]["stable-baselines3"] and card["command"] == "test"
    assert card["reference_returns"]["random"] == q["random"]["return_mean"]


def test_policy_file_matches_the_sb3_actor(run):
    from stable_baselines3 import SAC

    out, _ = run
    model = SAC.load(out / "resume" / "sac.zip", device="cpu")
    policy = Policy.load(out / "policies" / "expert.npz")
    env = TaskEnv("cartpole-swingup", action_repeat=4)
    state, _ = env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(5):
        expected, _ = model.predict(state, deterministic=True)
        np.testing.assert_allclose(policy.act(state, rng, deterministic=True), expected, atol=1e-5)
        state, *_ = env.step(policy.act(state, rng))
    env.close()


def test_replay_episodes_replay_exactly(run):
    out, _ = run
    files = episode_files(out / "replay")
    assert files, "training wrote no episode"
    episode = load_episode(files[0])
    env = TaskEnv("cartpole-swingup", action_repeat=4)
    env.reset(seed=0, options={"episode": int(episode["index"])})  # training's env has base seed 0
    assert env.episode_seed == int(episode["seed"])
    np.testing.assert_array_equal(env.physics.data.qpos, episode["qpos"][0])
    total = 0.0
    for t, action in enumerate(episode["actions"]):
        _, reward, *_ = env.step(action)
        total += reward
        np.testing.assert_allclose(env.physics.data.qpos, episode["qpos"][t + 1])
    assert total == pytest.approx(float(episode["rewards"].sum()), rel=1e-5)
    assert int(episode["end_step"]) - int(episode["start_step"]) == len(episode["actions"]) == 250
    env.close()


def test_random_share_mixes_uniform_actions():
    policy = Policy.uniform(np.array([-1.0]), np.array([1.0]))
    assert policy.is_random
    weights = {
        "latent_pi.0.weight": np.zeros((4, 3)),
        "latent_pi.0.bias": np.zeros(4),
        "mu.weight": np.zeros((1, 4)),
        "mu.bias": np.full(1, 0.5),
        "log_std.weight": np.zeros((1, 4)),
        "log_std.bias": np.full(1, -20.0),
    }
    det = Policy(weights, np.array([-1.0]), np.array([1.0]))
    rng = np.random.default_rng(0)
    assert det.act(np.zeros(3), rng)[0] == pytest.approx(np.tanh(0.5), abs=1e-6)
    mixed = det.with_random_share(0.5)
    actions = np.array([mixed.act(np.zeros(3), rng)[0] for _ in range(400)])
    share = np.mean(~np.isclose(actions, np.tanh(0.5), atol=1e-6))
    assert 0.4 < share < 0.6
    with pytest.raises(ConfigError, match="random_share"):
        det.with_random_share(1.5)


def test_select_qualities():
    rows = [{"step": s, "return_mean": r} for s, r in [(1, 10), (2, 40), (3, 60), (4, 100)]]
    chosen = select_qualities(rows)
    assert chosen["expert"]["step"] == 4 and chosen["medium"]["step"] == 3


def test_policy_files_never_unpickle(tmp_path):
    path = tmp_path / "evil.npz"
    np.savez(path, **{"mu.weight": np.array([object()], dtype=object)})
    with pytest.raises(ConfigError, match="not a readable policy file"):
        Policy.load(path)
    with pytest.raises(ConfigError, match="not found"):
        Policy.load(tmp_path / "none.npz")
    save_weights(tmp_path / "odd.npz", {"a": np.zeros(2)}, {})
    with pytest.raises(ConfigError, match="not an exobench policy file"):
        Policy.load(tmp_path / "odd.npz")


def test_existing_run_needs_resume_or_overwrite(run, tmp_path):
    out, _ = run
    with pytest.raises(ConfigError, match="--resume to continue it or --overwrite"):
        train_policy(TrainConfig(steps=300, eval_every=150, **TINY), out, progress=False)
    with pytest.raises(ConfigError, match="different arguments"):
        train_policy(TrainConfig(steps=300, eval_every=150, seed=9, **TINY), out, resume=True, progress=False)


def test_killed_run_resumes(tmp_path):
    out = tmp_path / "killed"
    args = [
        sys.executable,
        "-m",
        "exobench.cli.main",
        "train-policy",
        "--task",
        "cartpole-swingup",
        "--steps",
        "500",
        "--eval-every",
        "125",
        "--eval-episodes",
        "1",
        "--learning-starts",
        "50",
        "--action-repeat",
        "8",
        "--out",
        str(out),
    ]  # 125-step episodes
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    state = out / "resume" / "state.json"
    deadline = time.time() + 240
    while time.time() < deadline:  # kill once two episodes and their checkpoint are on disk
        if state.exists() and json.loads(state.read_text())["step"] >= 250:
            break
        time.sleep(0.1)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    saved = json.loads(state.read_text())["step"]
    assert 250 <= saved < 500
    done = subprocess.run([*args, "--resume"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    card = json.loads((out / "card.json").read_text())
    assert card["final"] and [c["step"] for c in card["checkpoints"]] == [125, 250, 375, 500]
    episodes = [load_episode(p) for p in episode_files(out / "replay")]
    assert [int(e["index"]) for e in episodes] == [0, 1, 2, 3]
    assert len({int(e["seed"]) for e in episodes}) == 4  # no seed repeated after the resume
    assert [int(e["start_step"]) for e in episodes] == [0, 125, 250, 375]


def test_bad_weight_files_are_clear_errors(tmp_path):
    np.save(tmp_path / "plain.npy", np.zeros(3))
    (tmp_path / "plain.npy").rename(tmp_path / "plain.npz")
    with pytest.raises(ConfigError, match="not a readable policy file"):
        Policy.load(tmp_path / "plain.npz")
    (tmp_path / "broken.npz").write_bytes(b"PK\x03\x04garbage")
    with pytest.raises(ConfigError, match="not a readable policy file"):
        Policy.load(tmp_path / "broken.npz")
