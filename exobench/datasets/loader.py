"""Reading an exobench dataset: episodes, a D4RL-style view, and a training sampler.

Random access into gzip chunks is slow (about one batch of 256 a second), so
:meth:`Dataset.pixels` decompresses the frames once into an uncompressed ``.npy``
next to the dataset and memory-maps it: batches are then gathered from the page
cache, and resident memory does not grow with the dataset.
"""

from __future__ import annotations

import json
import os
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from exobench.errors import ConfigError

STEP_KEYS = ("actions", "rewards", "discounts", "terminations", "truncations")
CACHE_CHUNK = 1024


@dataclass(frozen=True)
class _Shard:
    path: Path
    obs_start: np.ndarray  # within the shard
    step_start: np.ndarray


class Dataset:
    """An exobench dataset folder (metadata.json + shard_*.h5)."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        meta = self.path / "metadata.json"
        if not meta.is_file():
            raise ConfigError(f"{self.path} is not a finished exobench dataset: it has no metadata.json")
        self.metadata: dict[str, Any] = json.loads(meta.read_text())
        self.shards: list[_Shard] = []
        for name in self.metadata["shards"]:
            shard = self.path / name
            if not shard.is_file():
                raise ConfigError(
                    f"{shard} is missing: the dataset is incomplete (run exobench verify or regenerate)"
                )
            with h5py.File(shard, "r") as f:
                self.shards.append(_Shard(shard, f["episodes/obs_start"][()], f["episodes/step_start"][()]))
        lengths = np.concatenate([np.diff(s.step_start) for s in self.shards]).astype(np.int64)
        self.lengths = lengths
        self.obs_offsets = np.concatenate([[0], np.cumsum(lengths + 1)]).astype(np.int64)
        self.step_offsets = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)
        self._where = [(i, e) for i, s in enumerate(self.shards) for e in range(len(s.step_start) - 1)]

    def __len__(self) -> int:
        return len(self.lengths)

    @property
    def num_steps(self) -> int:
        return int(self.step_offsets[-1])

    @property
    def num_observations(self) -> int:
        return int(self.obs_offsets[-1])

    def episode(self, index: int, pixels: bool = True) -> dict[str, np.ndarray]:
        """Episode ``index``: observations (T+1 rows), steps (T rows), physics and exo ground truth."""
        shard_index, e = self._where[index]
        shard = self.shards[shard_index]
        o0, o1 = int(shard.obs_start[e]), int(shard.obs_start[e + 1])
        s0, s1 = int(shard.step_start[e]), int(shard.step_start[e + 1])
        out: dict[str, np.ndarray] = {}
        with h5py.File(shard.path, "r") as f:
            if pixels:
                out["pixels"] = f["observations/pixels"][o0:o1]
            out["state"] = f["observations/state"][o0:o1]
            for key in STEP_KEYS:
                out[key] = f[key][s0:s1]
            for key in ("qpos", "qvel", "act"):
                out[f"physics/{key}"] = f[f"physics/{key}"][o0:o1]
            for key, ds in f["exo"].items() if "exo" in f else ():
                values = ds[o0:o1]
                if "table" in ds.attrs:
                    table = json.loads(ds.attrs["table"])
                    values = np.asarray([table[v] for v in values])
                out[f"exo/{key}"] = values
            if "exo_mask" in f:
                out["exo_mask"] = f["exo_mask"][o0:o1]
        return out

    def episodes(self, pixels: bool = True):
        for i in range(len(self)):
            yield self.episode(i, pixels=pixels)

    def _gather(self, key: str) -> np.ndarray:
        parts = []
        for shard in self.shards:
            with h5py.File(shard.path, "r") as f:
                parts.append(f[key][()])
        return np.concatenate(parts)

    def qlearning_dataset(self, pixels: bool = False) -> dict[str, np.ndarray]:
        """D4RL's ``qlearning_dataset``: one row per step, ``next_observations`` inside its episode.

        Observations are the state vectors, or with ``pixels=True`` the frames (from the
        memory-mapped cache). A pair never crosses an episode boundary: the next
        observation of an episode's last step is that episode's final observation.
        """
        steps = np.arange(self.num_steps)
        episode = np.searchsorted(self.step_offsets, steps, side="right") - 1
        obs_rows = self.obs_offsets[episode] + (steps - self.step_offsets[episode])
        observations = self.pixels() if pixels else self._gather("observations/state")
        out = {key: self._gather(key) for key in STEP_KEYS}
        return {
            "observations": observations[obs_rows],
            "next_observations": observations[obs_rows + 1],
            "actions": out["actions"],
            "rewards": out["rewards"],
            "terminals": out["terminations"],
            "timeouts": out["truncations"],
            "episode": episode,
        }

    def get_normalized_score(self, returns) -> np.ndarray:
        """D4RL's ``100 * (R - R_random) / (R_expert - R_random)``, from the behaviour policy's card.

        Datasets collected without a policy (quality ``random``) use the card of the
        policies exobench ships for the task.
        """
        ref = (self.metadata.get("behaviour_policy") or {}).get("reference_returns") or {}
        if not ref and self.metadata.get("task"):
            from exobench.collectors.behaviour import load_card, shipped_policies_dir

            shipped = shipped_policies_dir(self.metadata["task"])
            if shipped is not None:
                ref = load_card(shipped).get("reference_returns") or {}
        low, high = ref.get("random"), ref.get("expert")
        if low is None or high is None:
            raise ConfigError(f"{self.path} records no reference returns (its behaviour card has none)")
        return 100.0 * (np.asarray(returns, dtype=np.float64) - low) / (high - low)

    def pixels(self) -> np.memmap:
        """All frames, uncompressed and memory-mapped (written once into ``_cache/pixels.npy``)."""
        cache = self.path / "_cache" / "pixels.npy"
        shape = (self.num_observations, *self.metadata["frame_shape"])
        if cache.is_file():
            mm = np.load(cache, mmap_mode="r")
            if mm.shape == shape:
                return mm
        cache.parent.mkdir(exist_ok=True)
        tmp = cache.with_name(f"pixels.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp.npy")  # parallel runs
        mm = np.lib.format.open_memmap(tmp, mode="w+", dtype=np.uint8, shape=shape)
        row = 0
        for shard in self.shards:
            with h5py.File(shard.path, "r") as f:
                ds = f["observations/pixels"]
                for i in range(0, len(ds), CACHE_CHUNK):
                    block = ds[i : i + CACHE_CHUNK]
                    mm[row : row + len(block)] = block
                    row += len(block)
        mm.flush()
        del mm
        tmp.replace(cache)
        return np.load(cache, mmap_mode="r")

    def sampler(
        self,
        batch_size: int = 256,
        frame_stack: int = 3,
        max_k: int = 15,
        seed: int = 0,
        sequence: bool = False,
    ) -> Sampler:
        return Sampler(self, batch_size, frame_stack, max_k, seed, sequence)


class Sampler:
    """Random batches of frame-stacked ``(x_t, a_t, x_{t+k}, k)`` for representation learning.

    ``x`` is ``(B, 3 * frame_stack, H, W)`` uint8 (frames t-2, t-1, t, repeated at the
    episode start); ``k`` is uniform in 1..max_k, cut so that t+k stays in the episode
    (ACRO's multi-step inverse model). Everything is gathered from the memory map.
    Each batch also holds ``reward`` and ``discount`` of step t (a transition to t+1:
    with ``max_k > 1`` they do not belong to ``next_obs``), ``state`` and
    ``next_state`` (the state vectors of t and t+k), and with ``sequence=True``
    ``action_seq`` ``(B, max_k, A)``: a_t..a_{t+k-1}, zero after k.
    """

    def __init__(
        self,
        dataset: Dataset,
        batch_size: int,
        frame_stack: int,
        max_k: int,
        seed: int,
        sequence: bool = False,
    ):
        if batch_size < 1 or frame_stack < 1 or max_k < 1:
            raise ConfigError("batch_size, frame_stack and max_k must be positive")
        self.dataset, self.batch_size, self.frame_stack, self.max_k = dataset, batch_size, frame_stack, max_k
        self.sequence = sequence
        self.rng = np.random.default_rng(seed)
        self.frames = dataset.pixels()
        self.actions = dataset._gather("actions")
        self.rewards = dataset._gather("rewards")
        self.discounts = dataset._gather("discounts")
        self.states = dataset._gather("observations/state")

    def stack(self, obs_rows: np.ndarray, episode_start: np.ndarray) -> np.ndarray:
        offsets = np.arange(-(self.frame_stack - 1), 1)
        rows = np.maximum(obs_rows[:, None] + offsets[None, :], episode_start[:, None])
        frames = self.frames[rows.ravel()].reshape(len(obs_rows), self.frame_stack, *self.frames.shape[1:])
        b, s, h, w, c = frames.shape
        return np.ascontiguousarray(frames.transpose(0, 1, 4, 2, 3).reshape(b, s * c, h, w))

    def sample(self) -> dict[str, np.ndarray]:
        d = self.dataset
        steps = self.rng.integers(d.num_steps, size=self.batch_size)
        episode = np.searchsorted(d.step_offsets, steps, side="right") - 1
        t = steps - d.step_offsets[episode]
        room = d.lengths[episode] - t  # observation t+room is the episode's last
        k = np.minimum(self.rng.integers(1, self.max_k + 1, size=self.batch_size), room)
        start = d.obs_offsets[episode]
        batch = {
            "obs": self.stack(start + t, start),
            "action": self.actions[steps],
            "next_obs": self.stack(start + t + k, start),
            "k": k,
            "reward": self.rewards[steps],
            "discount": self.discounts[steps],
            "state": self.states[start + t],
            "next_state": self.states[start + t + k],
        }
        if self.sequence:
            offsets = np.arange(self.max_k)
            inside = offsets[None, :] < k[:, None]
            rows = np.where(inside, steps[:, None] + offsets[None, :], steps[:, None])
            batch["action_seq"] = self.actions[rows] * inside[..., None]
        return batch

    def __iter__(self):
        while True:
            yield self.sample()


def load(path: str | Path) -> Dataset:
    """Open an exobench dataset folder."""
    return Dataset(path)


def torch_dataset(dataset: Dataset, frame_stack: int = 3):
    """A map-style ``torch.utils.data.Dataset`` of steps: frame-stacked obs, action, reward, next obs, done.

    Items are gathered from the memory-mapped frames, so a ``DataLoader`` with
    workers shares the page cache instead of copying the dataset.
    """
    import torch

    class Steps(torch.utils.data.Dataset):
        def __init__(self) -> None:
            self.sampler = Sampler(dataset, 1, frame_stack, 1, 0)
            self.rewards = dataset._gather("rewards")
            self.done = dataset._gather("terminations") | dataset._gather("truncations")

        def __len__(self) -> int:
            return dataset.num_steps

        def __getitem__(self, index: int) -> dict[str, torch.Tensor]:
            if not 0 <= index < len(self):
                raise IndexError(index)
            episode = int(np.searchsorted(dataset.step_offsets, index, side="right") - 1)
            t = index - int(dataset.step_offsets[episode])
            start = np.array([dataset.obs_offsets[episode]])
            return {
                "obs": torch.from_numpy(self.sampler.stack(start + t, start)[0]),
                "action": torch.from_numpy(self.sampler.actions[index].copy()),
                "reward": torch.tensor(self.rewards[index]),
                "next_obs": torch.from_numpy(self.sampler.stack(start + t + 1, start)[0]),
                "done": torch.tensor(bool(self.done[index])),
            }

    return Steps()
