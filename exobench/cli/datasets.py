"""``exobench generate`` and ``exobench show``: build the suites' datasets and look at them."""

from __future__ import annotations

import json
from pathlib import Path

import click

from exobench.errors import ConfigError


def _csv(value: str | None) -> list[str] | None:
    return [v.strip() for v in value.split(",") if v.strip()] if value else None


@click.command("generate")
@click.option(
    "--suite", required=True, help="A suite of benchmarks.yaml: easy-exo, medium-exo, hard-exo, smoke."
)
@click.option(
    "--config",
    type=click.Path(dir_okay=False),
    default=None,
    help="benchmarks.yaml to read [default: ./benchmarks.yaml, else the shipped one].",
)
@click.option("--preset", default=None, help="tiny, small or paper (the file's presets).")
@click.option("--tasks", default=None, help="Comma-separated subset of the suite's tasks.")
@click.option("--variants", default=None, help="Comma-separated subset of the suite's variants.")
@click.option("--qualities", default=None, help="Comma-separated subset of the suite's qualities.")
@click.option("--episodes", type=int, default=None, help="Episodes per quality (overrides the preset).")
@click.option("--size", type=int, default=None, help="Frame size (overrides the preset).")
@click.option("--profile", type=click.Choice(["fast", "standard"]), default=None)
@click.option("--seed", type=int, default=None, help="Base seed of trajectories and distractors.")
@click.option("--exo-mask", is_flag=True, default=None, help="Also store the exogenous pixel mask.")
@click.option(
    "--random-share",
    type=float,
    default=None,
    help="Share of uniform random actions mixed into the medium/expert policies (0-1).",
)
@click.option(
    "--workers",
    type=click.IntRange(min=0),
    default=0,
    help="Render processes (local), or the most tasks at once (ray) [default: all cores; ray: all its CPUs].",
)
@click.option(
    "--backend",
    type=click.Choice(["local", "ray"]),
    default="local",
    show_default=True,
    help="Where shards render: worker processes on this machine, or one task per shard on a Ray cluster "
    "(pip install 'exobench[ray]'). Shards are byte-identical either way.",
)
@click.option(
    "--address",
    default=None,
    metavar="ADDR",
    help="With --backend ray: the running cluster to use (host:6379, ray://host:10001, or auto for the one "
    "`ray start` began here) [default: start a private local cluster for this run]. On several machines, "
    "--out must be a folder every node mounts at the same path.",
)
@click.option(
    "--policies",
    type=click.Path(file_okay=False),
    default=None,
    help="A train-policy run folder to use instead of the shipped policies.",
)
@click.option("--out", type=click.Path(file_okay=False), default="datasets", show_default=True)
@click.option("--resume", is_flag=True, help="Finish datasets a stopped run left partly written.")
@click.option("--overwrite", is_flag=True, help="Rebuild datasets that already exist.")
def generate_cmd(
    suite,
    config,
    preset,
    tasks,
    variants,
    qualities,
    episodes,
    size,
    profile,
    seed,
    exo_mask,
    random_share,
    workers,
    backend,
    address,
    policies,
    out,
    resume,
    overwrite,
) -> None:
    """Build every (task, variant, quality) dataset of SUITE into HDF5 shards under --out.

    Behaviour trajectories are collected once per (task, quality) and rendered into every
    variant by restoring each physics state. Each dataset folder gets metadata.json,
    shard_*.h5 and preview.png. With --backend ray each shard is a Ray task, retried when its
    worker dies; a stopped run, either backend, finishes with --resume.
    """
    import os

    from exobench.benchmarks import load_benchmarks
    from exobench.datasets.generate import generate
    from exobench.datasets.plan import plan

    benchmarks = load_benchmarks(config)
    overrides = {
        "episodes": episodes,
        "size": size,
        "profile": profile,
        "seed": seed,
        "exo_mask": exo_mask,
        "random_share": random_share,
    }
    if address is not None and backend != "ray":
        raise ConfigError(f"--address {address} needs --backend ray (the local backend runs on this machine)")
    specs = plan(benchmarks, suite, preset, _csv(tasks), _csv(variants), _csv(qualities), overrides)
    if backend == "local":
        workers = workers or os.cpu_count() or 1
        where = f"{workers} worker(s)"
    else:
        cluster = f"the Ray cluster at {address}" if address else "a local Ray cluster"
        where = f"{f'{workers} worker(s)' if workers else 'a worker per CPU'} on {cluster}"
    click.echo(
        f"{len(specs)} datasets of suite {suite!r}{f' (preset {preset})' if preset else ''} -> {out}, {where}"
    )
    try:
        report = generate(
            specs,
            out,
            workers=workers or None,
            resume=resume,
            overwrite=overwrite,
            policies=policies,
            backend=backend,
            address=address,
        )
    except OSError as err:  # a full disk while writing trajectories or metadata
        raise ConfigError(
            f"writing under {out} failed: {err}; free some space or pick another --out"
        ) from None
    click.echo(f"\n{'dataset':<44} {'status':<8} {'episodes':>8} {'steps':>8} {'return':>8} {'frames':>8}")
    for s in report.datasets:
        click.echo(
            f"{s['id']:<44} {s['status']:<8} {s['episodes']:>8} {s['steps']:>8} {s['return_mean']:>8.1f} "
            f"{s['frames_rendered']:>8}"
        )
    click.echo(
        f"rendered {report.frames} frames in {report.seconds:.1f} s ({report.frames_per_second:.0f} frames/s)"
    )


