"""``exobench assets``: list, show, build and download distractor assets."""

from __future__ import annotations

from pathlib import Path

import click
import numpy as np

from exobench.errors import ExobenchError

NEEDS_PATH = {
    "stl10": "stl10:/data/stl10",
    "cifar10": "cifar10:/data/cifar",
    "folder": "folder:/my/photos",
    "davis": "davis:/data/DAVIS",
}


@click.group("assets")
def assets_cmd() -> None:
    """Image and video sources of the distractors, with splits and licences."""


@assets_cmd.command("list")
@click.option("--source", "specs", multiple=True, help="Describe this source too (e.g. stl10:/data/stl10).")
def list_cmd(specs) -> None:
    """List the registered sources, their item counts per split, and licences."""
    from exobench.assets import image_source, image_sources, video_source, video_sources

    click.echo(f"{'kind':<6} {'source':<10} {'train':>7} {'eval':>6}  licences / how to use")
    for kind, registry, make in (
        ("image", image_sources, image_source),
        ("video", video_sources, video_source),
    ):
        for name in registry.names():
            spec = next((s for s in specs if s.split(":", 1)[0] == name), None)
            if name in NEEDS_PATH and spec is None:
                click.echo(f"{kind:<6} {name:<10} {'-':>7} {'-':>6}  needs a path: {NEEDS_PATH[name]}")
                continue
            try:
                info = make(spec or name).describe()
            except ExobenchError as err:
                click.echo(f"{kind:<6} {name:<10} {'-':>7} {'-':>6}  unavailable: {err}")
                continue
            items = info.get("items", {})
            licences = ", ".join(info.get("licences", [])) or "per item"
            click.echo(
                f"{kind:<6} {name:<10} {items.get('train', '-'):>7} {items.get('eval', '-'):>6}  {licences}"
            )


@assets_cmd.command("show")
@click.argument("source")
@click.option("--kind", type=click.Choice(["image", "video"]), default="image", show_default=True)
@click.option("--split", type=click.Choice(["train", "eval"]), default="train", show_default=True)
@click.option(
    "-n", "count", default=24, show_default=True, type=int, help="Items (images) or videos to show."
)
@click.option("--size", default=84, show_default=True, type=int)
@click.option("--seed", default=0, show_default=True, type=int)
@click.option(
    "--out", default=None, type=click.Path(dir_okay=False), help="PNG [default: assets-SOURCE.png]."
)
def show_cmd(source, kind, split, count, size, seed, out) -> None:
    """Write a contact sheet PNG of samples of SOURCE (videos: 6 frames each)."""
    from exobench.assets import image_source, video_source
    from exobench.render.media import contact_sheet, save_png

    rng = np.random.default_rng(seed)
    rows, labels = [], []
    if kind == "image":
        src = image_source(source)
        samples = [src.sample(rng, split, size, size)[0] for _ in range(count)]
        rows = [samples[i : i + 8] for i in range(0, len(samples), 8)]
    else:
        src = video_source(source)
        for _ in range(count):
            video = src.sample(rng, split, size, size)
            picks = np.linspace(0, len(video) - 1, 6).round().astype(int)
            rows.append([video.frame(int(i)) for i in picks])
            labels.append(video.record.item[:28])
    out = Path(out or f"assets-{source.split(':', 1)[0]}.png")
    save_png(out, contact_sheet(rows, labels, scale=1))
    click.echo(f"wrote {out}")


@assets_cmd.command("build")
@click.option("--from", "origin", type=click.Choice(["debian"]), required=True, help="Where to build from.")
@click.option("--package", "packages", multiple=True, help="Debian packages [default: the exobench list].")
@click.option(
    "--deb",
    "debs",
    multiple=True,
    type=click.Path(exists=True, dir_okay=False),
    help="Local .deb files instead of apt-get download.",
)
@click.option("--max-side", default=512, show_default=True, type=int, help="Downscale images to this side.")
def build_cmd(origin, packages, debs, max_side) -> None:
    """Build the Debian photo pool (apt-get download + dpkg-deb -x, never installed)."""
    from exobench.assets.debian import DEFAULT_PACKAGES, build_debian_pool

    counts = build_debian_pool(packages or DEFAULT_PACKAGES, debs=debs or None, max_side=max_side)
    for name, n in counts.items():
        click.echo(f"  {name}: {n} images")
    click.echo(f"added {sum(counts.values())} images; use them as source 'debian'")


@assets_cmd.command("download")
@click.argument("name", type=click.Choice(["stl10", "cifar10", "davis"]))
@click.option(
    "--dest", default=None, type=click.Path(file_okay=False), help="Target folder [default: the cache]."
)
def download_cmd(name, dest) -> None:
    """Download NAME from its official address, verify it, and extract it (needs internet)."""
    from exobench.assets.download import download

    folder = download(name, dest)
    source = {"stl10": "stl10", "cifar10": "cifar10", "davis": "davis"}[name]
    click.echo(f"ready: use source '{source}:{folder}'")
