"""Offline datasets of the gridworlds, in the dm_control datasets' HDF5 format.

A uniformly random policy, rolled out for all episodes at once with numpy, then
rendered and written shard by shard with :class:`~exobench.datasets.shards.ShardBuilder`,
so :func:`exobench.datasets.load` reads the result unchanged::

    observations/pixels  (N_obs, size*cell_px, 2*size*cell_px, 3) uint8  task grid | exo grid
    observations/state   (N_obs, 4) float32   agent row, col, block row, col, / (size - 1)
    actions              (N_steps, 4) float32 one-hot (0 up, 1 down, 2 left, 3 right)
    rewards 0, discounts 1, truncations on each episode's last step (a time limit)
    physics/qpos         (N_obs, 4) float64   agent row, col, block row, col (exact cells)
    physics/qvel, physics/act (N_obs, 0)
    exo/row, exo/col, exo/cell (N_obs,) int64 the exogenous object (cell = row * size + col)

Probe labels: agent cell ``qpos[:, 0] * size + qpos[:, 1]``, block cell
``qpos[:, 2] * size + qpos[:, 3]``, exogenous cell ``exo/cell``.

Episodes are 100 steps by default: longer than the multi-step inverse model's
horizon (the sampler's ``max_k`` 15) and than the walk's mixing time on an 8x8 grid
(about ``size**2`` steps), so an episode visits much of the grid, yet short enough
that 500k steps hold 5000 independent starts. Episode ``e`` is reset from
``episode_seed(seed, e, "gridworld")`` (stored in ``episodes/seed``) and its actions
come from that seed's own generator, so an episode does not depend on how many others
are made, and :class:`~exobench.gridworld.envs.GridworldEnv` replays it exactly.
"""

from __future__ import annotations

import json
import multiprocessing
import shlex
import shutil
import sys
from dataclasses import asdict, dataclass
from importlib import metadata as importlib_metadata
from pathlib import Path
from typing import Any

import numpy as np

from exobench._version import __version__
from exobench.datasets.shards import FORMAT_VERSION, ShardBuilder
from exobench.envs.seeding import dataset_rng, episode_seed
from exobench.errors import ConfigError
from exobench.gridworld.envs import (
    STEPS,
    cell_of,
    check_cell_px,
    check_size,
    check_task,
    episode_rngs,
    exo_moves,
    exo_step,
    initial_state,
    render,
    tiles,
)

EPISODE_LENGTH = 100
EPISODES_PER_SHARD = 500  # 50k steps (about 300 MB of 8x8 frames before gzip) per shard
SUITE = "gridworld"
VARIANT = "exo-walk"
DISTRACTOR = {
    "kind": "gridworld-exo-walk",
    "layout": "side",
    "summary": "one object on a second grid of the same size, beside the task grid; each step it stays or "
    "moves up/down/left/right uniformly (wrapping), from its own generator",
}


