"""Publishing releases to a mirror and downloading them back, verified before use.

Mirrors: a local folder or ``file://`` URL (tested), an ``http(s)://`` mirror of such
a folder (read-only, downloads resume), and the Hugging Face Hub (``hf://org/name``,
a thin layer over ``huggingface_hub``'s upload and download calls: it cannot be
reached from exobench's CI, so it is untested there). A mirror holds one folder per
release and an ``index.json`` of release ids. A download goes into a temporary
folder, every file is checked against the manifest's SHA-256, the whole release is
verified, and only then is it renamed into the cache: a loader never sees a
corrupted or partial release.
"""

from __future__ import annotations

import json
import shutil
import urllib.parse
import urllib.request
from pathlib import Path

from exobench.assets.cache import cache_root
from exobench.datasets.release import _safe_name, sha256, verify
from exobench.errors import ConfigError, VerificationError


def release_cache() -> Path:
    return cache_root() / "releases"


def folder_name(release_id: str) -> str:
    """``exobench/cheetah-run-hard-video-expert-v0`` -> ``cheetah-run-hard-video-expert-v0``."""
    name = release_id.split("/", 1)[1] if release_id.startswith("exobench/") else release_id
    if not _safe_name(name):
        raise ConfigError(f"{release_id!r} is not a release id like exobench/<task>-<variant>-<quality>-v<N>")
    return name


def _local(dest: str) -> Path | None:
    if dest.startswith("file://"):
        return Path(urllib.parse.urlparse(dest).path)
    if "://" not in dest:
        return Path(dest)
    return None


def publish(release: str | Path, dest: str) -> str:
    """Copy a verified release to ``dest``; return where it now is."""
    release = Path(release)
    problems = verify(release)
    if problems:
        raise VerificationError(f"{release} fails verification, not published: {problems[0]}")
    manifest = json.loads((release / "manifest.json").read_text())
    if dest.startswith("hf://"):
        from huggingface_hub import HfApi

        repo = dest.removeprefix("hf://")
        HfApi().upload_folder(
            repo_id=repo, repo_type="dataset", folder_path=str(release), path_in_repo=release.name
        )
        return f"{dest}/{release.name}"
    root = _local(dest)
    if root is None:
        raise ConfigError(f"cannot publish to {dest}: use a folder, file://, or hf://org/name")
    target = root / release.name
    if target.exists():
        if verify(target) == [] and json.loads((target / "manifest.json").read_text()) == manifest:
            return str(target)  # already there, byte for byte
        raise ConfigError(f"{target} exists with other content: a released version is immutable")
    tmp = root / f".{release.name}.tmp"
    shutil.rmtree(tmp, ignore_errors=True)
    shutil.copytree(release, tmp)
    tmp.replace(target)
    index_path = root / "index.json"
    index = json.loads(index_path.read_text()) if index_path.is_file() else {}
    index[manifest["id"]] = {"folder": release.name, "manifest_sha256": sha256(release / "manifest.json")}
    (root / "index.json.tmp").write_text(json.dumps(dict(sorted(index.items())), indent=2))
    (root / "index.json.tmp").replace(index_path)
    return str(target)


def _fetch(source: str, name: str, target: Path) -> None:
    """One file of a release from a mirror into ``target`` (resuming an http .part)."""
    root = _local(source)
    if root is not None:
        path = root / name
        if not path.is_file():
            raise ConfigError(f"{path} not found on the mirror")
        shutil.copyfile(path, target)
        return
    if source.startswith("hf://"):
        from huggingface_hub import hf_hub_download

        repo = source.removeprefix("hf://")
        shutil.copyfile(hf_hub_download(repo_id=repo, repo_type="dataset", filename=name), target)
        return
    from exobench.assets.download import fetch

    fetch(f"{source.rstrip('/')}/{urllib.parse.quote(name)}", target, progress=False)


def download(release_id: str, source: str, cache: str | Path | None = None) -> Path:
    """Fetch a release from ``source`` into the cache, verified; return its folder."""
    name = folder_name(release_id)
    cache = Path(cache) if cache else release_cache()
    target = cache / name
    if target.is_dir() and verify(target) == []:
        return target
    work = cache / f".{name}.download"  # kept between tries: finished files are not fetched again
    work.mkdir(parents=True, exist_ok=True)
    _fetch(source, f"{name}/manifest.json", work / "manifest.json")
    _fetch(source, f"{name}/manifest.sha256", work / "manifest.sha256")
    if (work / "manifest.sha256").read_text().split()[:1] != [sha256(work / "manifest.json")]:
        raise VerificationError(f"the manifest of {release_id} at {source} does not match manifest.sha256")
    try:
        manifest = json.loads((work / "manifest.json").read_text())
        files = manifest["files"]
    except (json.JSONDecodeError, KeyError) as err:
        raise ConfigError(f"the manifest of {release_id} at {source} is unreadable: {err}") from None
    if manifest.get("id") != f"exobench/{name}":
        raise ConfigError(f"{source} serves {manifest.get('id')!r} under {name}: not the release asked for")
    unsafe = [file for file in files if not _safe_name(file)]
    if unsafe:  # checked before anything is fetched
        raise ConfigError(f"the manifest of {release_id} names {unsafe[0]!r}, outside the release: refused")
    for file, entry in files.items():
        local = work / file
        if local.is_file() and sha256(local) == entry["sha256"]:
            continue
        _fetch(source, f"{name}/{file}", local)
        if sha256(local) != entry["sha256"]:
            local.unlink()
            raise VerificationError(f"{file} of {release_id} from {source} fails its SHA-256 check: not used")
    problems = verify(work)
    if problems:
        raise VerificationError(f"{release_id} from {source} fails verification: {problems[0]}")
    shutil.rmtree(target, ignore_errors=True)
    work.replace(target)
    return target


def cached_releases(cache: str | Path | None = None) -> list[Path]:
    cache = Path(cache) if cache else release_cache()
    return (
        sorted(p for p in cache.iterdir() if p.is_dir() and not p.name.startswith("."))
        if cache.is_dir()
        else []
    )
