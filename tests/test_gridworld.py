"""The ACRO manipulation gridworlds: push/pull dynamics, the exogenous walker, frames, datasets."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest

import exobench.datasets as D
from exobench.errors import ConfigError
from exobench.gridworld import GridworldEnv, generate_gridworld, make, pull_step, push_step
from exobench.gridworld.envs import COLOURS, exo_step, render

UP, DOWN, LEFT, RIGHT = range(4)


def cells(*pos: tuple[int, int]) -> list[np.ndarray]:
    return [np.array(p) for p in pos]


def step(fn, agent, block, action, size=6) -> tuple[tuple[int, ...], tuple[int, ...]]:
    a, b = fn(np.array(agent), np.array(block), action, size)
    return tuple(a.tolist()), tuple(b.tolist())


# -- dynamics --------------------------------------------------------------------
def test_push_wraps_the_agent_at_every_edge():
    assert step(push_step, (0, 2), (3, 3), UP) == ((5, 2), (3, 3))
    assert step(push_step, (5, 2), (3, 3), DOWN) == ((0, 2), (3, 3))
    assert step(push_step, (2, 0), (3, 3), LEFT) == ((2, 5), (3, 3))
    assert step(push_step, (2, 5), (3, 3), RIGHT) == ((2, 0), (3, 3))


def test_push_moves_the_block_and_wraps_it():
    assert step(push_step, (2, 2), (2, 3), RIGHT) == ((2, 3), (2, 4))
    assert step(push_step, (3, 1), (2, 1), UP) == ((2, 1), (1, 1))
    assert step(push_step, (2, 4), (2, 5), RIGHT) == ((2, 5), (2, 0))  # the block wraps
    assert step(push_step, (0, 1), (5, 1), UP) == ((5, 1), (4, 1))  # the agent wraps into it
    assert step(push_step, (2, 2), (3, 3), RIGHT) == ((2, 3), (3, 3))  # not in the way: stays


def test_pull_carries_the_block_and_drops_it_on_the_outer_edge():
    assert step(pull_step, (2, 2), (2, 2), RIGHT) == ((2, 3), (2, 3))  # held: moves along
    assert step(pull_step, (2, 2), (2, 2), DOWN) == ((3, 2), (3, 2))
    assert step(pull_step, (1, 2), (1, 2), UP) == ((0, 2), (1, 2))  # to the edge: dropped
    assert step(pull_step, (4, 4), (4, 4), RIGHT) == ((4, 5), (4, 4))
    assert step(pull_step, (2, 2), (3, 3), RIGHT) == ((2, 3), (3, 3))  # not held: stays
    # picked up by stepping onto it (even on the edge), then carried inside
    assert step(pull_step, (1, 0), (0, 0), UP) == ((0, 0), (0, 0))
    assert step(pull_step, (0, 1), (0, 1), DOWN) == ((1, 1), (1, 1))
    assert step(pull_step, (0, 0), (0, 0), UP) == ((0, 0), (0, 0))  # walls: no wrapping in pull


def test_vectorised_steps_match_one_at_a_time():
    rng = np.random.default_rng(0)
    agent, block = rng.integers(0, 6, (2, 500, 2))
    block[::3] = agent[::3]  # some held blocks for pull
    actions = rng.integers(0, 4, 500)
    for fn in (push_step, pull_step):
        va, vb = fn(agent, block, actions, 6)
        for i in range(0, 500, 37):
            a, b = fn(agent[i], block[i], int(actions[i]), 6)
            assert (va[i] == a).all() and (vb[i] == b).all()


def test_random_rollouts_keep_the_invariants():
    for task in ("push", "pull"):
        env = make(task, 5)
        _, info = env.reset(seed=7)
        rng = np.random.default_rng(1)
        for _ in range(300):
            before = info
            _, info = env.step(int(rng.integers(4)))
            d = np.abs(np.subtract(info["exo"], before["exo"])) % 4  # 4 = size - 1: a wrap
            assert d.sum() <= 1
            if task == "push":
                assert info["agent"] != info["block"]
            elif before["agent"] != before["block"]:
                assert info["block"] == before["block"]  # only a held block moves


def test_the_exogenous_object_ignores_the_actions():
    rng = np.random.default_rng(3)
    runs = []
    for task, actions in [("push", rng.integers(4, size=200)), ("pull", rng.integers(4, size=200))]:
        env = GridworldEnv(task, 7)
        _, info = env.reset(seed=11)
        exo = [info["exo"]]
        agent = [info["agent"]]
        for a in actions:
            _, info = env.step(int(a))
            exo.append(info["exo"])
            agent.append(info["agent"])
        runs.append((exo, agent))
    assert runs[0][0] == runs[1][0]
    assert runs[0][1] != runs[1][1]
    env = GridworldEnv("push", 7)
    env.reset(seed=12)
    other = [env.info()["exo"], *[env.step(0)[1]["exo"] for _ in range(200)]]
    assert other != runs[0][0]
    assert len(set(runs[0][0])) > 20  # it wanders over the grid


def test_exo_step_wraps_and_can_stay():
    assert exo_step(np.array([0, 0]), 1, 4).tolist() == [3, 0]
    assert exo_step(np.array([2, 3]), 4, 4).tolist() == [2, 0]
    assert exo_step(np.array([2, 3]), 0, 4).tolist() == [2, 3]


def test_reset_is_seeded():
    a, b = make("pull", 6), make("pull", 6)
    oa, ia = a.reset(seed=5)
    ob, ib = b.reset(seed=5)
    assert (oa == ob).all() and ia == ib
    assert ia["agent"] != ia["block"]
    _, info = a.reset()
    assert isinstance(info["seed"], int)
    assert (make("pull", 6).reset(seed=info["seed"])[0] == a.observation()).all()


# -- frames ----------------------------------------------------------------------
def colour_at(frame: np.ndarray, cell: tuple[int, int], px: int, right: bool = False, corner: bool = False):
    size = frame.shape[0] // px
    y = cell[0] * px + (0 if corner else px // 2)
    x = (cell[1] + (size if right else 0)) * px + (0 if corner else px // 2)
    return tuple(frame[y, x].tolist())


@pytest.mark.parametrize("px", [3, 4, 6])
def test_agent_block_and_exo_are_drawn_at_their_cells(px):
    frame = render(np.array([1, 2]), np.array([3, 0]), np.array([0, 3]), 4, px)
    assert frame.shape == (4 * px, 8 * px, 3) and frame.dtype == np.uint8
    assert colour_at(frame, (1, 2), px) == COLOURS["agent"]
    assert colour_at(frame, (1, 2), px, corner=True) == COLOURS["background"]
    assert colour_at(frame, (3, 0), px) == COLOURS["block"]
    assert colour_at(frame, (0, 3), px, right=True) == COLOURS["exo"]
    assert colour_at(frame, (2, 2), px) == COLOURS["background"]
    assert colour_at(frame, (1, 2), px, right=True) == COLOURS["exo_background"]
    # a held block shows around the agent
    held = render(np.array([2, 2]), np.array([2, 2]), np.array([0, 0]), 4, px)
    assert colour_at(held, (2, 2), px) == COLOURS["agent"]
    assert colour_at(held, (2, 2), px, corner=True) == COLOURS["block"]
    # every colour appears exactly where its object is
    tally = {k: int((frame == np.array(v, np.uint8)).all(-1).sum()) for k, v in COLOURS.items()}
    assert tally["block"] == px * px and tally["exo"] == px * px
    assert sum(tally.values()) == frame.shape[0] * frame.shape[1]


def test_render_is_vectorised():
    agent = np.array([[[0, 0], [1, 1]], [[2, 2], [3, 3]]])
    block, exo = (agent + 1) % 4, (agent + 2) % 4
    frames = render(agent, block, exo, 4, 3)
    assert frames.shape == (2, 2, 12, 24, 3)
    assert (frames[1, 0] == render(agent[1, 0], block[1, 0], exo[1, 0], 4, 3)).all()


# -- bad input -------------------------------------------------------------------
@pytest.mark.parametrize("size", [3, 9, 0, -4, 4.0, True, "4", None])
def test_bad_sizes_are_config_errors(size, tmp_path):
    with pytest.raises(ConfigError, match="size must be an integer from 4 to 8"):
        make("push", size)
    with pytest.raises(ConfigError, match="size"):
        generate_gridworld("push", size, samples=10, out=tmp_path)


def test_other_bad_input_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError, match="unknown gridworld task 'shove'"):
        make("shove", 4)
    with pytest.raises(ConfigError, match="cell_px"):
        make("push", 4, cell_px=2)
    env = make("push", 4)
    with pytest.raises(ConfigError, match="reset"):
        env.step(0)
    env.reset(seed=0)
    for action in (4, -1, 1.0):
        with pytest.raises(ConfigError, match=r"action must be an integer 0\.\.3"):
            env.step(action)
    for kwargs in ({"samples": 0}, {"episode_length": 0}, {"seed": -1}, {"workers": 0}):
        with pytest.raises(ConfigError, match=next(iter(kwargs))):
            generate_gridworld("pull", 4, out=tmp_path, **{"samples": 10, **kwargs})


# -- datasets --------------------------------------------------------------------
@pytest.fixture(scope="module")
def small(tmp_path_factory) -> Path:
    """11 episodes of push 4x4 (the last one 50 steps) in 3 shards."""
    out = tmp_path_factory.mktemp("gridworld")
    return generate_gridworld("push", 4, samples=1050, seed=3, out=out, episodes_per_shard=4, command="test")


def test_the_dataset_loads_with_the_standard_loader(small):
    ds = D.load(small)
    meta = ds.metadata
    assert (len(ds), ds.num_steps, ds.num_observations) == (11, 1050, 1061)
    assert ds.lengths.tolist() == [100] * 10 + [50]
    assert meta["frame_shape"] == [16, 32, 3] and meta["shards"] == [f"shard_000{i}.h5" for i in range(3)]
    assert meta["action_space"] == {"type": "discrete", "n": 4}
    assert meta["gridworld"] == {
        **meta["gridworld"],
        "task": "push",
        "size": 4,
        "cell_px": 4,
        "episode_length": 100,
    }
    assert meta["assets"] == [] and meta["command"] == "test" and meta["format"] == "exobench-hdf5"
    assert (small / "preview.png").is_file()

    ep = ds.episode(10)
    assert ep["pixels"].shape == (51, 16, 32, 3) and ep["pixels"].dtype == np.uint8
    assert ep["actions"].shape == (50, 4) and (ep["actions"].sum(1) == 1).all()
    assert ep["physics/qpos"].shape == (51, 4) and ep["physics/qvel"].shape == (51, 0)
    assert ep["exo/cell"].dtype == np.int64
    assert (ep["exo/cell"] == ep["exo/row"] * 4 + ep["exo/col"]).all()
    assert np.allclose(ep["state"], ep["physics/qpos"] / 3)
    assert ep["truncations"][-1] and not ep["truncations"][:-1].any() and not ep["terminations"].any()
    assert (ep["rewards"] == 0).all() and (ep["discounts"] == 1).all()

    q = ds.qlearning_dataset()
    assert q["observations"].shape == q["next_observations"].shape == (1050, 4)
    assert q["actions"].shape == (1050, 4) and q["timeouts"].sum() == 11
    qp = ds.qlearning_dataset(pixels=True)
    assert qp["observations"].shape == (1050, 16, 32, 3)
    batch = ds.sampler(batch_size=8, seed=0).sample()
    assert batch["obs"].shape == batch["next_obs"].shape == (8, 9, 16, 32)
    assert batch["action"].shape == (8, 4) and batch["k"].min() >= 1


def test_dataset_labels_match_the_env(small):
    ds = D.load(small)
    seeds = np.concatenate([h5py.File(s.path, "r")["episodes/seed"][()] for s in ds.shards])
    for e in (0, 5, 10):
        ep = ds.episode(e)
        env = make("push", 4)
        obs, info = env.reset(seed=int(seeds[e]))
        for t in range(len(ep["actions"]) + 1):
            if t:
                obs, info = env.step(int(ep["actions"][t - 1].argmax()))
            assert (obs == ep["pixels"][t]).all()
            assert ep["physics/qpos"][t].tolist() == [*info["agent"], *info["block"]]
            assert (ep["exo/row"][t], ep["exo/col"][t]) == info["exo"]
    agent_cell = ep["physics/qpos"][:, 0] * 4 + ep["physics/qpos"][:, 1]
    assert agent_cell.max() < 16


def _shard_bytes(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.glob("shard_*.h5"))}


def test_same_seed_same_bytes_and_no_silent_overwrite(small, tmp_path):
    again = generate_gridworld("push", 4, samples=1050, seed=3, out=tmp_path, episodes_per_shard=4, workers=2)
    assert _shard_bytes(again) == _shard_bytes(small)
    with pytest.raises(ConfigError, match="overwrite=True"):
        generate_gridworld("push", 4, samples=1050, seed=3, out=tmp_path, episodes_per_shard=4)
    cached = D.load(again).pixels().copy()  # writes _cache/pixels.npy
    other = generate_gridworld(
        "push", 4, samples=1050, seed=4, out=tmp_path, episodes_per_shard=4, overwrite=True
    )
    assert _shard_bytes(other) != _shard_bytes(small)
    fresh = D.load(other)
    assert not np.array_equal(fresh.pixels(), cached)  # the stale cache went with the old shards
    assert np.array_equal(fresh.pixels()[:101], fresh.episode(0)["pixels"])


def test_a_partial_dataset_is_redone(tmp_path):
    folder = tmp_path / "gridworld-pull-4x4-exo-walk-random"
    folder.mkdir()
    (folder / "shard_0007.h5").write_bytes(b"half")
    out = generate_gridworld("pull", 4, samples=300, out=tmp_path)
    assert sorted(p.name for p in out.glob("shard_*")) == ["shard_0000.h5"]
    assert D.load(out).num_steps == 300
