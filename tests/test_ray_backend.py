"""``generate --backend ray`` on a real local Ray cluster: local's bytes, retries, resume, errors."""

from __future__ import annotations

import hashlib
import importlib.util
import json
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from exobench.benchmarks import load_benchmarks
from exobench.datasets.backends import RayBackend
from exobench.datasets.generate import generate
from exobench.datasets.plan import plan
from exobench.errors import ConfigError, UnknownNameError

ROOT = Path(__file__).resolve().parents[1]
CLI = [sys.executable, "-m", "exobench.cli.main"]
TINY = {"episodes": 2, "size": 48, "action_repeat": 25, "episodes_per_shard": 1}  # 40-step episodes
needs_ray = pytest.mark.skipif(
    importlib.util.find_spec("ray") is None, reason="Ray is not installed: pip install 'exobench[ray]'"
)


def _specs(variants: list[str]) -> list:
    benchmarks = load_benchmarks(ROOT / "benchmarks.yaml")
    return plan(benchmarks, "smoke", variants=variants, qualities=["random"], overrides=TINY)


def _digests(folder: Path) -> dict[str, str]:
    """SHA-256 of every shard and the preview of a dataset folder."""
    files = [*sorted(folder.glob("shard_*.h5")), folder / "preview.png"]
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in files}


class WrappedRayBackend(RayBackend):
    """The real Ray backend with the job function wrapped by ``wrap`` (for injecting failures)."""

    def __init__(self, wrap: Callable[[Callable], Callable], **kwargs: Any):
        super().__init__(**kwargs)
        self.wrap = wrap

    def map_unordered(self, fn, jobs):
        return super().map_unordered(self.wrap(fn), jobs)


def kill_worker_once(log: str, shard: str) -> Callable[[Callable], Callable]:
    """A wrapper whose task for ``shard`` kills its own worker process the first time it runs.

    Every attempt appends ``<shard> <pid>`` to ``log``. The functions are defined in here, so
    Ray pickles them by value: the workers need not import this test module.
    """

    def wrap(fn):
        def task(job):
            import os
            from pathlib import Path

            name = Path(job[3]).name
            with open(log, "a") as f:
                f.write(f"{name} {os.getpid()}\n")
            killed = Path(log + ".killed")
            if name == shard and not killed.exists():
                killed.write_text("")
                os._exit(1)  # the worker dies as a killed process would: no exception, no cleanup
            return fn(job)

        return task

    return wrap


def fail_with_config_error(log: str) -> Callable[[Callable], Callable]:
    """A wrapper whose tasks raise exobench's own error (a deterministic one: never retried)."""

    def wrap(fn):
        def task(job):
            with open(log, "a") as f:
                f.write("attempt\n")
            from exobench.errors import ConfigError

            raise ConfigError(f"cannot write {job[3]}: No space left on device")

        return task

    return wrap


