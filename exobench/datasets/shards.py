"""The HDF5 shard format: one file per block of episodes, written atomically.

A shard holds whole episodes, as flat arrays (Minari's convention: an episode of T
steps has T+1 observations, the reset observation first)::

    observations/pixels   (N_obs, H, W, 3) uint8, chunks of 64 frames, gzip 4
    observations/state    (N_obs, n) float32
    actions               (N_steps, A) float32   action t taken in observation t
    rewards, discounts    (N_steps,) float32
    terminations, truncations (N_steps,) bool    set on an episode's last step
    episodes/obs_start    (E+1,) int64  episode e's observations: [obs_start[e], obs_start[e+1])
    episodes/step_start   (E+1,) int64  episode e's steps:        [step_start[e], step_start[e+1])
    episodes/index, episodes/seed, episodes/return, episodes/length  (E,)
    physics/qpos, physics/qvel, physics/act   (N_obs, ...) float64: the exact state of each observation
    exo/<key>             (N_obs, ...) the distractor's ground truth; text keys as int32 codes
                          with the strings in the attribute ``exo/<key>.attrs["table"]``
    exo_mask              (N_obs, H, W) bool, when asked for

The file's attributes hold ``complete=True``, the JSON of the assets shown and of what
rendered it (distractor, versions, GL renderer). No
timestamps are written, so the same episodes give the same bytes.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import h5py
import numpy as np

FORMAT_VERSION = 1
CHUNK_FRAMES = 64
COMPRESSION = {"compression": "gzip", "compression_opts": 4}


class ShardBuilder:
    """Collects the rows of a shard's episodes, then writes the file."""

    def __init__(self) -> None:
        self.pixels: list[np.ndarray] = []
        self.masks: list[np.ndarray] = []
        self.state: list[np.ndarray] = []
        self.physics: dict[str, list[np.ndarray]] = {"qpos": [], "qvel": [], "act": []}
        self.exo: dict[str, list[Any]] = {}
        self.steps: dict[str, list[np.ndarray]] = {k: [] for k in ("actions", "rewards", "discounts")}
        self.terminations: list[np.ndarray] = []
        self.truncations: list[np.ndarray] = []
        self.episodes: dict[str, list[Any]] = {"index": [], "seed": [], "return": [], "length": []}
        self.assets: dict[str, dict] = {}
        self.provenance: dict[str, Any] = {}

    def add_observation(
        self, frame: np.ndarray, state: np.ndarray, info: dict, mask: np.ndarray | None
    ) -> None:
        self.pixels.append(frame)
        self.state.append(np.asarray(state, np.float32))
        for key in self.physics:
            self.physics[key].append(info["physics"][key])
        for key, value in info.get("exo", {}).items():
            self.exo.setdefault(key, []).append(value)
        if mask is not None:
            self.masks.append(mask)

    def add_steps(self, trajectory: dict[str, np.ndarray], episode: int) -> None:
        n = len(trajectory["actions"])
        self.steps["actions"].append(np.asarray(trajectory["actions"], np.float32))
        self.steps["rewards"].append(np.asarray(trajectory["rewards"], np.float32))
        self.steps["discounts"].append(np.asarray(trajectory["discounts"], np.float32))
        last = np.zeros(n, bool)
        term, trunc = last.copy(), last.copy()
        if n:
            term[-1] = bool(trajectory["terminated"])
            trunc[-1] = bool(trajectory["truncated"])
        self.terminations.append(term)
        self.truncations.append(trunc)
        self.episodes["index"].append(episode)
        self.episodes["seed"].append(int(trajectory["seed"]))
        self.episodes["return"].append(float(np.sum(trajectory["rewards"], dtype=np.float64)))
        self.episodes["length"].append(n)

    def write(self, path: Path) -> Path:
        """Write to ``path`` atomically: a temporary file, then a rename."""
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp")
        try:
            with h5py.File(tmp, "w", track_order=True) as f:
                self._write(f)
            tmp.replace(path)
        except BaseException:
            tmp.unlink(missing_ok=True)  # never leave half a shard behind
            raise
        return path

    def _write(self, f: h5py.File) -> None:
        def put(name: str, data: np.ndarray, chunked: bool = False) -> h5py.Dataset:
            kwargs: dict[str, Any] = {"track_times": False}
            if chunked and data.size:
                kwargs.update(COMPRESSION, chunks=(min(CHUNK_FRAMES, len(data)), *data.shape[1:]))
            return f.create_dataset(name, data=data, **kwargs)

        pixels = np.stack(self.pixels)
        put("observations/pixels", pixels, chunked=True)
        put("observations/state", np.stack(self.state))
        for key, rows in self.physics.items():
            put(f"physics/{key}", np.stack(rows).astype(np.float64))
        for key, rows in self.steps.items():
            put(key, np.concatenate(rows))
        put("terminations", np.concatenate(self.terminations))
        put("truncations", np.concatenate(self.truncations))
        lengths = np.asarray(self.episodes["length"], np.int64)
        put("episodes/step_start", np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64))
        put("episodes/obs_start", np.concatenate([[0], np.cumsum(lengths + 1)]).astype(np.int64))
        put("episodes/index", np.asarray(self.episodes["index"], np.int64))
        put("episodes/seed", np.asarray(self.episodes["seed"], np.int64))
        put("episodes/return", np.asarray(self.episodes["return"], np.float64))
        put("episodes/length", lengths)
        for key, values in self.exo.items():
            if isinstance(values[0], str):
                table = sorted(set(values))
                codes = np.asarray([table.index(v) for v in values], np.int32)
                put(f"exo/{key}", codes).attrs["table"] = json.dumps(table)
            else:
                put(f"exo/{key}", np.stack([np.asarray(v) for v in values]), chunked=np.ndim(values[0]) > 0)
        if self.masks:
            put("exo_mask", np.stack(self.masks), chunked=True)
        f.attrs["format_version"] = FORMAT_VERSION
        f.attrs["assets"] = json.dumps(sorted(self.assets.values(), key=lambda a: a["id"]))
        f.attrs["provenance"] = json.dumps(self.provenance, sort_keys=True)
        f.attrs["complete"] = True


def shard_is_complete(path: Path) -> bool:
    """A shard exists and was closed after writing (a rename makes it appear whole)."""
    if not path.is_file():
        return False
    try:
        with h5py.File(path, "r") as f:
            return bool(f.attrs.get("complete", False))
    except OSError:
        return False
