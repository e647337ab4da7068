"""Distracted dm_control environments."""

from exobench.envs.env import ExoEnv, make
from exobench.envs.registration import env_ids, register_envs
from exobench.envs.suites import SUITES, VARIANTS, get_variant, suite_variants
from exobench.envs.tasks import PAPER_TASKS, get_task

register_envs()

__all__ = [
    "PAPER_TASKS",
    "SUITES",
    "VARIANTS",
    "ExoEnv",
    "env_ids",
    "get_task",
    "get_variant",
    "make",
    "register_envs",
    "suite_variants",
]
