"""What every representation learner is: a registry entry with a loss and a frozen ``represent``.

A learner is pre-trained on batches of ``(x_t, a_t, x_{t+k}, k)`` drawn from a dataset
without rewards, then frozen; the harness embeds the dataset with ``represent`` and runs
offline RL and probes on the embeddings. Add one with ``@exobench.harness.register_learner``,
an entry point in group ``exobench.learners``, or ``--method package.module:Class``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, ClassVar

import torch
import torch.nn.functional as F
from torch import nn

from exobench.errors import ConfigError
from exobench.harness.encoders import PAPER_ENCODER, ConvEncoder, EncoderConfig, random_shift
from exobench.registry import Registry

learners: Registry = Registry("learner", "exobench.learners")


def register_learner(name: str, *, overwrite: bool = False) -> Callable[[type], type]:
    """Class decorator: register a :class:`Learner` subclass under ``name``."""

    def add(cls: type) -> type:
        cls.name = name
        learners.register(name, cls, overwrite=overwrite)
        return cls

    return add


@dataclass(frozen=True)
class LearnerSpec:
    """What a learner is built for: the dataset's shapes and the training hyper-parameters."""

    obs_shape: tuple[int, int, int]  # (3 * frame_stack, H, W)
    action_dim: int
    state_dim: int
    discrete: bool = False  # actions stored one-hot; the inverse heads use cross-entropy
    encoder: EncoderConfig = PAPER_ENCODER
    max_k: int = 15  # ACRO: k uniform in 1..max_k, cut at the episode's end
    lr: float = 3e-4
    aug_pad: int = 4  # random shift during pre-training; 0 turns it off
    hidden: int = 256
    options: dict[str, Any] = field(default_factory=dict)


class Learner(nn.Module):
    """Base class. Subclasses set the class attributes and implement :meth:`loss`.

    ``pretrains``: False for learners that are used as built (``random``, ``state``) or
    trained by the critic (``drq``). ``uses_pixels``: False for ``state``.
    ``needs``: batch keys the loss reads; the harness checks the dataset provides them.
    ``k_max``: the largest k the learner wants sampled (``None`` = the spec's ``max_k``).
    """

    name: ClassVar[str] = "?"
    reference: ClassVar[str] = ""
    pretrains: ClassVar[bool] = True
    uses_pixels: ClassVar[bool] = True
    end_to_end: ClassVar[bool] = False
    needs: ClassVar[tuple[str, ...]] = ("obs", "action", "next_obs", "k")
    k_max: ClassVar[int | None] = None

    def __init__(self, spec: LearnerSpec):
        super().__init__()
        self.spec = spec
        if self.uses_pixels:
            self.encoder = ConvEncoder(spec.obs_shape, spec.encoder)

    @property
    def feature_dim(self) -> int:
        return self.encoder.feature_dim

    def sample_k(self) -> int:
        """The ``max_k`` to sample batches with."""
        return self.spec.max_k if self.k_max is None else self.k_max

    def augment(self, obs: torch.Tensor) -> torch.Tensor:
        return random_shift(obs, self.spec.aug_pad)

    def loss(self, batch: dict[str, torch.Tensor]) -> tuple[torch.Tensor, dict[str, float]]:
        """The pre-training loss of one batch, and scalars worth logging."""
        raise NotImplementedError(f"learner {self.name!r} does not pre-train")

    def after_update(self) -> None:
        """Called after each optimiser step (momentum encoders, codebook updates)."""

    def make_optimizer(self) -> torch.optim.Optimizer:
        return torch.optim.Adam(self.parameters(), lr=self.spec.lr)

    @torch.no_grad()
    def represent(self, obs: torch.Tensor, state: torch.Tensor | None = None) -> torch.Tensor:
        """The frozen representation of frame-stacked uint8 ``obs`` (and the state, for ``state``)."""
        return self.encoder(obs)

    # -- helpers for subclasses -----------------------------------------------
    def action_loss(self, predicted: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """Negative log-likelihood of the taken action.

        Continuous actions: a fixed-variance Gaussian, i.e. MSE against the tanh-squashed
        prediction (the paper writes a log-likelihood; ACRO's code uses MSE of
        L2-normalised vectors, which for one-dimensional actions keeps only the sign).
        Discrete actions (one-hot): cross-entropy of the logits.
        """
        if self.spec.discrete:
            return F.cross_entropy(predicted, action.argmax(-1))
        return F.mse_loss(torch.tanh(predicted), action)

    def action_accuracy(self, predicted: torch.Tensor, action: torch.Tensor) -> float:
        if self.spec.discrete:
            return float((predicted.argmax(-1) == action.argmax(-1)).float().mean())
        return float("nan")


def make_learner(name: str, spec: LearnerSpec) -> Learner:
    """Build the learner registered (or importable) as ``name``."""
    cls = learners.get(name)
    if not (isinstance(cls, type) and issubclass(cls, Learner)):
        raise ConfigError(f"{name!r} is not an exobench Learner subclass (got {cls!r})")
    return cls(spec)


def learner_names() -> list[str]:
    return learners.names()


def learner_summary(name: str) -> str:
    """The first line of the learner's docstring."""
    doc = (learners.get(name).__doc__ or "").strip().splitlines()
    return doc[0] if doc else ""
