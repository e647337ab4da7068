"""Seeds: every random choice is a function of (base seed, episode index, purpose).

Nothing depends on the order in which environments run, so episode k of a
dataset is the same whether it is rendered first, last, or on another machine.
"""

from __future__ import annotations

import zlib

import numpy as np


def _tag(purpose: str) -> int:
    return zlib.crc32(purpose.encode())


def episode_rng(seed: int, episode: int, purpose: str) -> np.random.Generator:
    """The generator for one purpose of one episode."""
    return np.random.default_rng(np.random.SeedSequence([int(seed), int(episode), _tag(purpose)]))


def dataset_rng(seed: int, purpose: str) -> np.random.Generator:
    """The generator for choices made once per dataset (a fixed background, say)."""
    return np.random.default_rng(np.random.SeedSequence([int(seed), _tag(purpose)]))


def episode_seed(seed: int, episode: int, purpose: str) -> int:
    """A 32-bit integer seed, for libraries that take one (dm_control's RandomState)."""
    return int(episode_rng(seed, episode, purpose).integers(2**31 - 1))
