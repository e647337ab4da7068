"""dm_control environments: loading, seeded resets, flat state vectors."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from exobench.envs.tasks import TaskSpec
from exobench.render.backend import ensure_backend


def load_task_env(spec: TaskSpec, seed: int = 0):
    """A dm_control suite environment of ``spec`` (its model compiled once)."""
    ensure_backend()
    from absl import logging as absl_logging
    from dm_control import suite

    verbosity = absl_logging.get_verbosity()
    absl_logging.set_verbosity(absl_logging.ERROR)  # dm_control's model-compiler deprecation notes
    try:
        return suite.load(spec.domain, spec.task, task_kwargs={"random": int(seed)})
    finally:
        absl_logging.set_verbosity(verbosity)


def reset_with_seed(env, seed: int):
    """Reset with the task's randomness drawn from ``seed`` alone.

    dm_control draws initial states from ``task.random``, a RandomState made at
    load time; replacing it makes each episode a function of its own seed, not
    of the episodes before it.
    """
    env.task._random = np.random.RandomState(int(seed))
    return env.reset()


def flatten_observation(observation: Mapping[str, np.ndarray]) -> np.ndarray:
    """dm_control's observation dict as one float32 vector, in the task's key order."""
    parts = [np.asarray(v, dtype=np.float32).ravel() for v in observation.values()]
    return np.concatenate(parts) if parts else np.zeros(0, np.float32)


def physics_state(physics) -> dict[str, np.ndarray]:
    """The exact physics state: qpos, qvel, act (copies)."""
    data = physics.data
    return {"qpos": data.qpos.copy(), "qvel": data.qvel.copy(), "act": data.act.copy()}


def state_dim(env) -> int:
    return int(sum(int(np.prod(s.shape)) for s in env.observation_spec().values()))
