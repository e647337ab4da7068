"""Gymnasium ids: ``exobench/<task>-v0`` and ``exobench/<task>-<variant>-v0`` for every suite variant."""

from __future__ import annotations

import gymnasium as gym

from exobench.envs.suites import VARIANTS
from exobench.envs.tasks import SUITE_TASKS

ENTRY_POINT = "exobench.envs.env:ExoEnv"


def env_ids() -> list[str]:
    """Every registered id, the bare task ids first."""
    ids = [f"exobench/{task}-v0" for task in SUITE_TASKS]
    ids += [f"exobench/{task}-{v.id}-v0" for task in SUITE_TASKS for v in VARIANTS]
    return ids


def register_envs() -> None:
    """Register the ids with Gymnasium (idempotent, imports no MuJoCo)."""
    for task in SUITE_TASKS:
        _register(f"exobench/{task}-v0", task=task)
        for v in VARIANTS:
            _register(f"exobench/{task}-{v.id}-v0", task=task, distractor=v.spec)


def _register(env_id: str, **kwargs) -> None:
    if env_id in gym.registry:
        return
    gym.register(id=env_id, entry_point=ENTRY_POINT, kwargs=kwargs, disable_env_checker=True)