# -- without a cluster -----------------------------------------------------------------
def test_backend_input_errors(tmp_path):
    specs = _specs(["easy-clean"])
    with pytest.raises(ConfigError, match="needs --backend ray"):
        generate(specs, tmp_path, backend="local", address="127.0.0.1:6379", progress=False)
    with pytest.raises(UnknownNameError, match="unknown backend 'dask'"):
        generate(specs, tmp_path, backend="dask", progress=False)
    out = subprocess.run(
        [*CLI, "generate", "--suite", "smoke", "--address", "127.0.0.1:6379", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 2 and "needs --backend ray" in out.stderr and "Traceback" not in out.stderr


def test_missing_ray_says_how_to_install_it(tmp_path):
    # ``sys.modules["ray"] = None`` makes ``import ray`` fail as it does where Ray is not installed.
    argv = ["exobench", "generate", "--suite", "smoke", "--backend", "ray", "--out", str(tmp_path)]
    code = "\n".join(
        [
            "import sys",
            "sys.modules['ray'] = None",
            f"sys.argv = {argv!r}",
            "from exobench.cli.main import main",
            "main()",
        ]
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 2, out.stderr
    assert "pip install 'exobench[ray]'" in out.stderr and "Traceback" not in out.stderr


@needs_ray
def test_an_address_where_no_cluster_runs_fails_at_once(tmp_path):
    start = time.perf_counter()
    with pytest.raises(ConfigError, match=r"no Ray cluster answers at 127\.0\.0\.1:9"):
        generate(_specs(["easy-clean"]), tmp_path, backend="ray", address="127.0.0.1:9", progress=False)
    assert time.perf_counter() - start < 10
    with pytest.raises(ConfigError, match="is not host:port"):
        generate(_specs(["easy-clean"]), tmp_path, backend="ray", address="headnode", progress=False)


# -- on a real local cluster -----------------------------------------------------------
@pytest.fixture(scope="module")
def cluster():
    """A real two-CPU (no GPU) local Ray cluster; yields its address."""
    import logging

    import ray

    ray.init(num_cpus=2, num_gpus=0, include_dashboard=False, logging_level=logging.WARNING)
    yield ray.get_runtime_context().gcs_address
    ray.shutdown()


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The datasets rendered by the local backend: what Ray must reproduce byte for byte."""
    out = tmp_path_factory.mktemp("local")
    specs = _specs(["easy-clean", "hard-video"])
    generate(specs, out, workers=1, progress=False, command="test")
    return out, specs


@needs_ray
def test_ray_writes_the_same_bytes_as_local(cluster, reference, tmp_path):
    out, specs = reference
    report = generate(specs, tmp_path, workers=2, backend="ray", progress=False, command="test")
    assert [d["status"] for d in report.datasets] == ["written", "written"]
    for spec in specs:
        ours, theirs = _digests(tmp_path / spec.id), _digests(out / spec.id)
        assert len(ours) == 3 and ours == theirs  # two shards and the preview
        meta = json.loads((tmp_path / spec.id / "metadata.json").read_text())
        local = json.loads((out / spec.id / "metadata.json").read_text())
        generation = meta.pop("generation")
        assert generation["backend"] == "ray" and generation["cpus"] == 2 and generation["gpus"] == 0
        assert generation["worker_env"]["LP_NUM_THREADS"] == "1"
        assert local.pop("generation") == {"backend": "local", "workers": 1}
        assert meta == local  # nothing else in the metadata depends on the backend


@needs_ray
def test_a_killed_worker_is_retried_and_the_dataset_is_the_same(cluster, reference, tmp_path):
    out, specs = reference
    log = str(tmp_path / "attempts.log")
    backend = WrappedRayBackend(kill_worker_once(log, "shard_0001.h5"), workers=2, max_retries=2)
    report = generate(specs[1:], tmp_path / "data", backend=backend, progress=False, command="test")
    attempts = Path(log).read_text().split()[::2]
    assert attempts.count("shard_0001.h5") == 2 and attempts.count("shard_0000.h5") == 1
    assert report.datasets[0]["status"] == "written" and report.datasets[0]["episodes"] == 2
    assert _digests(tmp_path / "data" / specs[1].id) == _digests(out / specs[1].id)


@needs_ray
def test_exobench_errors_in_a_task_are_raised_not_retried(cluster, tmp_path):
    log = str(tmp_path / "attempts.log")
    backend = WrappedRayBackend(fail_with_config_error(log), workers=1, max_retries=3)
    with pytest.raises(ConfigError, match="No space left on device"):
        generate(_specs(["easy-clean"]), tmp_path / "data", backend=backend, progress=False)
    assert Path(log).read_text().count("attempt") == 1


@needs_ray
def test_a_killed_ray_driver_resumes_to_the_same_bytes(cluster, tmp_path):
    config = tmp_path / "b.yaml"
    text = (ROOT / "benchmarks.yaml").read_text().replace("  seed: 0", "  seed: 0\n  episodes_per_shard: 1")
    config.write_text(text)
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
        "--config",
        str(config),
        "--out",
        str(tmp_path / "killed"),
    ]
    ray_args = [*args, "--backend", "ray", "--address", cluster, "--workers", "2"]
    folder = tmp_path / "killed" / "cartpole-swingup-easy-clean-random"
    proc = subprocess.Popen(ray_args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while not list(folder.glob("shard_*.h5")) and time.time() < deadline and proc.poll() is None:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not (folder / "metadata.json").exists(), "the run finished before it could be killed"
    assert len(list(folder.glob("shard_*.h5"))) < 6
    done = subprocess.run([*ray_args, "--resume"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    meta = json.loads((folder / "metadata.json").read_text())
    assert meta["episodes"] == 6 and meta["generation"]["backend"] == "ray"
    benchmarks = load_benchmarks(config)
    specs = plan(
        benchmarks,
        "smoke",
        variants=["easy-clean"],
        qualities=["random"],
        overrides={"episodes": 6, "size": 24},
    )
    generate(specs, tmp_path / "clean", workers=2, progress=False)
    assert _digests(folder) == _digests(tmp_path / "clean" / folder.name)
    assert len(_digests(folder)) == 7
