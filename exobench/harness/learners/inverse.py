"""ACRO and its inverse-model relatives: predict the first action from encoded observations."""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from exobench.harness.encoders import mlp
from exobench.harness.learners.base import Learner, LearnerSpec, register_learner


def _batch_parts(learner: Learner, batch: dict[str, torch.Tensor]) -> tuple[torch.Tensor, torch.Tensor]:
    obs, nxt = learner.augment(batch["obs"]), learner.augment(batch["next_obs"])
    both = learner.encoder(torch.cat([obs, nxt]))
    return both[: len(obs)], both[len(obs) :]


@register_learner("acro")
class ACRO(Learner):
    """ACRO: multi-step inverse model, predict a_t from [phi(x_t), phi(x_{t+k})], k uniform in 1..15.

    Islam et al., *Principled Offline RL in the Presence of Rich Exogenous Information*,
    ICML 2023. Head: ``Linear(2d, 256)-ReLU-Linear(256, 256)-ReLU-Linear(256, |A|)`` as in
    the released code; k is cut so that x_{t+k} stays in the episode; both frames get
    a random shift. Loss: Gaussian log-likelihood (MSE) of the action, cross-entropy for
    discrete actions (see :meth:`Learner.action_loss`).
    """

    reference = "Islam et al. 2023 (arXiv:2211.00164)"
    use_next = True
    use_k = False

    def __init__(self, spec: LearnerSpec):
        super().__init__(spec)
        d = self.encoder.feature_dim
        width = d * (2 if self.use_next else 1) + (spec.hidden // 4 if self.use_k else 0)
        if self.use_k:
            self.k_embedding = nn.Embedding(self.sample_k() + 1, spec.hidden // 4)
        self.head = mlp([width, spec.hidden, spec.hidden, spec.action_dim])

    def head_input(self, batch: dict[str, torch.Tensor]) -> torch.Tensor:
        if not self.use_next:
            return self.encoder(self.augment(batch["obs"]))
        z, z_next = _batch_parts(self, batch)
        parts = [z, z_next]
        if self.use_k:
            parts.append(self.k_embedding(batch["k"].long()))
        return torch.cat(parts, dim=-1)

    def loss(self, batch):
        predicted = self.head(self.head_input(batch))
        loss = self.action_loss(predicted, batch["action"])
        metrics = {"loss": loss.item()}
        if self.spec.discrete:
            metrics["accuracy"] = self.action_accuracy(predicted, batch["action"])
        return loss, metrics


@register_learner("inverse-1step")
class OneStepInverse(ACRO):
    """One-step inverse model: ACRO with k = 1 (Pathak et al. 2017's inverse dynamics loss).

    Same encoder, head and loss as ``acro``; only the horizon differs, which is the
    paper's first ablation.
    """

    reference = "Pathak et al. 2017 (ICML), as ablated in Islam et al. 2023"
    k_max = 1


@register_learner("bc")
class BehaviourCloning(ACRO):
    """Behaviour cloning: predict a_t from phi(x_t) alone (the paper's second ablation).

    The head sees only the current observation; the sampled x_{t+k} is not used.
    """

    reference = "Islam et al. 2023, ablation"
    use_next = False
    needs = ("obs", "action")
    k_max = 1


@register_learner("acro-kemb")
class ACROKEmbedding(ACRO):
    """ACRO with a learned embedding of k given to the head (the paper's third ablation).

    The embedding has ``hidden / 4`` dimensions and is concatenated with the two
    encodings; ACRO's released code has the same switch, off by default.
    """

    reference = "Islam et al. 2023, ablation"
    use_k = True


@register_learner("acro-seq")
class ACROSequence(Learner):
    """ACRO predicting the action sequence a_t..a_{t+k-1} with an LSTM (the paper's appendix).

    An LSTM (hidden 256) is started from a projection of [phi(x_t), phi(x_{t+k})] and
    unrolled ``max_k`` steps, each step reading the previous true action (teacher
    forcing); the loss averages the action loss over the k real steps (masked).
    """

    reference = "Islam et al. 2023, appendix (action-sequence prediction; cf. GLAMOR)"
    needs = ("obs", "action", "next_obs", "k", "action_seq")

    def __init__(self, spec: LearnerSpec):
        super().__init__(spec)
        d, h = self.encoder.feature_dim, spec.hidden
        self.init = nn.Linear(2 * d, 2 * h)
        self.lstm = nn.LSTM(spec.action_dim, h, batch_first=True)
        self.out = nn.Linear(h, spec.action_dim)

    def loss(self, batch):
        z, z_next = _batch_parts(self, batch)
        h0, c0 = torch.tanh(self.init(torch.cat([z, z_next], -1))).chunk(2, dim=-1)
        seq = batch["action_seq"]  # (B, K, A), zero past k
        previous = torch.cat([torch.zeros_like(seq[:, :1]), seq[:, :-1]], dim=1)
        hidden, _ = self.lstm(previous, (h0[None].contiguous(), c0[None].contiguous()))
        predicted = self.out(hidden)  # (B, K, A)
        steps = torch.arange(seq.shape[1], device=seq.device)[None, :]
        mask = (steps < batch["k"][:, None]).float()
        if self.spec.discrete:
            per = F.cross_entropy(predicted.flatten(0, 1), seq.argmax(-1).flatten(), reduction="none")
            per = per.view_as(mask)
        else:
            per = ((torch.tanh(predicted) - seq) ** 2).mean(-1)
        loss = (per * mask).sum() / mask.sum()
        first = self.action_loss(predicted[:, 0], seq[:, 0])
        return loss, {"loss": loss.item(), "first_action_loss": first.item()}


class VectorQuantizer(nn.Module):
    """VQ-VAE bottleneck (van den Oord et al. 2017) over ``groups`` slices of the feature.

    Codebook updated by exponential moving averages (decay 0.99), initialised from the
    first training batch's encodings, and codes unused for a while restarted at random
    encodings of the current batch (without both, every input falls on one code and the
    representation is constant); straight-through gradients; commitment weight 0.25.
    """

    def __init__(self, dim: int, groups: int = 8, codes: int = 64, decay: float = 0.99):
        super().__init__()
        if dim % groups:
            raise ValueError(f"feature_dim {dim} must be divisible by {groups} groups")
        self.groups, self.codes, self.decay, self.sub = groups, codes, decay, dim // groups
        self.register_buffer("codebook", torch.zeros(groups, codes, self.sub))
        self.register_buffer("ema_count", torch.ones(groups, codes))
        self.register_buffer("ema_sum", torch.zeros(groups, codes, self.sub))
        self.register_buffer("initialised", torch.tensor(False))

    @torch.no_grad()
    def _restart(self, zg: torch.Tensor, mask: torch.Tensor) -> None:
        """Put the codes in ``mask`` (G, C) at random encodings of the batch ``zg`` (B, G, S)."""
        for g in range(self.groups):
            dead = torch.nonzero(mask[g]).flatten()
            if len(dead):
                pick = torch.randint(0, zg.shape[0], (len(dead),), device=zg.device)
                self.codebook[g, dead] = zg[pick, g]
                self.ema_sum[g, dead] = zg[pick, g]
                self.ema_count[g, dead] = 1.0

    def forward(self, z: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        b = z.shape[0]
        zg = z.view(b, self.groups, self.sub)  # (B, G, S)
        if self.training and not bool(self.initialised):
            self._restart(zg.detach(), torch.ones(self.groups, self.codes, dtype=torch.bool, device=z.device))
            self.initialised.fill_(True)
        dist = (zg[:, :, None, :] - self.codebook[None]).pow(2).sum(-1)  # (B, G, C)
        index = dist.argmin(-1)  # (B, G)
        quantized = torch.gather(
            self.codebook[None].expand(b, -1, -1, -1), 2, index[:, :, None, None].expand(-1, -1, 1, self.sub)
        ).squeeze(2)
        if self.training:
            with torch.no_grad():
                onehot = F.one_hot(index, self.codes).float()  # (B, G, C)
                self.ema_count.mul_(self.decay).add_(onehot.sum(0), alpha=1 - self.decay)
                update = torch.einsum("bgc,bgs->gcs", onehot, zg.detach())
                self.ema_sum.mul_(self.decay).add_(update, alpha=1 - self.decay)
                n = self.ema_count.sum(-1, keepdim=True)
                count = (self.ema_count + 1e-5) / (n + self.codes * 1e-5) * n
                self.codebook.copy_(self.ema_sum / count[..., None])
                self._restart(zg.detach(), self.ema_count < 1e-3)
        commitment = F.mse_loss(zg, quantized.detach())
        out = zg + (quantized - zg).detach()
        return out.reshape(b, -1), commitment, index


@register_learner("ac-state")
class ACState(ACRO):
    """AC-State: multi-step inverse model through a vector-quantised bottleneck.

    Lamb et al., *Guaranteed Discovery of Control-Endogenous Latent States with Multi-Step
    Inverse Models*, TMLR 2023. The encoding passes a VQ bottleneck (8 groups of 64
    codes, EMA codebook, commitment 0.25) before ACRO's head; the frozen representation
    is the quantised vector. AC-State's extra k-conditioning and its latent-graph
    planning are not used here (the benchmark only needs the representation).
    """

    reference = "Lamb et al. 2023 (TMLR)"

    def __init__(self, spec: LearnerSpec):
        super().__init__(spec)
        self.quantizer = VectorQuantizer(self.encoder.feature_dim)

    def loss(self, batch):
        z, z_next = _batch_parts(self, batch)
        q = self.quantizer(torch.cat([z, z_next]))
        zq, commitment = q[0], q[1]
        predicted = self.head(torch.cat([zq[: len(z)], zq[len(z) :]], -1))
        action = self.action_loss(predicted, batch["action"])
        loss = action + 0.25 * commitment
        codes = q[2][: len(z)]
        used = sum(torch.unique(codes[:, g]).numel() for g in range(codes.shape[1])) / codes.shape[1]
        return loss, {"loss": loss.item(), "action_loss": action.item(), "codes_used": used}

    @torch.no_grad()
    def represent(self, obs, state=None):
        return self.quantizer(self.encoder(obs))[0]
