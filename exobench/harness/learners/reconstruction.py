"""Predictive baselines: an autoencoder of the observation."""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from exobench.harness.learners.base import Learner, LearnerSpec, register_learner


@register_learner("autoencoder")
class Autoencoder(Learner):
    """Autoencoder: reconstruct the frame stack x_t from phi(x_t) (MSE on ``x / 255 - 0.5``).

    The decoder mirrors the encoder (a linear layer back to the conv map, then transposed
    3x3 convolutions with the encoder's strides in reverse) and is resized to the input
    by bilinear interpolation where the strides do not invert exactly. Input not
    augmented (the target is the observation itself); a small L2 penalty on phi
    (1e-6), as in SAC-AE (Yarats et al. 2021), keeps the code bounded.
    """

    reference = "cf. Yarats et al. 2021 (SAC-AE, AAAI); the paper's AE baseline"
    needs = ("obs",)
    k_max = 1

    def __init__(self, spec: LearnerSpec):
        super().__init__(spec)
        c, h, w = self.encoder.conv_shape
        self.fc = nn.Linear(self.encoder.feature_dim, c * h * w)
        layers: list[nn.Module] = []
        strides = list(spec.encoder.strides)[::-1]
        for i, stride in enumerate(strides):
            last = i == len(strides) - 1
            out = spec.obs_shape[0] if last else c
            layers.append(nn.ConvTranspose2d(c, out, 3, stride=stride, output_padding=stride - 1))
            if not last:
                layers.append(nn.ReLU())
        self.deconvs = nn.Sequential(*layers)

    def decode(self, z: torch.Tensor) -> torch.Tensor:
        c, h, w = self.encoder.conv_shape
        x = self.deconvs(F.relu(self.fc(z)).view(-1, c, h, w))
        size = self.spec.obs_shape[1:]
        if tuple(x.shape[-2:]) != tuple(size):
            x = F.interpolate(x, size=size, mode="bilinear", align_corners=False)
        return x

    def loss(self, batch):
        obs = batch["obs"]
        z = self.encoder(obs)
        target = obs.float() / 255.0 - 0.5
        recon = F.mse_loss(self.decode(z), target)
        loss = recon + 1e-6 * z.pow(2).sum(-1).mean()
        return loss, {"loss": loss.item(), "reconstruction": recon.item()}
