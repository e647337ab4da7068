"""``exobench assets download``: the real datasets from their official addresses, verified.

Downloads resume (HTTP range requests) and are checked before anything is
extracted: by MD5 where the publisher's checksum is known (STL-10, CIFAR-10, the
values torchvision also checks), and for DAVIS, which publishes none, by the CRC
of every zip member and the expected layout. The archive's SHA-256 is recorded
either way. Extraction refuses any member that would land outside the target.
"""

from __future__ import annotations

import hashlib
import json
import tarfile
import urllib.request
import zipfile
from dataclasses import dataclass
from pathlib import Path

from exobench.assets.cache import asset_cache
from exobench.errors import AssetError


@dataclass(frozen=True)
class Archive:
    name: str
    url: str
    md5: str | None
    expect: str  # a path that must exist after extraction


ARCHIVES = {
    "stl10": Archive(
        "stl10",
        "http://ai.stanford.edu/~acoates/stl10/stl10_binary.tar.gz",
        "91f7769df0f17e558f3565bffb0c7dfb",
        "stl10_binary/test_X.bin",
    ),
    "cifar10": Archive(
        "cifar10",
        "https://www.cs.toronto.edu/~kriz/cifar-10-python.tar.gz",
        "c58f30108f718f92721af3b95e74349a",
        "cifar-10-batches-py/test_batch",
    ),
    "davis": Archive(
        "davis",
        "https://data.vision.ee.ethz.ch/csergi/share/davis/DAVIS-2017-trainval-480p.zip",
        None,
        "DAVIS/ImageSets/2017/val.txt",
    ),
}


def _digest(path: Path, algorithm: str) -> str:
    h = hashlib.new(algorithm)
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def fetch(url: str, target: Path, progress: bool = True) -> Path:
    """Download ``url`` to ``target``, resuming a ``.part`` file left by an earlier try."""
    from tqdm.auto import tqdm

    part = target.with_name(target.name + ".part")
    have = part.stat().st_size if part.exists() else 0
    request = urllib.request.Request(url, headers={"Range": f"bytes={have}-"} if have else {})
    try:
        response = urllib.request.urlopen(request, timeout=60)
    except OSError as err:
        raise AssetError(f"cannot download {url}: {err}") from None
    with response:
        resumed = have and getattr(response, "status", 200) == 206
        mode = "ab" if resumed else "wb"
        total = response.headers.get("Content-Length")
        bar = tqdm(
            total=(int(total) + (have if resumed else 0)) if total else None,
            initial=have if resumed else 0,
            unit="B",
            unit_scale=True,
            desc=target.name,
            disable=not progress,
        )
        with open(part, mode) as fh:
            for block in iter(lambda: response.read(1 << 20), b""):
                fh.write(block)
                bar.update(len(block))
        bar.close()
    if total is not None:
        expected = int(total) + (have if resumed else 0)
        got = part.stat().st_size
        if got < expected:  # a dropped connection reads as an early end: keep the .part to resume
            raise AssetError(
                f"download of {url} stopped at {got} of {expected} bytes: run the command again to resume"
            )
    part.replace(target)
    return target


def safe_extract(archive: Path, dest: Path) -> None:
    """Extract a tar or zip archive, refusing links, devices and paths outside ``dest``."""
    dest = dest.resolve()

    def check(name: str) -> None:
        target = (dest / name).resolve()
        if target != dest and dest not in target.parents:
            raise AssetError(f"{archive} holds {name!r}, which would be written outside {dest}: refused")

    if zipfile.is_zipfile(archive):
        with zipfile.ZipFile(archive) as zf:
            for name in zf.namelist():
                check(name)
            bad = zf.testzip()
            if bad:
                raise AssetError(f"{archive} is corrupt: member {bad} fails its CRC check")
            zf.extractall(dest)
        return
    try:
        with tarfile.open(archive) as tf:
            members = tf.getmembers()
            for m in members:
                check(m.name)
                if not (m.isfile() or m.isdir()):
                    raise AssetError(f"{archive} holds {m.name!r}, a link or device: refused")
            if hasattr(tarfile, "data_filter"):  # drops setuid bits and ownership (Python >= 3.10.12)
                tf.extractall(dest, members=members, filter="data")
            else:
                tf.extractall(dest, members=members)
    except tarfile.TarError as err:
        raise AssetError(f"{archive} is not a readable tar or zip archive: {err}") from None


def download(
    name: str,
    dest: str | Path | None = None,
    url: str | None = None,
    md5: str | None = None,
    progress: bool = True,
) -> Path:
    """Download, verify and extract a dataset; return the folder to point its source at."""
    if name not in ARCHIVES:
        raise AssetError(f"unknown dataset {name!r}: choose from {', '.join(ARCHIVES)}")
    spec = ARCHIVES[name]
    dest = Path(dest) if dest else asset_cache() / name
    dest.mkdir(parents=True, exist_ok=True)
    archive = dest / Path(url or spec.url).name
    if not archive.exists():
        fetch(url or spec.url, archive, progress)
    expected = md5 if md5 is not None else (spec.md5 if url is None else None)
    if expected and _digest(archive, "md5") != expected:
        bad = archive.with_name(archive.name + ".bad")
        archive.replace(bad)
        raise AssetError(
            f"{archive.name} fails its MD5 check (expected {expected}); moved to {bad}, download again"
        )
    try:
        safe_extract(archive, dest)
    except AssetError:
        archive.replace(archive.with_name(archive.name + ".bad"))  # so that the next run downloads again
        raise
    if not (dest / spec.expect).exists():
        raise AssetError(f"{archive.name} unpacked without {spec.expect}: not the expected archive")
    record = {"name": name, "url": url or spec.url, "md5": expected, "sha256": _digest(archive, "sha256")}
    (dest / "download.json").write_text(json.dumps(record, indent=2))
    return dest / Path(spec.expect).parts[0]
