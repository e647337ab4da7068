"""Exports to the formats users already run: Minari and V-D4RL.

* **Minari** (``pip install exobench[minari]``): a dataset that ``minari.load_dataset``
  loads, with a ``Dict(pixels, state)`` observation space and the action space
  declared, images stored raw (``jpeg_encoding=False``: lossless), reference
  scores from the behaviour policy's card.
* **V-D4RL**: its 84px layout, gzip HDF5 files of flat arrays ``observation``
  (N, 3, H, W) uint8, ``action``, ``reward``, ``discount``, ``step_type`` (0 first,
  1 mid, 2 last), T+1 rows per episode with a first row of zero action and reward,
  so that V-D4RL's and ACRO's DrQ+BC loaders read exobench data unchanged.
"""

from __future__ import annotations

import os
from pathlib import Path

import h5py
import numpy as np

from exobench.datasets.loader import Dataset
from exobench.errors import ConfigError


def minari_id(dataset: Dataset, version: int = 0) -> str:
    return f"exobench/{dataset.metadata['dataset_id']}-v{version}"


def export_minari(path: str | Path, root: str | Path, version: int = 0) -> str:
    """Write ``path`` as a Minari dataset under ``root`` (MINARI_DATASETS_PATH); return its id."""
    try:
        import gymnasium as gym
        import minari
        from minari.data_collector import EpisodeBuffer
    except ImportError:
        raise ConfigError(
            "exporting to Minari needs the minari package: pip install 'exobench[minari]'"
        ) from None
    dataset = Dataset(path)
    meta = dataset.metadata
    first = dataset.episode(0)
    observation_space = gym.spaces.Dict(
        {
            "pixels": gym.spaces.Box(0, 255, first["pixels"].shape[1:], np.uint8),
            "state": gym.spaces.Box(-np.inf, np.inf, first["state"].shape[1:], np.float32),
        }
    )
    action_space = gym.spaces.Box(-1.0, 1.0, first["actions"].shape[1:], np.float32)
    buffers = []
    for i, ep in enumerate(dataset.episodes()):
        buffers.append(
            EpisodeBuffer(
                id=i,
                observations={"pixels": ep["pixels"], "state": ep["state"]},
                actions=ep["actions"],
                rewards=ep["rewards"],
                terminations=ep["terminations"],
                truncations=ep["truncations"],
            )
        )
    ref = (meta.get("behaviour_policy") or {}).get("reference_returns") or {}
    dataset_id = minari_id(dataset, version)
    import dataclasses

    import exobench  # noqa: F401 - registers the gymnasium ids

    spec = meta["spec"]
    env_spec = gym.spec(f"exobench/{meta['task']}-{meta['variant']}-v0")
    env_spec = dataclasses.replace(
        env_spec,
        kwargs={
            **env_spec.kwargs,
            "size": spec["size"],
            "profile": spec["profile"],
            "action_repeat": spec["action_repeat"],
            "seed": spec["seed"],
        },
    )
    os.environ["MINARI_DATASETS_PATH"] = str(Path(root).resolve())
    minari.create_dataset_from_buffers(
        dataset_id,
        buffers,
        env=env_spec,
        observation_space=observation_space,
        action_space=action_space,
        algorithm_name=f"exobench {meta['quality']} behaviour",
        author="exobench",
        code_permalink="exobench " + meta["versions"]["exobench"],
        description=f"{meta['task']} {meta['variant']} {meta['quality']}: {meta['distractor']['kind']}. "
        f"Made by: {meta['command']}",
        ref_min_score=ref.get("random") if ref.get("expert") is not None else None,
        ref_max_score=ref.get("expert"),
        data_format="hdf5",
        jpeg_encoding=False,
    )
    return dataset_id


def export_vd4rl(path: str | Path, out: str | Path, episodes_per_file: int = 10) -> Path:
    """Write ``path`` in V-D4RL's 84px HDF5 layout into the folder ``out``."""
    dataset = Dataset(path)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for start in range(0, len(dataset), episodes_per_file):
        rows: dict[str, list[np.ndarray]] = {
            k: [] for k in ("observation", "action", "reward", "discount", "step_type")
        }
        for i in range(start, min(start + episodes_per_file, len(dataset))):
            ep = dataset.episode(i)
            n = len(ep["actions"])
            rows["observation"].append(ep["pixels"].transpose(0, 3, 1, 2))
            zero = np.zeros((1, ep["actions"].shape[1]), np.float32)
            rows["action"].append(np.concatenate([zero, ep["actions"]]))
            rows["reward"].append(np.concatenate([[0.0], ep["rewards"]]).astype(np.float32))
            rows["discount"].append(np.concatenate([[1.0], ep["discounts"]]).astype(np.float32))
            step_type = np.ones(n + 1, np.uint8)
            step_type[0], step_type[-1] = 0, 2
            rows["step_type"].append(step_type)
        target = out / f"{dataset.metadata['dataset_id']}-{start // episodes_per_file:04d}.hdf5"
        tmp = target.with_name(target.name + ".tmp")
        with h5py.File(tmp, "w") as f:
            for key, parts in rows.items():
                f.create_dataset(key, data=np.concatenate(parts), compression="gzip", track_times=False)
        tmp.replace(target)
    return out
