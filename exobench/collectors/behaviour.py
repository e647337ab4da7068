"""Behaviour data as physics trajectories: collected once per (task, quality), rendered many times.

Qualities (V-D4RL's): ``random`` (uniform actions), ``medium`` and ``expert`` (stochastic
rollouts of the policies a card names), ``medium-replay`` (the training episodes up
to the medium checkpoint), ``medium-expert`` (medium episodes, then expert episodes).
Episode k of a quality is collected from ``episode_seed(seed, k, "task")`` with the
policy's noise drawn from ``(seed, k, "policy/<quality>")``, so it is the same
whichever process collects it.
"""

from __future__ import annotations

import hashlib
import json
from importlib import resources
from pathlib import Path

import numpy as np

from exobench.collectors.policy import Policy
from exobench.collectors.trajectories import EpisodeBuffer, episode_files, load_episode, save_episode
from exobench.envs.seeding import episode_rng
from exobench.envs.task_env import TaskEnv
from exobench.errors import ConfigError

QUALITIES = ("random", "medium-replay", "medium", "medium-expert", "expert")


def shipped_policies_dir(task: str) -> Path | None:
    """The folder of the policies exobench ships for ``task``, if any."""
    root = resources.files("exobench") / "policies" / task
    path = Path(str(root))
    return path if (path / "card.json").is_file() else None


def policies_dir(task: str, folder: str | Path | None = None) -> Path:
    """A folder laid out as ``exobench train-policy`` writes it: card.json, policies/, replay/."""
    if folder is not None:
        path = Path(folder)
        if not (path / "card.json").is_file():
            raise ConfigError(
                f"{path} is not a policy folder: it has no card.json (made by exobench train-policy)"
            )
        return path
    path = shipped_policies_dir(task)
    if path is None:
        raise ConfigError(
            f"exobench ships no behaviour policies for {task}: train them with "
            f"`exobench train-policy --task {task} --out DIR` and pass --policies DIR"
        )
    return path


def load_card(folder: Path) -> dict:
    return json.loads((folder / "card.json").read_text())


def behaviour_policy(task: str, quality: str, folder: Path | None, random_share: float = 0.0) -> Policy:
    """The policy that collects ``quality`` (random, medium or expert)."""
    if quality == "random":
        env = TaskEnv(task)
        policy = Policy.uniform(env.action_space.low, env.action_space.high, task=task)
        env.close()
        return policy
    if quality not in ("medium", "expert"):
        raise ConfigError(f"quality {quality!r} is not collected by one policy")
    assert folder is not None
    path = folder / "policies" / f"{quality}.npz"
    if not path.is_file():
        raise ConfigError(f"{folder} has no {quality} policy ({path}): finish its training run first")
    return Policy.load(path, random_share=random_share)


def collect_episode(task: str, policy: Policy, seed: int, episode: int, action_repeat: int, tag: str) -> dict:
    """Roll ``policy`` out for one episode; return its trajectory arrays."""
    env = TaskEnv(task, action_repeat=action_repeat, seed=seed)
    state, info = env.reset(seed=seed, options={"episode": episode})
    rng = episode_rng(seed, episode, f"policy/{tag}")
    buffer = EpisodeBuffer()
    buffer.add_state(info["physics"])
    done = False
    while not done:
        action = policy.act(state, rng)
        state, reward, terminated, truncated, info = env.step(action)
        buffer.add_step(
            np.clip(action, env.action_space.low, env.action_space.high), reward, info["discount"]
        )
        buffer.add_state(info["physics"])
        done = terminated or truncated
        buffer.terminated, buffer.truncated = terminated, truncated
    env.close()
    return {**buffer.arrays(), "seed": np.asarray(info["episode_seed"]), "index": np.asarray(episode)}


def behaviour_episodes(
    task: str,
    quality: str,
    episodes: int,
    seed: int,
    cache: Path,
    folder: Path | None = None,
    action_repeat: int = 2,
    random_share: float = 0.0,
    progress: bool = True,
) -> list[Path]:
    """Trajectory files of ``episodes`` episodes of ``quality``, collected once into ``cache``."""
    from tqdm.auto import tqdm

    if quality not in QUALITIES:
        raise ConfigError(f"unknown quality {quality!r}: choose from {', '.join(QUALITIES)}")
    if quality == "medium-replay":
        assert folder is not None
        card = load_card(folder)
        until = card["qualities"]["medium"]["step"]
        files = [p for p in episode_files(folder / "replay") if int(load_episode(p)["end_step"]) <= until]
        if not files:
            raise ConfigError(
                f"{folder} holds no training episodes up to the medium checkpoint (step {until})"
            )
        return files[:episodes]
    if quality == "medium-expert":
        half = max(1, episodes // 2)
        return behaviour_episodes(
            task, "medium", half, seed, cache, folder, action_repeat, random_share, progress
        ) + behaviour_episodes(
            task, "expert", episodes - half, seed, cache, folder, action_repeat, random_share, progress
        )
    policy = behaviour_policy(task, quality, folder, random_share)
    tag = quality if not random_share else f"{quality}-mix{random_share:g}"
    source = folder / "policies" / f"{quality}.npz" if quality != "random" else None
    identity = hashlib.sha256(source.read_bytes()).hexdigest()[:12] if source else "uniform"
    out = cache / task / tag / f"seed{seed}-repeat{action_repeat}-{identity}"
    paths = [out / f"episode_{k:06d}.npz" for k in range(episodes)]
    todo = [k for k, p in enumerate(paths) if not p.exists()]
    for k in tqdm(todo, desc=f"collect {task} {tag}", unit="episode", disable=not progress or not todo):
        save_episode(paths[k], collect_episode(task, policy, seed, k, action_repeat, tag))
    return paths
