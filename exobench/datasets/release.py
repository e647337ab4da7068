"""Releases: an immutable, checksummed, documented copy of datasets, and its verification.

A release folder ``<dataset id>-<version>/`` holds the shards, ``metadata.json``,
``preview.png``, ``episode.gif``, ``manifest.json`` (every file's SHA-256 and size,
the schema version, versions, renderer, seeds, command, behaviour card, reference
returns), a ``README.md`` dataset card and a ``LICENSES`` file. Its id is
``exobench/<task>-<variant>-<quality>-<version>``. A version, once written, is never
rewritten: any change needs a new version.
"""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path, PurePosixPath
from typing import Any

import h5py
import numpy as np

from exobench._version import __version__
from exobench.datasets.shards import FORMAT_VERSION
from exobench.errors import ConfigError

MANIFEST_SCHEMA = 1


def sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def release_id(metadata: dict[str, Any], version: str) -> str:
    return f"exobench/{metadata['dataset_id']}-{version}"


def _check_version(version: str) -> str:
    if not (version.startswith("v") and version[1:].isdigit()):
        raise ConfigError(f"a release version looks like v0, v1, ...; got {version!r}")
    return version


def _gif(dataset: Path, target: Path, frames: int = 60) -> None:
    from PIL import Image

    from exobench.datasets.loader import Dataset

    episode = Dataset(dataset).episode(0)["pixels"][:frames]
    images = [Image.fromarray(f).resize((f.shape[1] * 2, f.shape[0] * 2), Image.NEAREST) for f in episode]
    images[0].save(target, save_all=True, append_images=images[1:], duration=40, loop=0)


def _num(value: float | None) -> str:
    return "n/a" if value is None else f"{value:.1f}"


def _card(meta: dict[str, Any], rid: str, files: dict[str, dict]) -> str:
    r = meta["return"]
    policy = meta.get("behaviour_policy") or {}
    ref = policy.get("reference_returns") or {}
    size = sum(f["size"] for f in files.values())
    renderer = meta["renderer"]
    lines = [
        f"# {rid}",
        "",
        f"An exobench offline RL dataset: **{meta['task']}** (dm_control, action repeat "
        f"{meta['spec']['action_repeat']}), behaviour quality **{meta['quality']}**, rendered in the "
        f"**{meta['variant']}** variant of the {meta['suite']} suite: "
        f"distractor `{meta['distractor']['kind']}`.",
        "",
        "![preview](preview.png) ![one episode](episode.gif)",
        "",
        "## Statistics",
        "",
        "| episodes | steps | frames | return mean | std | min | max |",
        "| ---: | ---: | --- | ---: | ---: | ---: | ---: |",
        f"| {meta['episodes']} | {meta['steps']} | {'x'.join(map(str, meta['frame_shape']))} uint8 | "
        f"{r['mean']:.1f} | {r['std']:.1f} | {r['min']:.1f} | {r['max']:.1f} |",
        "",
        f"Reference returns for normalised scores: random {_num(ref.get('random'))}, "
        f"expert {_num(ref.get('expert'))}.",
        "",
        "## How it was made",
        "",
        f"- Command: `{meta['command']}`",
        f"- Behaviour: {meta['quality']}"
        + (f", from `{policy['command']}`" if policy.get("command") else ""),
        f"- Seed {meta['spec']['seed']}; {meta['trajectory_seeds']}.",
        f"- Renderer: {renderer.get('mujoco_gl')} ({renderer.get('gl_renderer', 'unknown')}), "
        f"profile `{renderer['profile']['name']}`, background mask by {renderer.get('mask_method')}.",
        "- Versions: " + ", ".join(f"{k} {v}" for k, v in meta["versions"].items()),
        f"- Distractor assets: {len(meta['assets'])}, listed with their licences in `LICENSES`.",
        "",
        "## Load it",
        "",
        "```python",
        "import exobench.datasets as D",
        f'ds = D.load("{rid.split("/", 1)[1]}")   # this folder',
        "q = ds.qlearning_dataset()",
        "```",
        "",
        f"Check it byte for byte: `exobench verify {rid.split('/', 1)[1]}` "
        f"({len(files)} files, {size:,} bytes).",
        "",
        "## Cite",
        "",
        f"exobench {__version__}, dataset `{rid}`; and Islam et al., "
        "*Principled Offline RL in the Presence of "
        "Rich Exogenous Information*, ICML 2023.",
        "",
    ]
    return "\n".join(lines)


def _licences(meta: dict[str, Any]) -> str:
    lines = [f"Distractor assets of {meta['dataset_id']} (source, item, licence, origin)", ""]
    for a in meta["assets"]:
        lines.append(f"{a['source']}\t{a['item']}\t{a['licence']}\t{a['origin']}")
    if not meta["assets"]:
        lines.append("(none: this variant shows no distractor asset)")
    return "\n".join(lines) + "\n"


