"""A dm_control task on its proprioceptive state: action repeat, seeded episodes, no rendering.

The behaviour policies train on this environment, and :class:`~exobench.envs.ExoEnv`
wraps it to add pixels, so an episode's initial state and dynamics are the same
in both for the same (seed, episode).
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

from exobench.envs.dmc import flatten_observation, load_task_env, physics_state, reset_with_seed, state_dim
from exobench.envs.seeding import episode_seed
from exobench.envs.tasks import TaskSpec, get_task
from exobench.errors import ConfigError


class TaskEnv(gym.Env):
    """``gymnasium.Env`` over a dm_control task's state vector.

    Episode k of base seed s starts from ``episode_seed(s, k, "task")``.
    ``info["physics"]`` holds the exact physics state after every step and
    ``info["episode_seed"]`` the seed the episode was reset with.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": []}

    def __init__(self, task: str | TaskSpec = "cheetah-run", action_repeat: int = 2, seed: int = 0):
        self.spec_task = get_task(task)
        if not isinstance(action_repeat, (int, np.integer)) or action_repeat < 1:
            raise ConfigError(f"action_repeat must be a positive integer; got {action_repeat!r}")
        self.action_repeat = int(action_repeat)
        self.base_seed = int(seed)
        self.dm_env = load_task_env(self.spec_task, seed=self.base_seed)
        spec = self.dm_env.action_spec()
        self.action_space = gym.spaces.Box(
            spec.minimum.astype(np.float32), spec.maximum.astype(np.float32), dtype=np.float32
        )
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (state_dim(self.dm_env),), np.float32)
        self.episode = -1
        self.t = 0
        self.episode_seed = 0
        self.time_step = None

    @property
    def physics(self):
        return self.dm_env.physics

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self.base_seed, self.episode = int(seed), -1
        options = options or {}
        self.episode = int(options["episode"]) if "episode" in options else self.episode + 1
        self.t = 0
        self.episode_seed = episode_seed(self.base_seed, self.episode, "task")
        self.time_step = reset_with_seed(self.dm_env, self.episode_seed)
        return self.state(), self.info()

    def step(self, action):
        if self.time_step is None:
            raise ConfigError("call reset() before step()")
        action = np.asarray(action, dtype=np.float64).reshape(self.action_space.shape)
        action = np.clip(action, self.action_space.low, self.action_space.high)
        reward = 0.0
        for _ in range(self.action_repeat):
            self.time_step = self.dm_env.step(action)
            reward += float(self.time_step.reward or 0.0)
            if self.time_step.last():
                break
        self.t += 1
        last = self.time_step.last()
        terminated = bool(last and self.time_step.discount == 0)
        truncated = bool(last and not terminated)
        return self.state(), reward, terminated, truncated, self.info()

    def state(self) -> np.ndarray:
        return flatten_observation(self.time_step.observation)

    def info(self) -> dict[str, Any]:
        discount = self.time_step.discount
        return {
            "episode_index": self.episode,
            "episode_seed": self.episode_seed,
            "step": self.t,
            "physics": physics_state(self.dm_env.physics),
            "discount": float(1.0 if discount is None else discount),
        }

    def close(self) -> None:
        self.dm_env.close()
        super().close()
