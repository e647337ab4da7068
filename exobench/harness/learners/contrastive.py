"""Contrastive baselines: CURL (augmentation), DRIML and HOMER (time)."""

from __future__ import annotations

import copy

import torch
import torch.nn.functional as F
from torch import nn

from exobench.harness.encoders import mlp
from exobench.harness.learners.base import Learner, LearnerSpec, register_learner


@register_learner("curl")
class CURL(Learner):
    """CURL: InfoNCE between two random shifts of x_t, a bilinear score, a momentum key encoder.

    Laskin et al., *CURL: Contrastive Unsupervised Representations for RL*, ICML 2020.
    Queries from the online encoder, keys from an exponential-moving-average copy
    (tau 0.05, as CURL's DMC setting), score ``q^T W k``, the other samples of the batch
    as negatives. CURL's crops are replaced by the shared random shift (pad 4), as in
    DrQ-style pipelines; CURL is otherwise trained jointly with SAC, here alone.
    """

    reference = "Laskin et al. 2020 (ICML)"
    needs = ("obs",)
    k_max = 1
    tau = 0.05

    def __init__(self, spec: LearnerSpec):
        super().__init__(spec)
        d = self.encoder.feature_dim
        self.W = nn.Parameter(torch.rand(d, d) * 0.01)
        self.key_encoder = copy.deepcopy(self.encoder).requires_grad_(False)

    def loss(self, batch):
        obs = batch["obs"]
        q = self.encoder(self.augment(obs))
        with torch.no_grad():
            k = self.key_encoder(self.augment(obs))
        logits = q @ self.W @ k.T
        logits = logits - logits.max(1, keepdim=True).values
        labels = torch.arange(len(q), device=q.device)
        loss = F.cross_entropy(logits, labels)
        accuracy = float((logits.argmax(1) == labels).float().mean())
        return loss, {"loss": loss.item(), "accuracy": accuracy}

    @torch.no_grad()
    def after_update(self) -> None:
        for p, kp in zip(self.encoder.parameters(), self.key_encoder.parameters(), strict=True):
            kp.lerp_(p, self.tau)


@register_learner("driml")
class DRIML(Learner):
    """DRIML: action-conditioned InfoNCE between local features of x_t and global features of x_{t+k}.

    Mazoure et al., *Deep Reinforcement and InfoMax Learning*, NeurIPS 2020. Each spatial
    cell of x_t's last conv map, with a_t, scores x_{t+k}'s global feature (its
    256-d encoding) against the other samples' (in-batch negatives); the loss averages
    over cells. k is drawn as for ACRO (1..max_k; DRIML's paper uses k = 1 by default).
    DRIML's global-global and local-local terms are left out (the paper's ablations show
    local-global as the main term).
    """

    reference = "Mazoure et al. 2020 (NeurIPS)"

    def __init__(self, spec: LearnerSpec):
        super().__init__(spec)
        c = self.encoder.conv_shape[0]
        d = self.encoder.feature_dim
        self.local = nn.Conv2d(c + spec.action_dim, d, 1)
        self.glob = mlp([d, spec.hidden, d])

    def loss(self, batch):
        obs, nxt = self.augment(batch["obs"]), self.augment(batch["next_obs"])
        fmap = self.encoder.conv_map(obs)  # (B, C, h, w)
        b, _, h, w = fmap.shape
        action = batch["action"][:, :, None, None].expand(-1, -1, h, w)
        local = self.local(torch.cat([fmap, action], 1)).flatten(2)  # (B, d, hw)
        target = self.glob(self.encoder(nxt))  # (B, d)
        scores = torch.einsum("idl,jd->lij", local, target) / local.shape[1] ** 0.5  # (hw, B, B)
        labels = torch.arange(b, device=obs.device).repeat(h * w)
        loss = F.cross_entropy(scores.reshape(-1, b), labels)
        accuracy = float((scores.reshape(-1, b).argmax(1) == labels).float().mean())
        return loss, {"loss": loss.item(), "accuracy": accuracy}


@register_learner("homer")
class HOMER(Learner):
    """HOMER: tell real transitions (x_t, a_t, x_{t+1}) from ones with x_{t+1} taken from another sample.

    Misra et al., *Kinematic State Abstraction and Provably Efficient Rich-Observation RL*,
    ICML 2020. A classifier on [phi(x_t), a_t, psi(x')] with a bottleneck on psi: the
    next observation's encoding goes through a softmax over ``bottleneck`` abstract
    states (HOMER's discrete abstraction, here 64 with Gumbel-free softmax relaxation).
    Negatives: x' of another sample of the batch (one per positive). The frozen
    representation is phi (the shared encoder).
    """

    reference = "Misra et al. 2020 (ICML)"
    k_max = 1
    bottleneck = 64

    def __init__(self, spec: LearnerSpec):
        super().__init__(spec)
        d = self.encoder.feature_dim
        self.abstraction = nn.Linear(d, self.bottleneck)
        self.classifier = mlp([d + spec.action_dim + self.bottleneck, spec.hidden, 1])

    def loss(self, batch):
        obs, nxt = self.augment(batch["obs"]), self.augment(batch["next_obs"])
        both = self.encoder(torch.cat([obs, nxt]))
        z, z_next = both[: len(obs)], both[len(obs) :]
        psi = F.softmax(self.abstraction(z_next), -1)
        fake = psi.roll(1, dims=0)
        a = batch["action"]
        logits = self.classifier(
            torch.cat([torch.cat([z, a, psi], -1), torch.cat([z, a, fake], -1)])
        ).squeeze(-1)
        labels = torch.cat([torch.ones(len(z)), torch.zeros(len(z))]).to(logits.device)
        loss = F.binary_cross_entropy_with_logits(logits, labels)
        accuracy = float(((logits > 0).float() == labels).float().mean())
        return loss, {"loss": loss.item(), "accuracy": accuracy}
