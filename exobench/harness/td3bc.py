"""TD3+BC (Fujimoto and Gu, NeurIPS 2021) on frozen features, or end to end with the encoder (DrQ+BC).

Hyper-parameters are CORL's (``algorithms/offline/td3_bc.py``): alpha 2.5, discount 0.99,
tau 0.005, policy noise 0.2 clipped at 0.5, policy delay 2, batch 256, Adam 3e-4, 256-256
MLPs, features normalised by the dataset's mean and std. (ACRO's DrQ+BC code uses the same
alpha, batch and learning rate, but 1024-unit critics and tau 0.01.) End to end, the target
critic reads a slowly updated copy of the encoder (tau as above), where DrQ-v2 feeds the
online encoder to the target; the actor reads detached features in both. The actor loss is
``-lambda * Q(s, pi(s)).mean() + mse(pi(s), a)`` with ``lambda = alpha / |Q|.mean()``.
"""

from __future__ import annotations

import copy
from dataclasses import asdict, dataclass

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from exobench.harness.encoders import ConvEncoder, mlp, random_shift


@dataclass(frozen=True)
class TD3BCConfig:
    alpha: float = 2.5
    discount: float = 0.99
    tau: float = 0.005
    policy_noise: float = 0.2
    noise_clip: float = 0.5
    policy_delay: int = 2
    batch_size: int = 256
    lr: float = 3e-4
    hidden: int = 256

    def to_dict(self) -> dict:
        return asdict(self)


