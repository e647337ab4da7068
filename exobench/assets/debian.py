"""A larger photo pool from Debian packages: downloaded, unpacked (never installed), licensed per image.

``exobench assets build --from debian`` runs ``apt-get download`` for each package,
``dpkg-deb -x`` into a temporary folder, reads the package's machine-readable
``copyright`` file (DEP-5) to find each image's licence, downscales every image
once and writes it with an ``index.json`` into the asset cache. The source
``debian`` then reads that cache.
"""

from __future__ import annotations

import fnmatch
import json
import re
import subprocess
import tempfile
from collections.abc import Iterable
from pathlib import Path

import cv2
import numpy as np

from exobench.assets.base import ImageSource, check_split
from exobench.assets.cache import asset_cache
from exobench.assets.folders import IMAGE_EXTENSIONS, stable_split
from exobench.errors import AssetError

DEFAULT_PACKAGES = (
    "scratch",
    "lomiri-wallpapers-16.04",
    "lomiri-wallpapers-20.04",
    "lxqt-themes",
    "mate-backgrounds",
    "palapeli-data",
    "puzzle-jigsaw",
)
PACKAGE_NAME = re.compile(r"[a-z0-9][a-z0-9.+-]+")
# Icons and documentation are not photos.
SKIP_PREFIXES = ("usr/share/doc/", "usr/share/icons/", "usr/share/pixmaps/", "usr/share/help/")


def parse_dep5(text: str) -> list[tuple[list[str], str]]:
    """(file patterns, licence) of each ``Files:`` stanza of a DEP-5 copyright file."""
    stanzas, current = [], {}
    key = None
    for line in [*text.splitlines(), ""]:
        if not line.strip():
            if "files" in current and "license" in current:
                stanzas.append((current["files"].split(), current["license"].splitlines()[0].strip()))
            current, key = {}, None
        elif line[0] in " \t" and key:
            current[key] += "\n" + line.strip()
        elif ":" in line:
            key, _, value = line.partition(":")
            key = key.strip().lower()
            current[key] = value.strip()
    return stanzas


def _path_match(parts: list[str], pattern: str) -> bool:
    """Does ``pattern``, or a tail of it of two parts or more, match a trailing part of the path?

    DEP-5 patterns name paths in the source tree, not where files are installed,
    and their ``*`` spans folders: ``Media/*`` matches ``usr/share/scratch/Media/a/b.jpg``.
    """
    if pattern == "*":
        return True
    suffixes = ["/".join(parts[i:]) for i in range(len(parts))]
    pattern_parts = pattern.split("/")
    tails = [
        "/".join(pattern_parts[i:])
        for i in range(len(pattern_parts))
        if i == 0 or len(pattern_parts) - i >= 2
    ]
    return any(fnmatch.fnmatchcase(sfx, tail) for tail in tails for sfx in suffixes)


def _name_match(parts: list[str], pattern: str) -> bool:
    """The weaker match: the pattern's file name (not a bare wildcard) matches the file's."""
    name = pattern.rsplit("/", 1)[-1]
    return name.strip("*?") != "" and fnmatch.fnmatchcase(parts[-1], name)


def licence_for(path: str, stanzas: list[tuple[list[str], str]]) -> tuple[str, str]:
    """The licence of an installed file and how it was matched, from DEP-5 stanzas.

    The last stanza whose pattern matches the path wins, as DEP-5 prescribes. When
    only the catch-all ``*`` matches by path, a stanza that names the file by its
    name (a wallpaper listed under the source folder it came from) wins over it.
    """
    parts = path.split("/")
    by_path, by_name = None, None
    for patterns, licence in stanzas:
        for pattern in patterns:
            if _path_match(parts, pattern):
                by_path = (licence, pattern)
            elif _name_match(parts, pattern):
                by_name = (licence, f"{pattern} (matched by file name)")
    if by_name and (by_path is None or by_path[1] == "*"):
        return by_name
    return by_path or ("unknown (no DEP-5 stanza matched)", "")


def _run(args: list[str], cwd: Path | None = None) -> str:
    try:
        out = subprocess.run(args, cwd=cwd, capture_output=True, text=True, timeout=600)
    except FileNotFoundError:
        raise AssetError(
            f"{args[0]} is not installed: building the Debian pool needs apt-get and dpkg-deb"
        ) from None
    if out.returncode != 0:
        reason = out.stderr.strip().splitlines()[-1] if out.stderr.strip() else f"exit code {out.returncode}"
        raise AssetError(f"{' '.join(args)} failed: {reason}")
    return out.stdout


