"""Evaluation protocols: how long each stage runs.

``paper`` follows the paper (100k pre-training steps at batch 256 with the paper's
encoder, 10 evaluation episodes) and is meant for GPUs. ``quick`` finishes one method
on one dataset in about half an hour on a 2-core CPU: a narrower, more strided encoder
(16 channels, strides 2-2-1-1, 128 features), 1,000 pre-training steps at batch 64 and
5,000 TD3+BC steps (measured: 10 minutes for ACRO on a 10k-step 84x84 dataset on this 2-core
CPU while another job ran); its numbers are
for checking a pipeline and comparing methods coarsely, not for quoting as the paper's.
``test`` is a few steps of everything, for CI.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace

from exobench.errors import UnknownNameError
from exobench.harness.encoders import PAPER_ENCODER, EncoderConfig


@dataclass(frozen=True)
class Protocol:
    name: str
    pretrain_steps: int
    batch_size: int
    encoder: EncoderConfig
    td3bc_steps: int
    td3bc_batch: int = 256
    end_to_end_steps: int = 0  # drq: encoder, actor and critic trained together on pixels
    end_to_end_batch: int = 64
    eval_episodes: int = 10
    augmented_copies: int = 0
    probe_states: int = 16
    probe_contents: int = 6
    probe_mlp: bool = True
    frame_stack: int = 3
    max_k: int = 15
    aug_pad: int = 4  # random-shift padding during pre-training (0: off)
    checkpoint_every: int = 500
    notes: str = ""
    extra: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        out = asdict(self)
        out["encoder"] = self.encoder.to_dict()
        return out

    def with_overrides(self, **overrides) -> Protocol:
        return replace(self, **{k: v for k, v in overrides.items() if v is not None})


QUICK_ENCODER = EncoderConfig(channels=16, strides=(2, 2, 1, 1), feature_dim=128)

PROTOCOLS = {
    "paper": Protocol(
        "paper",
        pretrain_steps=100_000,
        batch_size=256,
        encoder=PAPER_ENCODER,
        td3bc_steps=500_000,
        end_to_end_steps=500_000,
        end_to_end_batch=256,
        eval_episodes=10,
        probe_states=64,
        probe_contents=8,
        checkpoint_every=5000,
        notes="the paper's schedule (ACRO's code: 100k encoder updates in the paper, ~550k TD3+BC updates)",
    ),
    "quick": Protocol(
        "quick",
        pretrain_steps=1000,
        batch_size=64,
        encoder=QUICK_ENCODER,
        td3bc_steps=5000,
        end_to_end_steps=1000,
        end_to_end_batch=64,
        eval_episodes=5,
        notes="CPU budget: small encoder (16 ch, strides 2-2-1-1, 128-d), 1k pre-training and 5k TD3+BC "
        "steps (drq: 1k end to end); not the paper's numbers",
    ),
    "gridworld": Protocol(
        "gridworld",
        pretrain_steps=2000,
        batch_size=128,
        encoder=EncoderConfig(channels=16, strides=(2, 2), feature_dim=64),
        td3bc_steps=0,
        eval_episodes=1,
        frame_stack=1,
        max_k=4,
        aug_pad=0,
        checkpoint_every=500,
        notes="the manipulation gridworlds: Markov frames (no stack), no shift (a shift moves whole cells), "
        "a two-layer encoder (16 ch, strides 2-2, 64-d), k in 1..4 (with 1..15 ACRO stays at the "
        "uniform-action plateau, loss ln 4, for 2,000+ steps on a 4x4 torus), probes only (rewards are zero)",
    ),
    "test": Protocol(
        "test",
        pretrain_steps=6,
        batch_size=8,
        encoder=EncoderConfig(channels=8, strides=(2, 2), feature_dim=32),
        td3bc_steps=20,
        td3bc_batch=32,
        end_to_end_steps=4,
        end_to_end_batch=8,
        eval_episodes=1,
        probe_states=3,
        probe_contents=2,
        probe_mlp=False,
        checkpoint_every=3,
        notes="a few steps of every stage, for tests",
    ),
}


def get_protocol(name: str) -> Protocol:
    if name not in PROTOCOLS:
        raise UnknownNameError("protocol", name, PROTOCOLS)
    return PROTOCOLS[name]
