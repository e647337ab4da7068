"""``exobench generate``: behaviour trajectories once, rendered into every variant's HDF5 shards.

Each (task, quality) is collected once as physics trajectories; every variant of it
renders the same trajectories by restoring each physics state, so the variants
share actions, rewards and states exactly and differ only in exogenous information.
Shards of episodes are rendered by a backend (``exobench.datasets.backends``): a pool of
local worker processes or the tasks of a Ray cluster, one renderer per worker process,
``LP_NUM_THREADS=1``. Each shard is written atomically; its bytes depend neither on the
backend nor on the number of workers, and ``resume`` skips the shards already written.
"""

from __future__ import annotations

import inspect
import json
import shlex
import shutil
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from exobench.collectors.behaviour import behaviour_episodes, load_card, policies_dir
from exobench.collectors.trajectories import load_episode
from exobench.datasets.backends import Backend, make_backend
from exobench.datasets.shards import FORMAT_VERSION, ShardBuilder, shard_is_complete
from exobench.envs.suites import get_variant
from exobench.errors import ConfigError

EPISODES_PER_SHARD = 10


@dataclass(frozen=True)
class DatasetSpec:
    """One dataset: a task's behaviour quality rendered in one suite variant."""

    suite: str
    task: str
    variant: str
    quality: str
    episodes: int
    size: int = 84
    profile: str = "fast"
    action_repeat: int = 2
    seed: int = 0
    source: str = "embedded"
    exo_mask: bool = False
    episodes_per_shard: int = EPISODES_PER_SHARD
    random_share: float = 0.0

    @property
    def id(self) -> str:
        mix = f"-mix{self.random_share:g}" if self.random_share and self.quality != "random" else ""
        return f"{self.task}-{self.variant}-{self.quality}{mix}"

    def distractor(self) -> str | dict[str, Any]:
        """The distractor spec for exobench.make, with the asset source where the kind takes one."""
        from exobench.distractors import distractors

        spec = get_variant(self.variant).spec
        kind = spec["kind"] if isinstance(spec, dict) else spec
        base = distractors.get(kind.split("+")[0])
        if self.source != "embedded" and "source" in inspect.signature(base.__init__).parameters:
            spec = {**(spec if isinstance(spec, dict) else {"kind": spec}), "source": self.source}
        return spec


# -- workers ---------------------------------------------------------------------
_ENVS: dict[str, Any] = {}


def _env_for(spec: DatasetSpec):
    import exobench

    key = json.dumps(asdict(spec), sort_keys=True, default=str)
    if key not in _ENVS:
        for env in _ENVS.values():
            env.close()
        _ENVS.clear()
        _ENVS[key] = exobench.make(
            spec.task,
            spec.distractor(),
            size=spec.size,
            profile=spec.profile,
            seed=spec.seed,
            action_repeat=spec.action_repeat,
            exo_mask=spec.exo_mask,
        )
    return _ENVS[key]


def render_shard(job: tuple[DatasetSpec, list[str], list[int], str]) -> tuple[str, int, float]:
    """Render the episodes of one shard and write it; return (path, frames, seconds)."""
    spec, files, episodes, path = job
    try:
        return _render_shard(spec, files, episodes, path)
    except OSError as err:  # a full disk, a vanished folder: say which file, in one line
        reason = err.strerror or err
        raise ConfigError(f"cannot write {path}: {reason}; free some space or pick another --out") from None


def _render_shard(
    spec: DatasetSpec, files: list[str], episodes: list[int], path: str
) -> tuple[str, int, float]:
    start = time.perf_counter()
    env = _env_for(spec)
    builder = ShardBuilder()
    frames = 0
    for file, episode in zip(files, episodes, strict=True):
        trajectory = load_episode(file)
        for frame, state, info in env.replay(trajectory, episode):
            builder.add_observation(frame, state, info, info.get("exo_mask"))
            frames += 1
        builder.add_steps(trajectory, episode)
    builder.assets = {r.id: r.to_dict() for r in env.distractor.used_assets.values()}
    env.distractor.used_assets.clear()
    builder.provenance = _provenance(env)
    builder.write(Path(path))
    return path, frames, time.perf_counter() - start


# -- datasets --------------------------------------------------------------------
def dataset_state(folder: Path) -> str:
    """``complete`` (metadata written), ``partial`` (shards only) or ``absent``."""
    if (folder / "metadata.json").is_file():
        return "complete"
    if folder.is_dir() and any(folder.glob("shard_*.h5*")):
        return "partial"
    return "absent"


