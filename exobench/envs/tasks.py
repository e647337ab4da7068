"""dm_control suite tasks by ``domain-task`` name (``cheetah-run``, ``ball_in_cup-catch``)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

from exobench.errors import UnknownNameError

PAPER_TASKS = ("cheetah-run", "walker-walk", "humanoid-walk")
# V-D4RL renders quadruped from camera 2; every other domain from camera 0.
DEFAULT_CAMERA = {"quadruped": 2}


@dataclass(frozen=True)
class TaskSpec:
    """One dm_control task."""

    domain: str
    task: str

    @property
    def name(self) -> str:
        return f"{self.domain}-{self.task}"

    @property
    def camera(self) -> int:
        return DEFAULT_CAMERA.get(self.domain, 0)


# dm_control's suite.ALL_TASKS, listed here so that names can be checked and gym
# ids registered without importing MuJoCo; tests/test_envs.py keeps it in step.
SUITE_TASKS: tuple[str, ...] = (
    "acrobot-swingup",
    "acrobot-swingup_sparse",
    "ball_in_cup-catch",
    "cartpole-balance",
    "cartpole-balance_sparse",
    "cartpole-swingup",
    "cartpole-swingup_sparse",
    "cartpole-three_poles",
    "cartpole-two_poles",
    "cheetah-run",
    "dog-fetch",
    "dog-run",
    "dog-stand",
    "dog-trot",
    "dog-walk",
    "finger-spin",
    "finger-turn_easy",
    "finger-turn_hard",
    "fish-swim",
    "fish-upright",
    "hopper-hop",
    "hopper-stand",
    "humanoid-run",
    "humanoid-run_pure_state",
    "humanoid-stand",
    "humanoid-walk",
    "humanoid_CMU-run",
    "humanoid_CMU-stand",
    "humanoid_CMU-walk",
    "lqr-lqr_2_1",
    "lqr-lqr_6_2",
    "manipulator-bring_ball",
    "manipulator-bring_peg",
    "manipulator-insert_ball",
    "manipulator-insert_peg",
    "pendulum-swingup",
    "point_mass-easy",
    "point_mass-hard",
    "quadruped-escape",
    "quadruped-fetch",
    "quadruped-run",
    "quadruped-walk",
    "reacher-easy",
    "reacher-hard",
    "stacker-stack_2",
    "stacker-stack_4",
    "swimmer-swimmer15",
    "swimmer-swimmer6",
    "walker-run",
    "walker-stand",
    "walker-walk",
)


@cache
def all_tasks() -> dict[str, TaskSpec]:
    """Every dm_control suite task, keyed by its ``domain-task`` name."""
    return {name: TaskSpec(*name.split("-", 1)) for name in SUITE_TASKS}


def get_task(name: str | TaskSpec) -> TaskSpec:
    """Parse a task name; hyphens may stand for underscores (``cartpole-swingup-sparse``)."""
    if isinstance(name, TaskSpec):
        return name
    tasks = all_tasks()
    if name in tasks:
        return tasks[name]
    by_hyphens = {k.replace("_", "-"): v for k, v in tasks.items()}
    if str(name).replace("_", "-") in by_hyphens:
        return by_hyphens[str(name).replace("_", "-")]
    raise UnknownNameError("task", str(name), tasks)