def download_debs(packages: Iterable[str], folder: Path) -> list[Path]:
    """``apt-get download`` each package into ``folder`` (no install, no root needed)."""
    debs = []
    for package in packages:
        before = set(folder.glob("*.deb"))
        _run(["apt-get", "download", package], cwd=folder)
        new = sorted(set(folder.glob("*.deb")) - before)
        if not new:
            raise AssetError(f"apt-get download {package} wrote no .deb file")
        debs.extend(new)
    return debs


def add_deb(deb: Path, out: Path, index: dict, max_side: int = 512, min_side: int = 200) -> int:
    """Unpack one .deb, add its images to ``out`` and ``index``; return how many."""
    package = _run(["dpkg-deb", "-f", str(deb), "Package"]).strip()
    version = _run(["dpkg-deb", "-f", str(deb), "Version"]).strip()
    if not PACKAGE_NAME.fullmatch(package):  # Debian policy's package names; never a path
        raise AssetError(f"{deb} names its package {package!r}, which is not a valid Debian package name")
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        _run(["dpkg-deb", "-x", str(deb), str(root)])
        copyright_file = root / "usr" / "share" / "doc" / package / "copyright"
        stanzas = parse_dep5(copyright_file.read_text(errors="replace")) if copyright_file.is_file() else []
        added = 0
        for path in sorted(
            p for p in root.rglob("*") if p.is_file() and p.suffix.lower() in IMAGE_EXTENSIONS
        ):
            rel = path.relative_to(root).as_posix()
            if rel.startswith(SKIP_PREFIXES):
                continue
            image = cv2.imread(str(path), cv2.IMREAD_COLOR)
            if image is None or min(image.shape[:2]) < min_side:
                continue
            scale = max_side / max(image.shape[:2])
            if scale < 1:
                size = (round(image.shape[1] * scale), round(image.shape[0] * scale))
                image = cv2.resize(image, size, interpolation=cv2.INTER_AREA)
            item = f"{package}/{rel}"  # the installed path, extension included: unique in a package
            target = out / f"{item}.png"
            target.parent.mkdir(parents=True, exist_ok=True)
            cv2.imwrite(str(target), image)
            licence, pattern = licence_for(rel, stanzas)
            index[item] = {
                "package": package,
                "version": version,
                "path": "/" + rel,
                "licence": licence,
                "licence_basis": f"DEP-5 Files: {pattern}" if pattern else "no matching stanza",
                "split": stable_split(item),
            }
            added += 1
    return added


def build_debian_pool(
    packages: Iterable[str] = DEFAULT_PACKAGES,
    debs: Iterable[str | Path] | None = None,
    cache: str | Path | None = None,
    max_side: int = 512,
    progress: bool = True,
) -> dict[str, int]:
    """Build (or extend) the ``debian`` photo pool; return images added per package."""
    from tqdm.auto import tqdm

    out = Path(cache) if cache else asset_cache() / "debian"
    out.mkdir(parents=True, exist_ok=True)
    index_path = out / "index.json"
    index = json.loads(index_path.read_text())["items"] if index_path.is_file() else {}
    counts: dict[str, int] = {}
    with tempfile.TemporaryDirectory() as tmp:
        files = [Path(d) for d in debs] if debs is not None else download_debs(packages, Path(tmp))
        for deb in tqdm(files, desc="debian packages", unit="pkg", disable=not progress):
            counts[deb.name] = add_deb(deb, out, index, max_side=max_side)
    tmp_index = out / "index.json.tmp"
    tmp_index.write_text(json.dumps({"items": dict(sorted(index.items()))}, indent=1))
    tmp_index.replace(index_path)
    return counts


class DebianPhotos(ImageSource):
    """The photos built by ``exobench assets build --from debian``, each with its package's licence."""

    name = "debian"

    def __init__(self, cache: str | Path | None = None):
        self.root = Path(cache) if cache else asset_cache() / "debian"
        index = self.root / "index.json"
        if not index.is_file():
            raise AssetError(
                f"no Debian photo pool at {self.root}: run `exobench assets build --from debian` first"
            )
        self.index = json.loads(index.read_text())["items"]
        if not self.index:
            raise AssetError(f"the Debian photo pool at {self.root} is empty")

    def items(self, split: str) -> list[str]:
        check_split(split)
        return sorted(k for k, v in self.index.items() if v["split"] == split)

    def load(self, item: str) -> np.ndarray:
        image = cv2.imread(str(self.root / f"{item}.png"), cv2.IMREAD_COLOR)
        if image is None:
            raise AssetError(f"Debian pool image {item} is missing from {self.root}: rebuild the pool")
        return cv2.cvtColor(image, cv2.COLOR_BGR2RGB)

    def licence(self, item: str) -> tuple[str, str]:
        entry = self.index[item]
        return entry["licence"], f"Debian package {entry['package']} {entry['version']}: {entry['path']}"
