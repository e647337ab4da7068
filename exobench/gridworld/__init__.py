"""The ACRO paper's manipulation gridworlds (push, pull) with an exogenous walker, and their datasets.

>>> env = exobench.gridworld.make("push", 6)
>>> obs, info = env.reset(seed=0); obs, info = env.step(3)   # info: agent, block, exo (row, col)
>>> folder = exobench.gridworld.generate_gridworld("pull", 8, samples=500_000, out="datasets")
"""

from exobench.gridworld.dataset import GridworldSpec, generate_gridworld, rollout
from exobench.gridworld.envs import SIZES, TASKS, GridworldEnv, make, pull_step, push_step, render

__all__ = [
    "SIZES",
    "TASKS",
    "GridworldEnv",
    "GridworldSpec",
    "generate_gridworld",
    "make",
    "pull_step",
    "push_step",
    "render",
    "rollout",
]