@click.command("show")
@click.argument("dataset")
def show_cmd(dataset) -> None:
    """Print a dataset's (or a cached release's) metadata and statistics, and where its preview is.

    DATASET is a dataset or release folder, or a release id in the cache (exobench/...-v0).
    """
    path = Path(dataset)
    if not path.is_dir():
        from exobench.datasets.hub import folder_name, release_cache

        path = release_cache() / folder_name(dataset)
        if not path.is_dir():
            raise ConfigError(f"{dataset} is neither a folder nor a release in the cache ({release_cache()})")
    meta_path = path / "metadata.json"
    if not meta_path.is_file():
        raise click.ClickException(f"{path} has no metadata.json: not a (finished) exobench dataset")
    meta = json.loads(meta_path.read_text())
    r = meta["return"]
    click.echo(f"{meta['dataset_id']}  ({meta['suite']}, format v{meta['format_version']})")
    kind = meta["distractor"]["kind"]
    click.echo(f"  task {meta['task']}, variant {meta['variant']} ({kind}), quality {meta['quality']}")
    click.echo(
        f"  {meta['episodes']} episodes, {meta['steps']} steps, frames {tuple(meta['frame_shape'])}, "
        f"{len(meta['shards'])} shards"
    )
    click.echo(f"  return mean {r['mean']:.1f} std {r['std']:.1f} min {r['min']:.1f} max {r['max']:.1f}")
    policy = meta.get("behaviour_policy")
    if policy and policy.get("quality"):
        q = policy["quality"]
        at = f" at step {q['step']}" if "step" in q else ""
        click.echo(f"  behaviour: {meta['quality']} policy{at} of `{policy['command']}`")
    click.echo(
        f"  renderer: {meta['renderer'].get('mujoco_gl')} / {meta['renderer'].get('gl_renderer', '?')}, "
        f"profile {meta['renderer']['profile']['name']}"
    )
    click.echo("  versions: " + ", ".join(f"{k} {v}" for k, v in meta["versions"].items()))
    licences = ", ".join(sorted({a["licence"] for a in meta["assets"]})) or "none"
    click.echo(f"  assets: {len(meta['assets'])} ({licences})")
    click.echo(f"  command: {meta['command']}")
    if (path / "preview.png").is_file():
        click.echo(f"  preview: {path / 'preview.png'}")


@click.command("release")
@click.argument("datasets", nargs=-1, required=True, type=click.Path(exists=True, file_okay=False))
@click.option("--version", "version", required=True, help="The release version: v0, v1, ...")
@click.option("--out", default="releases", show_default=True, type=click.Path(file_okay=False))
def release_cmd(datasets, version, out) -> None:
    """Write an immutable release of each DATASET: shards, manifest.json, README.md card, LICENSES."""
    from exobench.datasets.release import release

    for dataset in datasets:
        click.echo(f"released {release(dataset, version, out)}")