def _provenance(env) -> dict[str, Any]:
    """What rendered a shard: the distractor, frame shape, versions and GL renderer."""
    from exobench.envs.env import versions
    from exobench.render.backend import backend_info

    return {
        "distractor": env.distractor.describe(),
        "frame_shape": [*env.distractor.frame_shape(), 3],
        "versions": versions(),
        "renderer": {
            **backend_info(),
            "profile": env.profile.to_dict(),
            "mask_method": getattr(env.distractor.renderer, "mode", "none"),
        },
    }


def _metadata(
    spec: DatasetSpec, folder: Path, files: list[Path], card: dict | None, command: str, backend: Backend
) -> dict:
    import h5py

    shards = sorted(folder.glob("shard_*.h5"))
    assets: dict[str, dict] = {}
    returns, lengths = [], []
    for shard in shards:
        with h5py.File(shard, "r") as f:
            for a in json.loads(f.attrs["assets"]):
                assets[a["id"]] = a
            returns.extend(f["episodes/return"][()].tolist())
            lengths.extend(f["episodes/length"][()].tolist())
            provenance = json.loads(f.attrs["provenance"])
    quality_card = None
    if card is not None:
        quality_card = {
            "task": card["task"],
            "command": card["command"],
            "seed": card["seed"],
            "steps": card["steps"],
            "quality": card["qualities"].get(spec.quality),
            "reference_returns": card["reference_returns"],
        }
    return {
        "format": "exobench-hdf5",
        "format_version": FORMAT_VERSION,
        "dataset_id": spec.id,
        "spec": asdict(spec),
        "suite": spec.suite,
        "task": spec.task,
        "variant": spec.variant,
        "quality": spec.quality,
        "distractor": provenance["distractor"],
        "episodes": len(lengths),
        "steps": int(sum(lengths)),
        "observations": int(sum(lengths) + len(lengths)),
        "frame_shape": provenance["frame_shape"],
        "return": {
            "mean": float(np.mean(returns)),
            "std": float(np.std(returns)),
            "min": float(np.min(returns)),
            "max": float(np.max(returns)),
        },
        "shards": [s.name for s in shards],
        "behaviour_policy": quality_card,
        "trajectory_seeds": "episode k of quality q: dm_control reset from episode_seed(seed, k, 'task')",
        "versions": provenance["versions"],
        "renderer": {**provenance["renderer"], **backend.renderer_config()},
        "assets": sorted(assets.values(), key=lambda a: a["id"]),
        "command": command,
        "generation": backend.describe(),
    }


def _preview(folder: Path) -> Path:
    import h5py

    from exobench.render.media import contact_sheet, save_png

    rows = []
    for shard in sorted(folder.glob("shard_*.h5"))[:1]:
        with h5py.File(shard, "r") as f:
            starts, pixels = f["episodes/obs_start"][()], f["observations/pixels"]
            for e in range(min(4, len(starts) - 1)):
                picks = np.linspace(starts[e], starts[e + 1] - 1, 8).round().astype(int)
                rows.append([pixels[int(i)] for i in picks])
    return save_png(folder / "preview.png", contact_sheet(rows, scale=1))


def generate(
    specs: list[DatasetSpec],
    out: str | Path,
    workers: int | None = 1,
    resume: bool = False,
    overwrite: bool = False,
    policies: str | Path | None = None,
    progress: bool = True,
    command: str | None = None,
    backend: str | Backend = "local",
    address: str | None = None,
) -> GenerateReport:
    """Build every dataset of ``specs`` under ``out``; report what was written.

    ``backend`` renders the shards: ``local`` (``workers`` processes; 0 or None: all cores),
    ``ray`` (a Ray cluster: the one at ``address``, else a private local one; ``workers``
    caps the tasks running at once, 0 or None: the cluster's CPUs), or a ``Backend``,
    which the caller closes. The shards' bytes are the same whichever renders them.
    """
    out = Path(out)
    ids = [spec.id for spec in specs]
    if len(set(ids)) != len(ids):
        raise ConfigError("the same dataset is listed twice")
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".write-test"
        probe.write_text("ok")
        probe.unlink()
    except OSError as err:
        raise ConfigError(f"cannot write to the output folder {out}: {err}") from None
    command = command or " ".join(shlex.quote(a) for a in sys.argv)
    runner = make_backend(backend, workers, address)  # before any work: a bad address fails at once
    try:
        return _generate(specs, out, runner, resume, overwrite, policies, progress, command)
    finally:
        if runner is not backend:
            runner.close()


