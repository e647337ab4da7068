"""Releases: manifest and card, verify catches every tampering, exit codes."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import tiny_dataset

from exobench.datasets.release import release, sha256, verify
from exobench.errors import ConfigError, VerificationError


@pytest.fixture(scope="module")
def released(tmp_path_factory):
    root = tmp_path_factory.mktemp("release")
    dataset = tiny_dataset(root / "data", "hard-video", "random", episodes_per_shard=1)
    return dataset, release(dataset, "v0", root / "releases")


def _copy(folder: Path, tmp_path: Path) -> Path:
    target = tmp_path / folder.name
    shutil.copytree(folder, target)
    return target


def test_release_is_complete_and_verifies(released):
    _, folder = released
    assert folder.name == "cartpole-swingup-hard-video-random-v0"
    names = {p.name for p in folder.iterdir()}
    assert {
        "manifest.json",
        "README.md",
        "LICENSES",
        "metadata.json",
        "preview.png",
        "episode.gif",
        "shard_0000.h5",
        "shard_0001.h5",
    } <= names
    manifest = json.loads((folder / "manifest.json").read_text())
    assert manifest["id"] == "exobench/cartpole-swingup-hard-video-random-v0"
    assert set(manifest["files"]) == names - {"manifest.json", "manifest.sha256"}
    assert manifest["dataset"]["command"] == "test" and manifest["dataset"]["versions"]["mujoco"]
    assert "embedded-video" in (folder / "LICENSES").read_text()
    assert "exobench verify" in (folder / "README.md").read_text()
    assert verify(folder) == []


def test_a_released_version_is_immutable(released):
    dataset, folder = released
    with pytest.raises(ConfigError, match="immutable"):
        release(dataset, "v0", folder.parent)
    with pytest.raises(ConfigError, match="looks like v0"):
        release(dataset, "latest", folder.parent)


@pytest.mark.parametrize(
    "name", ["shard_0001.h5", "metadata.json", "README.md", "LICENSES", "episode.gif", "manifest.json"]
)
def test_one_flipped_byte_is_named(released, tmp_path, name):
    folder = _copy(released[1], tmp_path)
    data = bytearray((folder / name).read_bytes())
    data[len(data) // 2] ^= 0x01
    (folder / name).write_bytes(bytes(data))
    problems = verify(folder)
    if name == "manifest.json":
        assert problems == ["manifest.json: SHA-256 does not match manifest.sha256"]
    else:
        assert problems == [f"{name}: SHA-256 does not match the manifest"]


def test_manifest_tampering_missing_and_truncated_files(released, tmp_path):
    folder = _copy(released[1], tmp_path / "a")
    manifest = json.loads((folder / "manifest.json").read_text())
    manifest["files"]["../../etc/passwd"] = {"sha256": "0", "size": 1}
    (folder / "manifest.json").write_text(json.dumps(manifest))
    (folder / "manifest.sha256").write_text(sha256(folder / "manifest.json"))  # a consistent forgery
    assert any("points outside the release" in p for p in verify(folder))
    folder = _copy(released[1], tmp_path / "b")
    (folder / "shard_0000.h5").unlink()
    assert "shard_0000.h5: missing" in verify(folder)
    folder = _copy(released[1], tmp_path / "c")
    data = (folder / "shard_0001.h5").read_bytes()
    (folder / "shard_0001.h5").write_bytes(data[: len(data) // 2])
    assert any(p.startswith("shard_0001.h5: size") for p in verify(folder))
    folder = _copy(released[1], tmp_path / "d")
    (folder / "manifest.json").write_text("{not json")
    (folder / "manifest.sha256").write_text(sha256(folder / "manifest.json"))
    assert "not a readable manifest" in verify(folder)[0]


def test_verify_exit_codes(released, tmp_path):
    run = [sys.executable, "-m", "exobench.cli.main", "verify"]
    ok = subprocess.run([*run, str(released[1])], capture_output=True, text=True)
    assert ok.returncode == 0 and ok.stdout.startswith("ok ")
    folder = _copy(released[1], tmp_path)
    (folder / "LICENSES").write_text("changed")
    bad = subprocess.run([*run, str(folder)], capture_output=True, text=True)
    assert bad.returncode == 1 and "LICENSES:" in bad.stderr
    missing = subprocess.run([*run, str(tmp_path / "nope")], capture_output=True, text=True)
    assert missing.returncode == 2


def test_publish_to_a_mirror_and_download_back_byte_identical(released, tmp_path):
    from exobench.datasets.hub import download, publish

    _, folder = released
    publish(folder, (tmp_path / "mirror").as_uri())
    index = json.loads((tmp_path / "mirror" / "index.json").read_text())
    assert list(index) == ["exobench/cartpole-swingup-hard-video-random-v0"]
    got = download(
        "exobench/cartpole-swingup-hard-video-random-v0", (tmp_path / "mirror").as_uri(), tmp_path / "cache"
    )
    for path in folder.iterdir():
        assert (got / path.name).read_bytes() == path.read_bytes()
    publish(folder, str(tmp_path / "mirror"))  # the same release again: a no-op, not an error
    show = subprocess.run(
        [sys.executable, "-m", "exobench.cli.main", "show", str(got)], capture_output=True, text=True
    )
    assert show.returncode == 0 and "cartpole-swingup-hard-video-random" in show.stdout


def test_download_refuses_tampered_mirrors(released, tmp_path):
    from exobench.datasets.hub import download, publish

    _, folder = released
    mirror = tmp_path / "mirror"
    publish(folder, str(mirror))
    shard = mirror / folder.name / "shard_0000.h5"
    data = bytearray(shard.read_bytes())
    data[100] ^= 0xFF
    shard.write_bytes(bytes(data))
    with pytest.raises(VerificationError, match=r"shard_0000\.h5 of .* fails its SHA-256 check"):
        download(f"exobench/{folder.name}", str(mirror), tmp_path / "cache")
    assert not (tmp_path / "cache" / folder.name).exists()  # nothing unverified is handed over
    manifest_path = mirror / folder.name / "manifest.json"
    manifest = json.loads(manifest_path.read_text())
    manifest["files"]["../evil"] = {"sha256": "0", "size": 1}
    manifest_path.write_text(json.dumps(manifest))
    (mirror / folder.name / "manifest.sha256").write_text(sha256(manifest_path))
    with pytest.raises(ConfigError, match="outside the release"):
        download(f"exobench/{folder.name}", str(mirror), tmp_path / "cache2")
    with pytest.raises(ConfigError, match="not a release id"):
        download("exobench/../../etc", str(mirror), tmp_path / "cache3")
    with pytest.raises(ConfigError, match="not found on the mirror"):
        download("exobench/nothing-here-v0", str(mirror), tmp_path / "cache4")


def test_download_of_bad_data_exits_1(released, tmp_path):
    from exobench.datasets.hub import publish

    _, folder = released
    publish(folder, str(tmp_path / "mirror"))
    (tmp_path / "mirror" / folder.name / "LICENSES").write_text("changed")
    run = [
        sys.executable,
        "-m",
        "exobench.cli.main",
        "download",
        f"exobench/{folder.name}",
        "--from",
        str(tmp_path / "mirror"),
        "--cache",
        str(tmp_path / "cache"),
    ]
    out = subprocess.run(run, capture_output=True, text=True)
    assert out.returncode == 1 and "LICENSES of" in out.stderr
    out = subprocess.run([*run[:4], "exobench/unknown-v0", *run[5:]], capture_output=True, text=True)
    assert out.returncode == 2 and "not found on the mirror" in out.stderr