@click.command("verify")
@click.argument("releases", nargs=-1, required=True, type=click.Path(exists=True, file_okay=False))
def verify_cmd(releases) -> None:
    """Recompute every checksum of each RELEASE and check its schema; exit 1 on any problem."""
    from exobench.datasets.release import verify

    failed = False
    for folder in releases:
        problems = verify(folder)
        if problems:
            failed = True
            click.echo(f"FAILED {folder}", err=True)
            for p in problems:
                click.echo(f"  {p}", err=True)
        else:
            click.echo(f"ok {folder}")
    if failed:
        raise SystemExit(1)


@click.command("export")
@click.argument("dataset", type=click.Path(exists=True, file_okay=False))
@click.option("--format", "fmt", type=click.Choice(["minari", "vd4rl"]), required=True)
@click.option(
    "--out",
    required=True,
    type=click.Path(file_okay=False),
    help="minari: the MINARI_DATASETS_PATH root; vd4rl: the folder of .hdf5 files.",
)
def export_cmd(dataset, fmt, out) -> None:
    """Export DATASET for Minari (lossless images) or in V-D4RL's HDF5 layout."""
    from exobench.datasets.export import export_minari, export_vd4rl

    if fmt == "minari":
        dataset_id = export_minari(dataset, out)
        env = f"MINARI_DATASETS_PATH={out}"
        click.echo(f"wrote Minari dataset {dataset_id}: {env} minari.load_dataset('{dataset_id}')")
    else:
        click.echo(f"wrote V-D4RL files into {export_vd4rl(dataset, out)}")


@click.command("publish")
@click.argument("release", type=click.Path(exists=True, file_okay=False))
@click.option("--to", "dest", required=True, help="A folder, file:// URL, or hf://org/name.")
def publish_cmd(release, dest) -> None:
    """Verify RELEASE and copy it to a mirror (with an index.json of release ids)."""
    from exobench.datasets.hub import publish

    click.echo(f"published {publish(release, dest)}")


@click.command("download")
@click.argument("release_id")
@click.option(
    "--from", "source", required=True, help="The mirror: a folder, file://, https://, or hf://org/name."
)
@click.option(
    "--cache", type=click.Path(file_okay=False), default=None, help="[default: ~/.cache/exobench/releases]"
)
def download_cmd(release_id, source, cache) -> None:
    """Fetch RELEASE_ID from a mirror into the cache; every file is checked before use."""
    from exobench.datasets.hub import download

    click.echo(f"ready: {download(release_id, source, cache)}")


@click.command("list")
@click.option("--config", type=click.Path(dir_okay=False), default=None)
@click.option("--ids", is_flag=True, help="Also print every release id each suite declares.")
def list_cmd(config, ids) -> None:
    """The releases in the cache, and the datasets each suite of benchmarks.yaml declares."""
    from exobench.benchmarks import load_benchmarks
    from exobench.datasets.hub import cached_releases, release_cache

    releases = cached_releases()
    click.echo(f"releases in {release_cache()}: {len(releases)}")
    for path in releases:
        meta = json.loads((path / "manifest.json").read_text())
        d = meta["dataset"]
        click.echo(f"  {meta['id']:<58} {d['episodes']:>5} episodes {d['steps']:>8} steps")
    benchmarks = load_benchmarks(config)
    click.echo(f"\nsuites in {benchmarks.path}:")
    for name, suite in benchmarks.suites.items():
        count = len(suite.tasks) * len(suite.variants) * len(suite.qualities)
        click.echo(
            f"  {name:<11} {count:>3} datasets: {', '.join(suite.tasks)} x {', '.join(suite.variants)} x "
            f"{', '.join(suite.qualities)}"
        )
        if ids:
            version = suite.settings.get("release", "v0")
            for task in suite.tasks:
                for quality in suite.qualities:
                    for variant in suite.variants:
                        click.echo(f"      exobench/{task}-{variant}-{quality}-{version}")
