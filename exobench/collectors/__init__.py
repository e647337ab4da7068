"""Collectors: behaviour policies of graded quality and the trajectories they produce."""

from exobench.collectors.policy import Policy
from exobench.collectors.train import TrainConfig, train_policy

__all__ = ["Policy", "TrainConfig", "train_policy"]
