"""Physics-state trajectories: what a behaviour policy did, from which pixels are rendered later.

One episode is one ``.npz``: ``qpos``/``qvel``/``act`` (T+1 rows, the reset state
first), ``actions``/``rewards``/``discounts`` (T rows), the reset seed, and
where the episode sits in training (``start_step``, ``end_step``).
"""

from __future__ import annotations

import zipfile
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from exobench.errors import ConfigError


class EpisodeBuffer:
    """Collects one episode's states, actions and rewards."""

    def __init__(self) -> None:
        self.states: dict[str, list[np.ndarray]] = {"qpos": [], "qvel": [], "act": []}
        self.actions: list[np.ndarray] = []
        self.rewards: list[float] = []
        self.discounts: list[float] = []
        self.terminated = False
        self.truncated = False

    def add_state(self, physics: dict[str, np.ndarray]) -> None:
        for key in self.states:
            self.states[key].append(np.asarray(physics[key], np.float64).copy())

    def add_step(self, action: np.ndarray, reward: float, discount: float) -> None:
        self.actions.append(np.asarray(action, np.float32).copy())
        self.rewards.append(float(reward))
        self.discounts.append(float(discount))

    def __len__(self) -> int:
        return len(self.actions)

    def arrays(self) -> dict[str, np.ndarray]:
        out = {k: np.stack(v) for k, v in self.states.items()}
        out["actions"] = np.stack(self.actions) if self.actions else np.zeros((0, 0), np.float32)
        out["rewards"] = np.asarray(self.rewards, np.float32)
        out["discounts"] = np.asarray(self.discounts, np.float32)
        out["terminated"] = np.asarray(self.terminated)
        out["truncated"] = np.asarray(self.truncated)
        return out


def save_episode(path: str | Path, arrays: dict[str, np.ndarray], **scalars: Any) -> Path:
    """Write one episode atomically (temporary file, then rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as fh:
        np.savez_compressed(fh, **arrays, **{k: np.asarray(v) for k, v in scalars.items()})
    tmp.replace(path)
    return path


def load_episode(path: str | Path) -> dict[str, np.ndarray]:
    try:
        data = np.load(path, allow_pickle=False)
        if not isinstance(data, np.lib.npyio.NpzFile):
            raise ValueError("not an .npz archive of named arrays")
        with data:
            return {k: data[k] for k in data.files}
    except (OSError, ValueError, zipfile.BadZipFile) as err:
        raise ConfigError(f"{path} is not a readable episode file: {err}") from None


def episode_files(folder: str | Path) -> list[Path]:
    """The episode files of a folder in index order."""
    return sorted(Path(folder).glob("episode_*.npz"))


class RecordEpisodes(gym.Wrapper):
    """Writes every finished episode of a :class:`~exobench.envs.TaskEnv` to ``folder``.

    ``global_step`` counts agent steps across episodes (start it at the resumed
    training step), so that each file records where in training it was collected.
    """

    def __init__(self, env: gym.Env, folder: str | Path, first_index: int = 0, global_step: int = 0):
        super().__init__(env)
        self.folder = Path(folder)
        self.index = first_index
        self.global_step = global_step
        self.buffer: EpisodeBuffer | None = None
        self.start_step = 0
        self.seed = 0

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        # The episode index is the file index, so a resumed run continues the seeds where it
        # stopped (SB3 passes its own seed at the first reset after a load).
        obs, info = self.env.reset(options={**(options or {}), "episode": self.index})
        self.buffer = EpisodeBuffer()
        self.buffer.add_state(info["physics"])
        self.start_step = self.global_step
        self.seed = info["episode_seed"]
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.global_step += 1
        assert self.buffer is not None
        self.buffer.add_step(
            np.clip(action, self.action_space.low, self.action_space.high), reward, info["discount"]
        )
        self.buffer.add_state(info["physics"])
        if terminated or truncated:
            self.buffer.terminated, self.buffer.truncated = terminated, truncated
            save_episode(
                self.folder / f"episode_{self.index:06d}.npz",
                self.buffer.arrays(),
                seed=self.seed,
                index=self.index,
                start_step=self.start_step,
                end_step=self.global_step,
            )
            self.index += 1
        return obs, reward, terminated, truncated, info
