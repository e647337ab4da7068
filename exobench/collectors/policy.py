"""Behaviour policies stored as plain tensors: loading one runs no code.

A policy file is an ``.npz`` of the SAC actor's weights (``latent_pi.0.weight``,
..., ``mu.*``, ``log_std.*``) and one string array ``__meta__`` holding JSON
(task, quality, training step, evaluation return). ``np.load(..., allow_pickle=False)``
reads it, so a downloaded policy cannot execute anything. The forward pass is
SAC's: a ReLU MLP, a Gaussian with log-std clipped to [-20, 2], tanh squashing,
rescaled to the action bounds.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from exobench.errors import ConfigError

LOG_STD_MIN, LOG_STD_MAX = -20.0, 2.0
META_KEY = "__meta__"


class Policy:
    """A behaviour policy: SAC's actor in NumPy, or uniform random actions.

    Args:
        weights: the actor's arrays by name; None for the uniform random policy.
        low, high: the action bounds.
        meta: what the policy is (task, quality, step, returns).
        random_share: the probability of a uniform random action at each step
            (the paper's coverage study mixes 10-50%).
    """

    def __init__(
        self,
        weights: dict[str, np.ndarray] | None,
        low: np.ndarray,
        high: np.ndarray,
        meta: dict[str, Any] | None = None,
        random_share: float = 0.0,
    ):
        if not 0.0 <= random_share <= 1.0:
            raise ConfigError(f"random_share must lie in [0, 1]; got {random_share}")
        self.low, self.high = np.asarray(low, np.float64), np.asarray(high, np.float64)
        self.meta = dict(meta or {})
        self.random_share = float(random_share)
        self.layers: list[tuple[np.ndarray, np.ndarray]] = []
        if weights is not None:
            hidden = sorted(
                {
                    int(k.split(".")[1])
                    for k in weights
                    if k.startswith("latent_pi.") and k.endswith(".weight")
                }
            )
            self.layers = [
                (
                    weights[f"latent_pi.{i}.weight"].astype(np.float64),
                    weights[f"latent_pi.{i}.bias"].astype(np.float64),
                )
                for i in hidden
            ]
            self.mu = (weights["mu.weight"].astype(np.float64), weights["mu.bias"].astype(np.float64))
            self.log_std = (
                weights["log_std.weight"].astype(np.float64),
                weights["log_std.bias"].astype(np.float64),
            )

    @property
    def is_random(self) -> bool:
        return not self.layers

    @classmethod
    def uniform(cls, low: np.ndarray, high: np.ndarray, **meta: Any) -> Policy:
        return cls(None, low, high, {"quality": "random", **meta})

    def _dist(self, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        h = np.asarray(state, np.float64)
        for w, b in self.layers:
            h = np.maximum(h @ w.T + b, 0.0)
        mean = h @ self.mu[0].T + self.mu[1]
        log_std = np.clip(h @ self.log_std[0].T + self.log_std[1], LOG_STD_MIN, LOG_STD_MAX)
        return mean, log_std

    def act(self, state: np.ndarray, rng: np.random.Generator, deterministic: bool = False) -> np.ndarray:
        """One action; stochastic (as collected) unless ``deterministic``."""
        if self.is_random or (self.random_share > 0 and rng.random() < self.random_share):
            return rng.uniform(self.low, self.high)
        mean, log_std = self._dist(state)
        u = mean if deterministic else mean + np.exp(log_std) * rng.standard_normal(mean.shape)
        squashed = np.tanh(u)
        return self.low + (squashed + 1.0) * 0.5 * (self.high - self.low)

    def with_random_share(self, share: float) -> Policy:
        """The same policy mixing in uniform random actions with probability ``share``."""
        out = Policy(None, self.low, self.high, {**self.meta, "random_share": share}, share)
        out.layers = self.layers
        if self.layers:
            out.mu, out.log_std = self.mu, self.log_std
        return out

    # -- files -------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        if self.is_random:
            raise ConfigError("the uniform random policy has no weights to save")
        arrays: dict[str, np.ndarray] = {}
        for i, (w, b) in enumerate(self.layers):
            arrays[f"latent_pi.{2 * i}.weight"], arrays[f"latent_pi.{2 * i}.bias"] = w, b
        arrays["mu.weight"], arrays["mu.bias"] = self.mu
        arrays["log_std.weight"], arrays["log_std.bias"] = self.log_std
        meta = {**self.meta, "low": self.low.tolist(), "high": self.high.tolist()}
        return save_weights(path, {k: v.astype(np.float32) for k, v in arrays.items()}, meta)

    @classmethod
    def load(cls, path: str | Path, random_share: float = 0.0) -> Policy:
        weights, meta = load_weights(path)
        try:
            return cls(weights, np.asarray(meta["low"]), np.asarray(meta["high"]), meta, random_share)
        except KeyError as err:
            raise ConfigError(f"{path} is not an exobench policy file: missing {err}") from None


def save_weights(path: str | Path, arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> Path:
    """Write arrays + JSON metadata atomically (temporary file, then rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as fh:
        np.savez(fh, **arrays, **{META_KEY: np.array(json.dumps(meta))})
    tmp.replace(path)
    return path


def load_weights(path: str | Path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Read a weights file without unpickling anything."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"policy file {path} not found")
    try:
        data = np.load(path, allow_pickle=False)
        if not isinstance(data, np.lib.npyio.NpzFile):
            raise ValueError("not an .npz archive of named arrays")
        with data:
            arrays = {k: data[k] for k in data.files if k != META_KEY}
            meta = json.loads(str(data[META_KEY])) if META_KEY in data.files else {}
    except (ValueError, OSError, zipfile.BadZipFile, json.JSONDecodeError) as err:
        raise ConfigError(f"{path} is not a readable policy file: {err}") from None
    return arrays, meta


def actor_arrays(sb3_model) -> dict[str, np.ndarray]:
    """The SAC actor's tensors of a stable-baselines3 model, as NumPy arrays."""
    state = sb3_model.policy.actor.state_dict()
    return {k: v.detach().cpu().numpy() for k, v in state.items() if not k.startswith("features_extractor")}
