"""The image encoder every pixel learner shares, and random-shift augmentation.

The paper's encoder is DrQ-v2's conv stack: four 3x3 convolutions with 32 channels,
the first with stride 2, ReLU, on ``obs / 255 - 0.5``; ACRO's released code then maps
the flattened features to 256 with ``Linear + LayerNorm + Tanh``. ``EncoderConfig``
holds those numbers; the ``quick`` protocol uses a narrower, more strided variant
(it says so in its results).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import torch
import torch.nn.functional as F
from torch import nn


@dataclass(frozen=True)
class EncoderConfig:
    """Shape of the conv encoder: ``channels`` per layer, one stride per layer, output width."""

    channels: int = 32
    strides: tuple[int, ...] = (2, 1, 1, 1)
    feature_dim: int = 256
    layernorm_tanh: bool = True
    extra: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {**asdict(self), "strides": list(self.strides)}

    @classmethod
    def from_dict(cls, data: dict) -> EncoderConfig:
        data = dict(data)
        data["strides"] = tuple(data.get("strides", cls.strides))
        return cls(**data)


PAPER_ENCODER = EncoderConfig()


class ConvEncoder(nn.Module):
    """``(B, C, H, W)`` uint8 frames -> ``(B, feature_dim)`` features."""

    def __init__(self, obs_shape: tuple[int, int, int], config: EncoderConfig = PAPER_ENCODER):
        super().__init__()
        c, h, w = obs_shape
        layers: list[nn.Module] = []
        for i, stride in enumerate(config.strides):
            layers += [
                nn.Conv2d(c if i == 0 else config.channels, config.channels, 3, stride=stride),
                nn.ReLU(),
            ]
        self.convs = nn.Sequential(*layers).to(memory_format=torch.channels_last)
        with torch.no_grad():
            out = self.convs(torch.zeros(1, c, h, w))
        self.conv_shape = tuple(out.shape[1:])
        self.conv_dim = int(out.numel())
        head: list[nn.Module] = [nn.Linear(self.conv_dim, config.feature_dim)]
        if config.layernorm_tanh:
            head += [nn.LayerNorm(config.feature_dim), nn.Tanh()]
        self.head = nn.Sequential(*head)
        self.feature_dim = config.feature_dim

    def conv_features(self, obs: torch.Tensor) -> torch.Tensor:
        """The flattened conv output (before the linear head)."""
        return self.conv_map(obs).flatten(1)

    def conv_map(self, obs: torch.Tensor) -> torch.Tensor:
        """The last conv layer's output ``(B, C, h, w)``; channels-last inside (1.3x faster on CPUs)."""
        x = (obs.float() / 255.0 - 0.5).contiguous(memory_format=torch.channels_last)
        return self.convs(x).contiguous()

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.head(self.conv_features(obs))


def random_shift(obs: torch.Tensor, pad: int = 4, generator: torch.Generator | None = None) -> torch.Tensor:
    """DrQ's augmentation: replicate-pad by ``pad`` and crop back at a random offset, per sample.

    Integer shifts, done by slicing, so uint8 frames stay uint8 (and it is cheap on CPUs).
    """
    if pad <= 0:
        return obs
    b, _, h, w = obs.shape
    padded = F.pad(obs.float(), (pad, pad, pad, pad), mode="replicate").to(obs.dtype)
    shifts = torch.randint(
        0, 2 * pad + 1, (b, 2), generator=generator, device=generator.device if generator else "cpu"
    )
    out = torch.empty_like(obs)
    for i, (dy, dx) in enumerate(shifts.tolist()):
        out[i] = padded[i, :, dy : dy + h, dx : dx + w]
    return out


def mlp(sizes: list[int], out_act: nn.Module | None = None) -> nn.Sequential:
    """Linear layers with ReLU between them."""
    layers: list[nn.Module] = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i < len(sizes) - 2:
            layers.append(nn.ReLU())
    if out_act is not None:
        layers.append(out_act)
    return nn.Sequential(*layers)