def release(dataset: str | Path, version: str, out: str | Path) -> Path:
    """Write the release of one dataset folder; return the release folder."""
    from exobench.datasets.loader import Dataset

    dataset = Path(dataset)
    meta = Dataset(dataset).metadata  # checks that it is a finished dataset
    rid = release_id(meta, _check_version(version))
    target = Path(out) / rid.split("/", 1)[1]
    if target.exists():
        raise ConfigError(f"{target} exists: a released version is immutable, release as a new version")
    tmp = target.with_name(target.name + ".tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    for name in [*meta["shards"], "metadata.json", "preview.png"]:
        shutil.copyfile(dataset / name, tmp / name)
    _gif(dataset, tmp / "episode.gif")
    (tmp / "LICENSES").write_text(_licences(meta))
    files = {p.name: {"sha256": sha256(p), "size": p.stat().st_size} for p in sorted(tmp.iterdir())}
    (tmp / "README.md").write_text(_card(meta, rid, files))
    files["README.md"] = {"sha256": sha256(tmp / "README.md"), "size": (tmp / "README.md").stat().st_size}
    manifest = {
        "schema_version": MANIFEST_SCHEMA,
        "format_version": FORMAT_VERSION,
        "id": rid,
        "version": version,
        "files": files,
        "dataset": {
            k: meta[k]
            for k in (
                "dataset_id",
                "suite",
                "task",
                "variant",
                "quality",
                "episodes",
                "steps",
                "frame_shape",
                "return",
                "versions",
                "renderer",
                "command",
                "spec",
            )
        },
        "behaviour_policy": meta.get("behaviour_policy"),
    }
    (tmp / "manifest.json").write_text(json.dumps(manifest, indent=2))
    # The manifest's own checksum, as in a SHA256SUMS file: a changed byte in it is caught too.
    (tmp / "manifest.sha256").write_text(f"{sha256(tmp / 'manifest.json')}  manifest.json\n")
    tmp.replace(target)
    return target


def _safe_name(name: str) -> bool:
    path = PurePosixPath(name)
    return not path.is_absolute() and ".." not in path.parts and len(path.parts) == 1


def verify(folder: str | Path) -> list[str]:
    """Every problem of a release: checksums, sizes, paths, schema, episode boundaries."""
    folder = Path(folder)
    problems: list[str] = []
    sums = folder / "manifest.sha256"
    if not sums.is_file():
        problems.append("manifest.sha256: missing")
    elif (folder / "manifest.json").is_file() and sums.read_text().split()[:1] != [
        sha256(folder / "manifest.json")
    ]:
        return ["manifest.json: SHA-256 does not match manifest.sha256"]
    try:
        manifest = json.loads((folder / "manifest.json").read_text())
        files = manifest["files"]
    except FileNotFoundError:
        return [f"{folder / 'manifest.json'}: missing"]
    except (json.JSONDecodeError, KeyError, TypeError) as err:
        return [f"{folder / 'manifest.json'}: not a readable manifest ({err})"]
    for name, entry in files.items():
        if not _safe_name(name):
            problems.append(f"manifest.json: file name {name!r} points outside the release")
            continue
        path = folder / name
        if not path.is_file():
            problems.append(f"{name}: missing")
        elif path.stat().st_size != entry.get("size"):
            problems.append(f"{name}: size {path.stat().st_size} != {entry.get('size')} in the manifest")
        elif sha256(path) != entry.get("sha256"):
            problems.append(f"{name}: SHA-256 does not match the manifest")
    listed = set(files) | {"manifest.json", "manifest.sha256"}
    for path in sorted(folder.iterdir()):
        if path.name not in listed:
            problems.append(f"{path.name}: not listed in the manifest")
    if problems:
        return problems
    meta = json.loads((folder / "metadata.json").read_text())
    episodes = steps = 0
    for shard in meta["shards"]:
        problems += _check_shard(folder / shard)
        with h5py.File(folder / shard, "r") as f:
            episodes += len(f["episodes/length"])
            steps += int(f["episodes/length"][()].sum())
    if (episodes, steps) != (meta["episodes"], meta["steps"]):
        problems.append(
            f"metadata.json: {meta['episodes']} episodes / {meta['steps']} steps, "
            f"shards hold {episodes} / {steps}"
        )
    return problems


def _check_shard(path: Path) -> list[str]:
    out = []
    try:
        with h5py.File(path, "r") as f:
            if not f.attrs.get("complete", False):
                out.append(f"{path.name}: not marked complete")
            lengths = f["episodes/length"][()]
            obs_start, step_start = f["episodes/obs_start"][()], f["episodes/step_start"][()]
            if not np.array_equal(np.diff(step_start), lengths) or not np.array_equal(
                np.diff(obs_start), lengths + 1
            ):
                out.append(f"{path.name}: episode boundaries disagree with episode lengths")
            n_obs, n_steps = int(obs_start[-1]), int(step_start[-1])
            for key in ("observations/pixels", "observations/state", "physics/qpos"):
                if len(f[key]) != n_obs:
                    out.append(f"{path.name}: {key} has {len(f[key])} rows, the episodes need {n_obs}")
            for key in ("actions", "rewards", "discounts", "terminations", "truncations"):
                if len(f[key]) != n_steps:
                    out.append(f"{path.name}: {key} has {len(f[key])} rows, the episodes need {n_steps}")
            ends = step_start[1:] - 1
            done = f["terminations"][()] | f["truncations"][()]
            if len(ends) and not done[ends].all():
                out.append(f"{path.name}: an episode's last step is neither terminated nor truncated")
    except (OSError, KeyError) as err:
        out.append(f"{path.name}: unreadable ({err})")
    return out
