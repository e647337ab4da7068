"""The Gymnasium environment on real dm_control: spaces, steps, seeds, ids, provenance."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from conftest import SIZE, run_episode

import exobench
from exobench.envs import VARIANTS, env_ids, get_task
from exobench.envs.dmc import flatten_observation, load_task_env, reset_with_seed
from exobench.envs.seeding import episode_seed
from exobench.envs.tasks import SUITE_TASKS
from exobench.errors import UnknownNameError


def test_task_list_matches_dm_control():
    exobench.render.ensure_backend()  # before dm_control imports MuJoCo
    from dm_control import suite

    assert sorted(SUITE_TASKS) == sorted(f"{d}-{t}" for d, t in suite.ALL_TASKS)


def test_task_names():
    assert get_task("cheetah-run").domain == "cheetah"
    assert get_task("cartpole-swingup-sparse").task == "swingup_sparse"
    assert get_task("quadruped-walk").camera == 2
    with pytest.raises(UnknownNameError, match="Did you mean 'walker-walk'"):
        get_task("walker-wlak")


def test_spaces_and_step():
    env = exobench.make("cheetah-run", size=SIZE, frame_stack=3)
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    assert obs["pixels"].shape == (SIZE, SIZE, 9) and obs["state"].shape == (17,)
    assert env.action_space.shape == (6,)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert env.observation_space.contains(obs)
    assert isinstance(reward, float) and not terminated and not truncated
    # The newest frame is the last three channels; the oldest two repeat the first frame.
    np.testing.assert_array_equal(obs["pixels"][..., 0:3], obs["pixels"][..., 3:6])
    assert set(info["physics"]) == {"qpos", "qvel", "act"}
    assert info["step"] == 1 and info["episode_index"] == 0
    np.testing.assert_array_equal(env.render(), obs["pixels"][..., 6:9])
    env.close()


def test_action_repeat_matches_dm_control_stepped_by_hand():
    env = exobench.make("cheetah-run", size=SIZE, action_repeat=2, seed=5)
    obs, _ = env.reset(seed=5)
    raw = load_task_env(get_task("cheetah-run"))
    ts = reset_with_seed(raw, episode_seed(5, 0, "task"))
    np.testing.assert_allclose(obs["state"], flatten_observation(ts.observation))
    rng = np.random.default_rng(0)
    for _ in range(5):
        action = rng.uniform(-1, 1, 6)
        obs, reward, *_ = env.step(action)
        steps = [raw.step(action) for _ in range(2)]
        assert reward == pytest.approx(sum(t.reward for t in steps))
    np.testing.assert_allclose(obs["state"], flatten_observation(steps[-1].observation))
    np.testing.assert_allclose(env.physics.data.qpos, raw.physics.data.qpos)
    env.close()


def test_episode_ends_with_time_limit_truncation():
    env = exobench.make("cartpole-swingup", size=16, action_repeat=8)
    env.reset(seed=0)
    steps, truncated = 0, False
    while not truncated:
        _, _, terminated, truncated, _ = env.step(np.zeros(1))
        assert not terminated
        steps += 1
    assert steps == 1000 // 8  # dm_control's 1000 control steps, 8 at a time
    env.close()


def test_gymnasium_ids():
    ids = env_ids()
    assert "exobench/cheetah-run-hard-video-v0" in ids
    assert len(ids) == len(SUITE_TASKS) * (1 + len(VARIANTS))
    env = gym.make("exobench/cheetah-run-medium-side-v0", size=SIZE)
    obs, _ = env.reset(seed=0)
    assert obs["pixels"].shape == (SIZE, 2 * SIZE, 3)
    assert env.unwrapped.distractor.kind == "side-image"
    env.close()


def test_state_is_independent_of_parallel_envs():
    """Episode seeds come from (seed, episode): other envs in the process change nothing."""
    alone = exobench.make("walker-walk", "background-image-episode", size=SIZE, seed=11)
    frames_alone, _ = run_episode(alone, steps=3, seed=11)
    a = exobench.make("walker-walk", "background-image-episode", size=SIZE, seed=11)
    b = exobench.make("walker-walk", "background-image-episode", size=SIZE, seed=99)
    a.reset(seed=11)
    b.reset(seed=99)
    rng = np.random.default_rng(1234)
    frames = [a.reset(seed=11)[0]["pixels"]]
    for _ in range(3):
        action = rng.uniform(-1, 1, 6)
        b.step(np.zeros(6))
        frames.append(a.step(action)[0]["pixels"])
    for x, y in zip(frames_alone, frames, strict=True):
        np.testing.assert_array_equal(x, y)
    for env in (alone, a, b):
        env.close()


def test_provenance_records_versions_renderer_and_assets():
    env = exobench.make("cheetah-run", "background-image-episode", size=SIZE)
    env.reset(seed=0)
    env.reset()
    meta = env.provenance()
    assert meta["versions"]["exobench"] == exobench.__version__
    assert meta["versions"]["mujoco"] and meta["versions"]["dm-control"]
    assert meta["renderer"]["mujoco_gl"] in ("egl", "osmesa")
    assert meta["renderer"]["mask_method"] == "key"
    assert meta["profile"]["name"] == "fast"
    assert len(meta["assets"]) == 2
    assert all(a["licence"] and a["origin"] for a in meta["assets"])
    env.close()


def test_eval_split_uses_other_photos():
    train = exobench.make("cheetah-run", "background-image-episode", size=SIZE, split="train")
    evalu = exobench.make("cheetah-run", "background-image-episode", size=SIZE, split="eval")
    train.reset(seed=0)
    evalu.reset(seed=0)
    items_train = {train.reset()[1]["exo"]["asset_id"].split("#")[0] for _ in range(12)}
    items_eval = {evalu.reset()[1]["exo"]["asset_id"].split("#")[0] for _ in range(12)}
    assert items_train and items_eval and not items_train & items_eval
    train.close()
    evalu.close()