def _generate(
    specs: list[DatasetSpec],
    out: Path,
    runner: Backend,
    resume: bool,
    overwrite: bool,
    policies: str | Path | None,
    progress: bool,
    command: str,
) -> GenerateReport:
    from tqdm.auto import tqdm

    summaries: dict[str, dict[str, Any]] = {}
    trajectory_cache = out / "_trajectories"
    # Phase 1: what to render. Trajectories are collected here, once per (task, quality).
    pending: dict[str, tuple[DatasetSpec, Path, list[Path], dict | None]] = {}
    jobs = []
    for spec in specs:
        folder = out / spec.id
        state = dataset_state(folder)
        if state == "complete" and not overwrite:
            summaries[spec.id] = {"id": spec.id, "status": "exists", **_summary(folder)}
            continue
        if state != "absent" and overwrite:
            shutil.rmtree(folder)
        elif state == "partial" and not resume:
            raise ConfigError(
                f"{folder} is partly written: pass --resume to finish it or --overwrite to redo it"
            )
        folder.mkdir(parents=True, exist_ok=True)
        need_policies = spec.quality != "random" or policies is not None
        folder_policies = policies_dir(spec.task, policies) if need_policies else None
        files = behaviour_episodes(
            spec.task,
            spec.quality,
            spec.episodes,
            spec.seed,
            trajectory_cache,
            folder_policies,
            spec.action_repeat,
            spec.random_share,
            progress,
        )
        card = load_card(folder_policies) if folder_policies else None
        pending[spec.id] = (spec, folder, files, card)
        for i in range(0, len(files), spec.episodes_per_shard):
            path = folder / f"shard_{i // spec.episodes_per_shard:04d}.h5"
            if resume and shard_is_complete(path):
                continue
            episodes = list(range(i, min(i + spec.episodes_per_shard, len(files))))
            # Absolute paths: a Ray worker's working folder is not this process's.
            jobs.append((spec, [str(files[e].absolute()) for e in episodes], episodes, str(path.absolute())))
    # Phase 2: render every shard of every dataset on the pool; finish each dataset when its last shard lands.
    left = dict.fromkeys(pending, 0)
    for job in jobs:
        left[job[0].id] += 1
    frames = dict.fromkeys(pending, 0)

    def finish(dataset_id: str) -> None:
        spec, folder, files, card = pending[dataset_id]
        tmp = folder / "metadata.json.tmp"
        tmp.write_text(json.dumps(_metadata(spec, folder, files, card, command, runner), indent=2))
        tmp.replace(folder / "metadata.json")
        _preview(folder)
        summaries[dataset_id] = {
            "id": dataset_id,
            "status": "written",
            "frames_rendered": frames[dataset_id],
            **_summary(folder),
        }

    start = time.perf_counter()
    bar = tqdm(total=len(jobs), desc="render shards", unit="shard", disable=not progress)
    results = runner.map_unordered(render_shard, jobs)
    try:
        for dataset_id in [d for d, n in left.items() if n == 0]:
            finish(dataset_id)
        for path, n, _ in results:
            if not Path(path).is_file():
                raise ConfigError(
                    f"{path} was written where this process cannot see it: on a cluster of several "
                    "machines --out must be a folder that every node mounts at the same path"
                )
            dataset_id = Path(path).parent.name
            frames[dataset_id] += n
            left[dataset_id] -= 1
            bar.update(1)
            bar.set_postfix(fps=f"{sum(frames.values()) / (time.perf_counter() - start):.0f}")
            if left[dataset_id] == 0:
                finish(dataset_id)
    finally:
        results.close()  # local: running shards finish; ray: the rest are cancelled
        bar.close()
    elapsed = time.perf_counter() - start
    report = [summaries[spec.id] for spec in specs if spec.id in summaries]
    return GenerateReport(report, sum(frames.values()), elapsed)


@dataclass
class GenerateReport:
    """What ``generate`` did: one summary per dataset, and the frames rendered in how long."""

    datasets: list[dict[str, Any]]
    frames: int
    seconds: float

    @property
    def frames_per_second(self) -> float:
        return self.frames / self.seconds if self.seconds else 0.0


def _summary(folder: Path) -> dict[str, Any]:
    meta = json.loads((folder / "metadata.json").read_text())
    return {
        "episodes": meta["episodes"],
        "steps": meta["steps"],
        "return_mean": meta["return"]["mean"],
        "path": str(folder),
    }
