"""exobench generate on real rendering and real HDF5: suites, shared behaviour, resume, workers, loader."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

import exobench.datasets as D
from exobench.benchmarks import load_benchmarks
from exobench.datasets.generate import generate
from exobench.datasets.plan import plan
from exobench.errors import ConfigError, UnknownNameError

ROOT = Path(__file__).resolve().parents[1]
CLI = [sys.executable, "-m", "exobench.cli.main"]
FAST = {"episodes": 2, "size": 24, "action_repeat": 25, "episodes_per_shard": 1}  # 40-step episodes


@pytest.fixture(scope="module")
def benchmarks():
    return load_benchmarks(ROOT / "benchmarks.yaml")


@pytest.fixture(scope="module")
def hard(benchmarks, tmp_path_factory):
    out = tmp_path_factory.mktemp("hard")
    specs = plan(benchmarks, "hard-exo", tasks=["cheetah-run"], qualities=["random"], overrides=FAST)
    report = generate(specs, out, workers=1, progress=False, command="test")
    return out, report


@pytest.mark.parametrize("suite", ["easy-exo", "medium-exo"])
def test_tiny_generate_of_each_suite(benchmarks, suite, tmp_path):
    specs = plan(benchmarks, suite, tasks=["cheetah-run"], qualities=["random"], overrides=FAST)
    report = generate(specs, tmp_path, workers=1, progress=False)
    assert [d["status"] for d in report.datasets] == ["written"] * len(specs)
    for spec in specs:
        ds = D.load(tmp_path / spec.id)
        assert len(ds) == 2 and ds.num_steps == 80
        assert ds.metadata["variant"] == spec.variant


def test_variants_share_behaviour_and_differ_in_exo(hard):
    out, report = hard
    ids = [d["id"] for d in report.datasets]
    assert ids == [
        "cheetah-run-hard-image-random",
        "cheetah-run-hard-video-random",
        "cheetah-run-hard-grid-random",
    ]
    episodes = [D.load(out / i).episode(1) for i in ids]
    for other in episodes[1:]:
        np.testing.assert_array_equal(episodes[0]["actions"], other["actions"])
        np.testing.assert_array_equal(episodes[0]["physics/qpos"], other["physics/qpos"])
        np.testing.assert_array_equal(episodes[0]["rewards"], other["rewards"])
        assert not np.array_equal(episodes[0]["pixels"], other["pixels"])
    assert episodes[2]["exo/others_qpos"].shape == (41, 8, 9)
    assert len(set(episodes[1]["exo/frame_index"])) > 10


def test_stored_frames_are_the_live_environment_frames(hard):
    import exobench

    out, _ = hard
    ds = D.load(out / "cheetah-run-hard-video-random")
    ep = ds.episode(0)
    env = exobench.make("cheetah-run", "background-video-episode", size=24, action_repeat=25, seed=0)
    obs, _ = env.reset(seed=0, options={"episode": 0})
    np.testing.assert_array_equal(obs["pixels"], ep["pixels"][0])
    np.testing.assert_allclose(obs["state"], ep["state"][0])
    env.close()


def test_metadata_records_what_reproduces_it(hard):
    out, _ = hard
    meta = json.loads((out / "cheetah-run-hard-image-random" / "metadata.json").read_text())
    assert meta["command"] == "test" and meta["episodes"] == 2 and meta["steps"] == 80
    assert meta["versions"]["mujoco"] and meta["renderer"]["mujoco_gl"] in ("egl", "osmesa")
    assert meta["renderer"]["profile"]["name"] == "fast"
    assert meta["assets"] and all(a["licence"] and a["source"] == "embedded" for a in meta["assets"])
    assert meta["spec"]["seed"] == 0 and meta["distractor"]["kind"] == "background-image-episode"
    assert (out / "cheetah-run-hard-image-random" / "preview.png").is_file()


def test_qlearning_never_pairs_across_episodes(hard):
    out, _ = hard
    ds = D.load(out / "cheetah-run-hard-image-random")
    q = ds.qlearning_dataset()
    first, second = ds.episode(0, pixels=False), ds.episode(1, pixels=False)
    np.testing.assert_array_equal(q["next_observations"][39], first["state"][40])  # the last step's own next
    np.testing.assert_array_equal(q["observations"][40], second["state"][0])
    assert q["timeouts"][39] and not q["timeouts"][38]


def test_sampler_stacks_within_episodes(hard):
    out, _ = hard
    ds = D.load(out / "cheetah-run-hard-video-random")
    batch = ds.sampler(batch_size=128, frame_stack=3, max_k=15, seed=0).sample()
    assert batch["obs"].shape == (128, 9, 24, 24) and batch["obs"].dtype == np.uint8
    assert batch["k"].min() >= 1 and batch["k"].max() <= 15
    ep = ds.episode(0)
    sampler = ds.sampler(batch_size=1, frame_stack=3)
    stacked = sampler.stack(np.array([0]), np.array([0]))[0]
    for j in range(3):  # at the episode start the first frame repeats
        np.testing.assert_array_equal(stacked[3 * j : 3 * j + 3], ep["pixels"][0].transpose(2, 0, 1))
    stacked = sampler.stack(np.array([5]), np.array([0]))[0]
    np.testing.assert_array_equal(stacked[0:3], ep["pixels"][3].transpose(2, 0, 1))


def test_torch_dataset_of_steps(hard):
    import torch

    out, _ = hard
    ds = D.load(out / "cheetah-run-hard-video-random")
    steps = D.torch_dataset(ds, frame_stack=3)
    assert len(steps) == 80
    loader = torch.utils.data.DataLoader(steps, batch_size=16, shuffle=True)
    batch = next(iter(loader))
    assert batch["obs"].shape == (16, 9, 24, 24) and batch["action"].shape == (16, 6)
    last = steps[39]
    ep = ds.episode(0)
    assert bool(last["done"]) and torch.equal(
        last["next_obs"][6:], torch.from_numpy(ep["pixels"][40].transpose(2, 0, 1))
    )
    first_of_next = steps[40]
    assert torch.equal(
        first_of_next["obs"][0:3], first_of_next["obs"][6:9]
    )  # frames repeat at an episode start


def _shard_bytes(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.glob("shard_*.h5"))}


def test_worker_count_does_not_change_the_bytes(benchmarks, tmp_path):
    specs = plan(benchmarks, "smoke", variants=["hard-video"], qualities=["random"], overrides=FAST)
    generate(specs, tmp_path / "one", workers=1, progress=False)
    generate(specs, tmp_path / "two", workers=2, progress=False)
    a, b = _shard_bytes(tmp_path / "one" / specs[0].id), _shard_bytes(tmp_path / "two" / specs[0].id)
    assert len(a) == 2 and a == b


def test_killed_generate_resumes_to_the_same_bytes(tmp_path):
    args = [
        *CLI,
        "generate",
        "--suite",
        "smoke",
        "--variants",
        "easy-clean",
        "--qualities",
        "random",
        "--episodes",
        "6",
        "--size",
        "24",
        "--workers",
        "1",
        "--config",
        str(tmp_path / "b.yaml"),
    ]
    text = (ROOT / "benchmarks.yaml").read_text().replace("  seed: 0", "  seed: 0\n  episodes_per_shard: 1")
    (tmp_path / "b.yaml").write_text(text)
    folder = tmp_path / "killed" / "cartpole-swingup-easy-clean-random"
    proc = subprocess.Popen(
        [*args, "--out", str(tmp_path / "killed")], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    deadline = time.time() + 240
    while len(list(folder.glob("shard_*.h5"))) < 2 and time.time() < deadline:
        time.sleep(0.1)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not (folder / "metadata.json").exists()
    again = subprocess.run([*args, "--out", str(tmp_path / "killed")], capture_output=True, text=True)
    assert again.returncode == 2 and "--resume" in again.stderr
    done = subprocess.run(
        [*args, "--out", str(tmp_path / "killed"), "--resume"], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    clean = subprocess.run([*args, "--out", str(tmp_path / "clean")], capture_output=True, text=True)
    assert clean.returncode == 0, clean.stderr
    assert _shard_bytes(folder) == _shard_bytes(tmp_path / "clean" / folder.name)
    assert len(_shard_bytes(folder)) == 6


def test_existing_datasets_are_not_overwritten(benchmarks, tmp_path):
    specs = plan(benchmarks, "smoke", variants=["easy-clean"], qualities=["random"], overrides=FAST)
    generate(specs, tmp_path, workers=1, progress=False)
    shard = tmp_path / specs[0].id / "shard_0000.h5"
    before = shard.stat().st_mtime_ns
    report = generate(specs, tmp_path, workers=1, progress=False)
    assert report.datasets[0]["status"] == "exists" and shard.stat().st_mtime_ns == before
    report = generate(specs, tmp_path, workers=1, progress=False, overwrite=True)
    assert report.datasets[0]["status"] == "written"


def test_shipped_policy_collects_expert_data(benchmarks, tmp_path):
    specs = plan(
        benchmarks,
        "smoke",
        variants=["easy-clean"],
        qualities=["expert"],
        overrides={"episodes": 1, "size": 24, "action_repeat": 2},
    )
    report = generate(specs, tmp_path, workers=1, progress=False)
    meta = json.loads((tmp_path / specs[0].id / "metadata.json").read_text())
    assert meta["behaviour_policy"]["quality"]["step"] == 50_000
    assert report.datasets[0]["return_mean"] > 600  # the shipped cartpole expert swings up


def test_bad_input(benchmarks, tmp_path):
    with pytest.raises(UnknownNameError, match="unknown suite"):
        plan(benchmarks, "impossible-exo")
    with pytest.raises(ConfigError, match="not in suite"):
        plan(benchmarks, "hard-exo", tasks=["cartpole-swingup"])
    with pytest.raises(ConfigError, match=r"not a policy folder"):
        specs = plan(benchmarks, "hard-exo", tasks=["cheetah-run"], qualities=["expert"], overrides=FAST)
        generate(specs, tmp_path, workers=1, progress=False, policies=tmp_path / "nope")
    blocker = tmp_path / "file"
    blocker.write_text("x")
    specs = plan(benchmarks, "smoke", variants=["easy-clean"], qualities=["random"], overrides=FAST)
    with pytest.raises(ConfigError, match="cannot write to the output folder"):
        generate(specs, blocker / "sub", workers=1, progress=False)
    out = subprocess.run(
        [sys.executable, "-m", "exobench.cli.main", "generate", "--suite", "nope"],
        capture_output=True,
        text=True,
    )
    assert (
        out.returncode == 2
        and out.stderr.startswith("error: unknown suite")
        and "Traceback" not in out.stderr
    )


def test_shards_are_complete_and_compressed(hard):
    # That they hold no timestamps is what the byte-identity tests above show (runs seconds apart).
    out, _ = hard
    with h5py.File(out / "cheetah-run-hard-image-random" / "shard_0000.h5", "r") as f:
        assert f.attrs["complete"]
        assert f["observations/pixels"].compression == "gzip"
        assert f["observations/pixels"].chunks[0] == 41  # one episode's 41 frames (under 64)


def test_a_full_disk_is_a_clear_error_and_damages_nothing(benchmarks, tmp_path):
    disk = tmp_path / "small-disk"
    disk.mkdir()
    mounted = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=600k", "tmpfs", str(disk)], capture_output=True
    )
    if mounted.returncode != 0:
        pytest.skip("needs root to mount a small tmpfs")
    try:
        first = plan(
            benchmarks,
            "smoke",
            variants=["easy-clean"],
            qualities=["random"],
            overrides={**FAST, "episodes": 1},
        )
        generate(first, disk, workers=1, progress=False)  # fits
        before = _shard_bytes(disk / first[0].id)
        big = plan(
            benchmarks,
            "smoke",
            variants=["hard-video"],
            qualities=["random"],
            overrides={**FAST, "episodes": 40, "size": 64},
        )
        out = subprocess.run(
            [
                *CLI,
                "generate",
                "--suite",
                "smoke",
                "--variants",
                "hard-video",
                "--qualities",
                "random",
                "--episodes",
                "40",
                "--size",
                "64",
                "--workers",
                "1",
                "--out",
                str(disk),
            ],
            capture_output=True,
            text=True,
        )
        assert out.returncode == 2, out.stderr
        assert "No space left on device" in out.stderr and "Traceback" not in out.stderr
        assert not list((disk / big[0].id).glob("*.tmp")) if (disk / big[0].id).exists() else True
        assert _shard_bytes(disk / first[0].id) == before  # what was written before is intact
    finally:
        subprocess.run(["umount", str(disk)], capture_output=True)