class Critic(nn.Module):
    def __init__(self, dim: int, action_dim: int, hidden: int):
        super().__init__()
        self.q1 = mlp([dim + action_dim, hidden, hidden, 1])
        self.q2 = mlp([dim + action_dim, hidden, hidden, 1])

    def forward(self, s: torch.Tensor, a: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        sa = torch.cat([s, a], -1)
        return self.q1(sa), self.q2(sa)


class TD3BC:
    """The agent. ``encoder`` set: trained with the critic from pixel batches (DrQ+BC)."""

    def __init__(
        self,
        dim: int,
        action_dim: int,
        config: TD3BCConfig = TD3BCConfig(),
        device: str = "cpu",
        encoder: ConvEncoder | None = None,
        aug_pad: int = 4,
    ):
        self.config, self.device, self.aug_pad = config, torch.device(device), aug_pad
        self.actor = mlp([dim, config.hidden, config.hidden, action_dim], nn.Tanh()).to(self.device)
        self.critic = Critic(dim, action_dim, config.hidden).to(self.device)
        self.actor_target = copy.deepcopy(self.actor)
        self.critic_target = copy.deepcopy(self.critic)
        self.encoder = encoder.to(self.device) if encoder is not None else None
        critic_params = list(self.critic.parameters())
        if self.encoder is not None:
            self.encoder_target = copy.deepcopy(self.encoder)
            critic_params += list(self.encoder.parameters())
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=config.lr)
        self.critic_opt = torch.optim.Adam(critic_params, lr=config.lr)
        self.mean = torch.zeros(dim, device=self.device)
        self.std = torch.ones(dim, device=self.device)
        self.updates = 0

    def set_normalisation(self, mean: np.ndarray, std: np.ndarray) -> None:
        self.mean = torch.as_tensor(mean, dtype=torch.float32, device=self.device)
        self.std = torch.as_tensor(std, dtype=torch.float32, device=self.device)

    def features(self, x: torch.Tensor, target: bool = False) -> torch.Tensor:
        """Normalised frozen features, or (end to end) the encoder's output for pixel input."""
        if self.encoder is None:
            return (x - self.mean) / self.std
        return (self.encoder_target if target else self.encoder)(x)

    def update(self, batch: dict[str, torch.Tensor]) -> dict[str, float]:
        c = self.config
        obs, nxt = batch["obs"], batch["next_obs"]
        if self.encoder is not None:
            obs, nxt = random_shift(obs, self.aug_pad), random_shift(nxt, self.aug_pad)
        action, reward, discount = batch["action"], batch["reward"][:, None], batch["discount"][:, None]
        s = self.features(obs)
        with torch.no_grad():
            s_next = self.features(nxt, target=True)
            noise = (torch.randn_like(action) * c.policy_noise).clamp(-c.noise_clip, c.noise_clip)
            next_action = (self.actor_target(s_next) + noise).clamp(-1.0, 1.0)
            q1_t, q2_t = self.critic_target(s_next, next_action)
            target = reward + c.discount * discount * torch.min(q1_t, q2_t)
        q1, q2 = self.critic(s, action)
        critic_loss = F.mse_loss(q1, target) + F.mse_loss(q2, target)
        self.critic_opt.zero_grad(set_to_none=True)
        critic_loss.backward()
        self.critic_opt.step()
        out = {"critic_loss": critic_loss.item(), "q": q1.mean().item()}
        self.updates += 1
        if self.updates % c.policy_delay == 0:
            s_actor = s.detach()
            pi = self.actor(s_actor)
            q = self.critic.q1(torch.cat([s_actor, pi], -1))
            lam = c.alpha / q.abs().mean().detach()
            bc = F.mse_loss(pi, action)
            actor_loss = -lam * q.mean() + bc
            self.actor_opt.zero_grad(set_to_none=True)
            actor_loss.backward()
            self.actor_opt.step()
            out.update(actor_loss=actor_loss.item(), bc_loss=bc.item())
            with torch.no_grad():
                pairs = [(self.actor, self.actor_target), (self.critic, self.critic_target)]
                if self.encoder is not None:
                    pairs.append((self.encoder, self.encoder_target))
                for net, tgt in pairs:
                    for p, tp in zip(net.parameters(), tgt.parameters(), strict=True):
                        tp.lerp_(p, c.tau)
        return out

    @torch.no_grad()
    def act(self, x: torch.Tensor) -> np.ndarray:
        """Deterministic actions for a batch of features (or pixels, end to end)."""
        return self.actor(self.features(x.to(self.device))).cpu().numpy()

    def state_dict(self) -> dict:
        out = {
            "actor": self.actor.state_dict(),
            "critic": self.critic.state_dict(),
            "actor_target": self.actor_target.state_dict(),
            "critic_target": self.critic_target.state_dict(),
            "actor_opt": self.actor_opt.state_dict(),
            "critic_opt": self.critic_opt.state_dict(),
            "mean": self.mean,
            "std": self.std,
            "updates": self.updates,
        }
        if self.encoder is not None:
            out["encoder"] = self.encoder.state_dict()
            out["encoder_target"] = self.encoder_target.state_dict()
        return out

    def load_state_dict(self, state: dict) -> None:
        for key in ("actor", "critic", "actor_target", "critic_target", "actor_opt", "critic_opt"):
            getattr(self, key).load_state_dict(state[key])
        if self.encoder is not None:
            self.encoder.load_state_dict(state["encoder"])
            self.encoder_target.load_state_dict(state["encoder_target"])
        self.mean, self.std = state["mean"].to(self.device), state["std"].to(self.device)
        self.updates = int(state["updates"])


class FeatureBatches:
    """Random transitions ``(s, a, r, discount, s')`` from embedded observations (no episode crossing)."""

    def __init__(self, dataset, features: np.ndarray, seed: int, batch_size: int, device: str = "cpu"):
        self.features = features  # (V, N_obs, d): V augmented versions (V = 1: clean)
        q = dataset.qlearning_dataset()
        steps = np.arange(dataset.num_steps)
        episode = q["episode"]
        self.rows = dataset.obs_offsets[episode] + (steps - dataset.step_offsets[episode])
        self.actions = q["actions"].astype(np.float32)
        self.rewards = q["rewards"].astype(np.float32)
        self.discounts = dataset._gather("discounts").astype(np.float32)
        self.rng = np.random.default_rng(seed)
        self.batch_size, self.device = batch_size, torch.device(device)

    def sample(self) -> dict[str, torch.Tensor]:
        i = self.rng.integers(len(self.rows), size=self.batch_size)
        v = self.rng.integers(self.features.shape[0], size=self.batch_size)
        rows = self.rows[i]

        def t(x):
            return torch.as_tensor(x, device=self.device)

        return {
            "obs": t(self.features[v, rows]),
            "next_obs": t(self.features[v, rows + 1]),
            "action": t(self.actions[i]),
            "reward": t(self.rewards[i]),
            "discount": t(self.discounts[i]),
        }
