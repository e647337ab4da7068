"""Environments rebuilt from a dataset's metadata: evaluation episodes and exact re-rendering of states."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
import torch

from exobench.errors import ConfigError

EVAL_SEED_OFFSET = 1_000_003  # evaluation seeds never coincide with a dataset's


def dataset_spec(metadata: dict):
    """The :class:`DatasetSpec` a dataset was generated from."""
    from exobench.datasets.generate import DatasetSpec

    spec = metadata.get("spec")
    if not spec or "task" not in spec or "variant" not in spec:
        raise ConfigError(
            f"dataset {metadata.get('dataset_id')!r} records no dm_control task/variant spec, "
            "so it has no environment to evaluate in (gridworld datasets take probes only)"
        )
    names = {f.name for f in dataclasses.fields(DatasetSpec)}
    return DatasetSpec(**{k: v for k, v in spec.items() if k in names})


def make_eval_env(metadata: dict, seed: int, frame_stack: int = 3, split: str = "eval"):
    """The dataset's task and distractor kind, with assets from ``split`` (held out by default)."""
    import exobench

    spec = dataset_spec(metadata)
    return exobench.make(
        spec.task,
        spec.distractor(),
        size=spec.size,
        profile=spec.profile,
        action_repeat=spec.action_repeat,
        frame_stack=frame_stack,
        seed=EVAL_SEED_OFFSET + seed,
        split=split,
    )


def to_chw(pixels: np.ndarray) -> np.ndarray:
    """``(H, W, 3 * stack)`` env pixels -> ``(3 * stack, H, W)``, the sampler's channel order."""
    return np.ascontiguousarray(pixels.transpose(2, 0, 1))


def run_episodes(
    act: Callable[[np.ndarray, np.ndarray], np.ndarray],
    metadata: dict,
    episodes: int,
    seed: int,
    frame_stack: int = 3,
    progress: bool = False,
) -> list[float]:
    """Returns of ``episodes`` evaluation episodes of ``act(pixels_chw, state) -> action``."""
    from tqdm.auto import tqdm

    env = make_eval_env(metadata, seed, frame_stack)
    returns = []
    try:
        for e in tqdm(range(episodes), desc="evaluate", unit="episode", disable=not progress):
            obs, _ = env.reset(options={"episode": e})
            total, done = 0.0, False
            while not done:
                action = act(to_chw(obs["pixels"]), obs["state"])
                obs, reward, terminated, truncated, _ = env.step(action)
                total += float(reward)
                done = terminated or truncated
            returns.append(total)
    finally:
        env.close()
    return returns


@torch.no_grad()
def rerender_features(
    represent: Callable[[torch.Tensor, torch.Tensor], torch.Tensor],
    dataset,
    n_states: int,
    n_contents: int,
    seed: int,
    frame_stack: int = 3,
    device: str = "cpu",
) -> np.ndarray | None:
    """phi of ``n_states`` dataset states, each rendered with ``n_contents`` exogenous contents.

    Content j is the distractor of the first episode of evaluation seed j (assets from
    the eval split, so fixed and per-episode kinds both change);
    each state is the frame stack of observations t-2..t, restored exactly from the
    recorded physics. ``None`` for a dataset without exogenous content (``none``).
    """
    metadata = dataset.metadata
    if metadata.get("distractor", {}).get("kind") in (None, "none"):
        return None
    # One environment per content: a fixed distractor only changes with the seed.
    envs = [make_eval_env(metadata, seed * 1000 + j, frame_stack=1) for j in range(n_contents)]
    rng = np.random.default_rng(seed)
    rows = np.sort(
        rng.choice(dataset.num_observations, min(n_states, dataset.num_observations), replace=False)
    )
    episode = np.searchsorted(dataset.obs_offsets, rows, side="right") - 1
    seeds = np.concatenate([_read(s.path, "episodes/seed") for s in dataset.shards])
    physics = {k: dataset._gather(f"physics/{k}") for k in ("qpos", "qvel", "act")}
    states = dataset._gather("observations/state")
    out = []
    try:
        for row, e in zip(rows, episode, strict=True):
            start = int(dataset.obs_offsets[e])
            window = np.maximum(np.arange(row - frame_stack + 1, row + 1), start)
            trajectory = {k: v[window] for k, v in physics.items()}
            trajectory["seed"] = int(seeds[e])
            stacks = []
            for env in envs:
                frames = [frame for frame, _, _ in env.replay(trajectory, episode=0)]
                stacks.append(to_chw(np.concatenate(frames, axis=-1)))
            obs = torch.from_numpy(np.stack(stacks)).to(device)
            state = torch.from_numpy(np.repeat(states[row][None], n_contents, 0)).to(device)
            out.append(represent(obs, state).cpu().numpy())
    finally:
        for env in envs:
            env.close()
    return np.stack(out)


def _read(path, key: str) -> np.ndarray:
    import h5py

    with h5py.File(path, "r") as f:
        return f[key][()]