@dataclass(frozen=True)
class GridworldSpec:
    """One gridworld dataset: task, grid size, length and rendering, and the seed."""

    task: str
    size: int
    samples: int = 500_000
    seed: int = 0
    episode_length: int = EPISODE_LENGTH
    cell_px: int = 4
    episodes_per_shard: int = EPISODES_PER_SHARD
    action_repeat: int = 1  # read by release cards of the dm_control datasets

    def __post_init__(self) -> None:
        check_task(self.task)
        check_size(self.size)
        check_cell_px(self.cell_px)
        for name in ("samples", "episode_length", "episodes_per_shard"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
                raise ConfigError(f"{name} must be a positive integer, got {value!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int | np.integer) or self.seed < 0:
            raise ConfigError(f"seed must be a non-negative integer, got {self.seed!r}")

    @property
    def id(self) -> str:
        return f"gridworld-{self.task}-{self.size}x{self.size}-{VARIANT}-random"

    @property
    def episodes(self) -> int:
        return -(-self.samples // self.episode_length)

    @property
    def lengths(self) -> np.ndarray:
        """Steps per episode: all ``episode_length``, the last cut so the total is ``samples``."""
        lengths = np.full(self.episodes, self.episode_length, np.int64)
        lengths[-1] = self.samples - self.episode_length * (self.episodes - 1)
        return lengths

    @property
    def frame_shape(self) -> list[int]:
        return [self.size * self.cell_px, 2 * self.size * self.cell_px, 3]


@dataclass(frozen=True)
class Rollout:
    """Every episode's cells, ``(E, T + 1, 2)`` int64, and actions ``(E, T)`` int64 (full length T)."""

    agent: np.ndarray
    block: np.ndarray
    exo: np.ndarray
    actions: np.ndarray
    seeds: np.ndarray


def rollout(spec: GridworldSpec, episodes: range | None = None) -> Rollout:
    """Roll the random policy out for ``episodes`` (all by default), vectorised across them."""
    episodes = range(spec.episodes) if episodes is None else episodes
    n, size, length = len(episodes), spec.size, spec.episode_length
    seeds = np.array([episode_seed(spec.seed, e, "gridworld") for e in episodes], np.int64)
    agent = np.empty((n, length + 1, 2), np.int64)
    block = np.empty_like(agent)
    exo_u = np.empty((n, length + 1))
    actions = np.empty((n, length), np.int64)
    for i, s in enumerate(seeds):
        rngs = episode_rngs(int(s))
        agent[i, 0], block[i, 0] = initial_state(rngs["init"], size)
        exo_u[i] = rngs["exo"].random(length + 1)
        actions[i] = dataset_rng(int(s), "gridworld-policy").integers(4, size=length)
    exo = np.empty_like(agent)
    exo[:, 0] = cell_of(exo_u[:, 0], size)
    moves = exo_moves(exo_u[:, 1:])
    step = STEPS[spec.task]
    for t in range(length):
        agent[:, t + 1], block[:, t + 1] = step(agent[:, t], block[:, t], actions[:, t], size)
        exo[:, t + 1] = exo_step(exo[:, t], moves[:, t], size)
    return Rollout(agent, block, exo, actions, seeds)


def _provenance(spec: GridworldSpec) -> dict[str, Any]:
    return {
        "distractor": DISTRACTOR,
        "frame_shape": spec.frame_shape,
        "versions": versions(),
        "renderer": renderer(spec),
    }


def versions() -> dict[str, str]:
    """Versions of what the frames depend on (exobench, numpy, h5py)."""
    out = {"exobench": __version__}
    for dist in ("numpy", "h5py"):
        try:
            out[dist] = importlib_metadata.version(dist)
        except importlib_metadata.PackageNotFoundError:
            out[dist] = "not installed"
    return out


def renderer(spec: GridworldSpec) -> dict[str, Any]:
    """The renderer record ``exobench show`` and release cards print (no GL: a numpy palette)."""
    return {
        "mujoco_gl": "none",
        "gl_renderer": "numpy palette",
        "profile": {"name": f"gridworld-{spec.cell_px}px", "cell_px": spec.cell_px},
        "mask_method": "none",
    }


def write_shard(job: tuple[GridworldSpec, int, str]) -> tuple[str, int]:
    """Roll out, render and write shard ``index`` of ``spec`` to ``path``; return (path, frames)."""
    spec, index, path = job
    first = index * spec.episodes_per_shard
    episodes = range(first, min(first + spec.episodes_per_shard, spec.episodes))
    r = rollout(spec, episodes)
    lengths = spec.lengths[first : first + len(episodes)]
    keep = np.concatenate([np.arange(k + 1) + i * (spec.episode_length + 1) for i, k in enumerate(lengths)])
    flat = {k: getattr(r, k).reshape(-1, 2)[keep] for k in ("agent", "block", "exo")}
    qpos = np.concatenate([flat["agent"], flat["block"]], axis=1).astype(np.float64)
    builder = ShardBuilder()
    # Whole arrays at once: ShardBuilder stacks its per-row lists, so views of the rows will do.
    builder.pixels = list(
        render(flat["agent"], flat["block"], flat["exo"], spec.size, spec.cell_px, tiles(spec.cell_px))
    )
    builder.state = list((qpos / (spec.size - 1)).astype(np.float32))
    builder.physics = {
        "qpos": list(qpos),
        "qvel": list(np.zeros((len(qpos), 0))),
        "act": list(np.zeros((len(qpos), 0))),
    }
    exo = flat["exo"]
    builder.exo = {
        "row": list(exo[:, 0]),
        "col": list(exo[:, 1]),
        "cell": list(exo[:, 0] * spec.size + exo[:, 1]),
    }
    eye = np.eye(4, dtype=np.float32)
    for i, (e, k) in enumerate(zip(episodes, lengths, strict=True)):
        builder.add_steps(
            {
                "actions": eye[r.actions[i, :k]],
                "rewards": np.zeros(k, np.float32),
                "discounts": np.ones(k, np.float32),
                "terminated": False,
                "truncated": True,
                "seed": int(r.seeds[i]),
            },
            e,
        )
    builder.provenance = _provenance(spec)
    try:
        builder.write(Path(path))
    except OSError as err:
        raise ConfigError(
            f"cannot write {path}: {err.strerror or err}; free some space or pick another out"
        ) from None
    return path, len(qpos)


def _shard_name(index: int) -> str:
    return f"shard_{index:04d}.h5"


def _metadata(spec: GridworldSpec, shards: list[str], command: str) -> dict[str, Any]:
    """metadata.json: the keys of the dm_control datasets' metadata, and the gridworld's own."""
    lengths = spec.lengths
    return {
        "format": "exobench-hdf5",
        "format_version": FORMAT_VERSION,
        "dataset_id": spec.id,
        "spec": asdict(spec),
        "suite": SUITE,
        "task": f"gridworld-{spec.task}-{spec.size}x{spec.size}",
        "variant": VARIANT,
        "quality": "random",
        "distractor": DISTRACTOR,
        "episodes": len(lengths),
        "steps": int(lengths.sum()),
        "observations": int(lengths.sum() + len(lengths)),
        "frame_shape": spec.frame_shape,
        "return": {"mean": 0.0, "std": 0.0, "min": 0.0, "max": 0.0},
        "shards": shards,
        "behaviour_policy": None,
        "trajectory_seeds": "episode k: GridworldEnv.reset(seed=episode_seed(seed, k, 'gridworld')), "
        "actions uniform from dataset_rng(that seed, 'gridworld-policy')",
        "versions": versions(),
        "renderer": renderer(spec),
        "assets": [],
        "command": command,
        "action_space": {"type": "discrete", "n": 4},
        "gridworld": {
            "task": spec.task,
            "size": spec.size,
            "cell_px": spec.cell_px,
            "episode_length": spec.episode_length,
            "actions": ["up", "down", "left", "right"],
            "labels": {
                "agent_cell": "physics/qpos[:, 0] * size + physics/qpos[:, 1]",
                "block_cell": "physics/qpos[:, 2] * size + physics/qpos[:, 3]",
                "exo_cell": "exo/cell",
            },
        },
    }


def _preview(folder: Path, shard: Path, spec: GridworldSpec) -> None:
    import h5py

    from exobench.render.media import contact_sheet, save_png

    with h5py.File(shard, "r") as f:
        starts, pixels = f["episodes/obs_start"][()], f["observations/pixels"]
        rows = []
        for e in range(min(4, len(starts) - 1)):
            picks = np.linspace(starts[e], starts[e + 1] - 1, 8).round().astype(int)
            rows.append([pixels[int(i)] for i in picks])
    tmp = folder / "preview.tmp.png"
    save_png(tmp, contact_sheet(rows, scale=max(1, 64 // spec.frame_shape[0])))
    tmp.replace(folder / "preview.png")


def _clear(folder: Path) -> None:
    """Remove what a previous run wrote: metadata first, so a crash leaves a partial dataset."""
    (folder / "metadata.json").unlink(missing_ok=True)
    for path in [*folder.glob("shard_*.h5*"), folder / "preview.png", folder / "metadata.json.tmp"]:
        path.unlink(missing_ok=True)
    shutil.rmtree(folder / "_cache", ignore_errors=True)  # a stale pixel cache of the same shape


def generate_gridworld(
    task: str,
    size: int,
    samples: int = 500_000,
    seed: int = 0,
    out: str | Path = "datasets",
    episode_length: int = EPISODE_LENGTH,
    cell_px: int = 4,
    episodes_per_shard: int = EPISODES_PER_SHARD,
    workers: int = 1,
    overwrite: bool = False,
    command: str | None = None,
) -> Path:
    """Write a random-policy dataset of ``task`` (push or pull) at ``size`` under ``out``; return its folder.

    ``samples`` is the number of steps (transitions). The folder is
    ``out/gridworld-<task>-<size>x<size>-exo-walk-random``; a finished one (with
    ``metadata.json``) is refused unless ``overwrite=True``, a partial one is redone.
    Shards are written atomically and ``metadata.json`` last. The bytes depend only on
    the arguments (and the numpy/h5py versions), not on ``workers``.
    """
    spec = GridworldSpec(task, size, samples, seed, episode_length, cell_px, episodes_per_shard)
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ConfigError(f"workers must be a positive integer, got {workers!r}")
    from exobench.datasets.generate import dataset_state

    folder = Path(out) / spec.id
    if dataset_state(folder) == "complete" and not overwrite:
        raise ConfigError(
            f"{folder} is a finished dataset: pass overwrite=True to replace it, or pick another out"
        )
    try:
        folder.mkdir(parents=True, exist_ok=True)
        _clear(folder)
    except OSError as err:
        raise ConfigError(f"cannot write to {folder}: {err}; pick another out") from None
    command = command or " ".join(shlex.quote(a) for a in sys.argv)
    n_shards = -(-spec.episodes // spec.episodes_per_shard)
    jobs = [(spec, i, str(folder / _shard_name(i))) for i in range(n_shards)]
    if workers > 1 and n_shards > 1:
        with multiprocessing.get_context("spawn").Pool(min(workers, n_shards)) as pool:
            list(pool.imap_unordered(write_shard, jobs))
    else:
        for job in jobs:
            write_shard(job)
    shards = [_shard_name(i) for i in range(n_shards)]
    _preview(folder, folder / shards[0], spec)
    tmp = folder / "metadata.json.tmp"
    tmp.write_text(json.dumps(_metadata(spec, shards, command), indent=2))
    tmp.replace(folder / "metadata.json")
    return folder
