"""Embedding a whole dataset once with a frozen learner (the offline RL then trains on vectors)."""

from __future__ import annotations

import numpy as np
import torch

from exobench.datasets.loader import Sampler
from exobench.harness.encoders import random_shift
from exobench.harness.learners.base import Learner


@torch.no_grad()
def embed_dataset(
    learner: Learner,
    dataset,
    frame_stack: int = 3,
    batch_size: int = 256,
    device: str = "cpu",
    augmented_copies: int = 0,
    seed: int = 0,
    progress: bool = False,
    rows: np.ndarray | None = None,
) -> np.ndarray:
    """Features of every observation, ``(1 + augmented_copies, N_obs, d)`` float32.

    Row ``i`` is phi of the frame stack ending at observation ``i``. With
    ``augmented_copies`` the same frames are also embedded after random shifts
    (augmentation-aware training samples one of the versions per transition). With
    ``rows``, only those observations are embedded (output row j is observation ``rows[j]``).
    """
    from tqdm.auto import tqdm

    learner.eval().to(device)
    n = dataset.num_observations
    wanted = np.arange(n) if rows is None else np.asarray(rows, np.int64)
    needs_pixels = learner.uses_pixels
    sampler = Sampler(dataset, 1, frame_stack, 1, seed) if needs_pixels else None
    states = dataset._gather("observations/state")
    episode = np.searchsorted(dataset.obs_offsets, np.arange(n), side="right") - 1
    start = dataset.obs_offsets[episode]
    generator = torch.Generator(device=device).manual_seed(seed)
    out = np.zeros((1 + augmented_copies, len(wanted), learner.feature_dim), np.float32)
    chunks = range(0, len(wanted), batch_size)
    for i in tqdm(chunks, desc=f"embed {learner.name}", unit="batch", disable=not progress):
        part = wanted[i : i + batch_size]
        state = torch.from_numpy(states[part]).to(device)
        obs = torch.from_numpy(sampler.stack(part, start[part])).to(device) if sampler else None
        out[0, i : i + len(part)] = learner.represent(obs, state).cpu().numpy()
        for v in range(augmented_copies):
            shifted = random_shift(obs, learner.spec.aug_pad, generator) if obs is not None else None
            out[1 + v, i : i + len(part)] = learner.represent(shifted, state).cpu().numpy()
    return out


def episode_of_rows(dataset) -> np.ndarray:
    """The episode index of every observation row."""
    n = dataset.num_observations
    return np.searchsorted(dataset.obs_offsets, np.arange(n), side="right") - 1
