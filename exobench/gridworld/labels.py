"""The probe labels of a gridworld dataset: the agent's, the block's and the exogenous object's cell."""

from __future__ import annotations

import numpy as np

from exobench.errors import ConfigError


def position_labels(dataset) -> dict[str, np.ndarray]:
    """``agent``, ``block`` and ``exogenous`` cell index (row * size + col) of every observation."""
    grid = dataset.metadata.get("gridworld")
    if not grid:
        raise ConfigError(f"{dataset.path} is not a gridworld dataset (its metadata has no 'gridworld')")
    size = int(grid["size"])
    qpos = dataset._gather("physics/qpos").astype(np.int64)
    return {
        "agent": qpos[:, 0] * size + qpos[:, 1],
        "block": qpos[:, 2] * size + qpos[:, 3],
        "exogenous": dataset._gather("exo/cell").astype(np.int64),
    }
