"""Learners without a pre-training objective: random, state, and drq (trained by the critic)."""

from __future__ import annotations

import torch

from exobench.harness.learners.base import Learner, LearnerSpec, register_learner


@register_learner("random")
class RandomEncoder(Learner):
    """A frozen, randomly initialised encoder (PyTorch's default init from the run's seed).

    The lower reference: what the architecture alone keeps.
    """

    reference = "baseline"
    pretrains = False
    needs = ()


@register_learner("state")
class StateRepresentation(Learner):
    """The ground-truth proprioceptive state (the task's observation vector): the upper reference.

    Reads ``state`` instead of pixels; the offline RL on top normalises it.
    """

    reference = "baseline"
    pretrains = False
    uses_pixels = False
    needs = ()

    def __init__(self, spec: LearnerSpec):
        super().__init__(spec)
        self._dim = spec.state_dim

    @property
    def feature_dim(self) -> int:
        return self._dim

    @torch.no_grad()
    def represent(self, obs, state=None):
        if state is None:
            raise ValueError("the state learner needs the state vector")
        return state.float()


@register_learner("drq")
class DrQ(Learner):
    """DrQ+BC: no pre-training; the encoder is trained by TD3+BC's critic, with random shifts.

    Kostrikov et al., *Image Augmentation Is All You Need*, ICLR 2021, with V-D4RL's BC
    term (Lu et al. 2022). The harness trains encoder, actor and critic together on
    pixel batches (the actor reads detached features, as in DrQ-v2); the frozen
    representation used by the probes is the encoder after that training.
    """

    reference = "Kostrikov et al. 2021 (ICLR); Lu et al. 2022 (V-D4RL)"
    pretrains = False
    end_to_end = True
    needs = ("obs", "action", "reward", "next_obs")
