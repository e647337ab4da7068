"""Where ``generate`` renders its shards: local worker processes, or the tasks of a Ray cluster.

A backend maps a pure job function (``render_shard``) over jobs and yields the results as
they complete, in any order. Shards are deterministic, so the backend never changes a
shard's bytes; it is recorded in a dataset's ``metadata.json`` (``generation``), never in
its shards.

- ``local``: a ``multiprocessing`` spawn pool (in-process for one worker or one job).
- ``ray``: one Ray task per shard, on a private local cluster or an existing one
  (``address``). A task whose worker process dies (a killed process, a lost node) is
  retried up to ``max_retries`` times, as is one that raises an unexpected exception;
  exobench's own errors (bad input, a full disk) are deterministic and never retried.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Generator, Sequence
from pathlib import Path
from typing import Any, TypeVar

from exobench import errors
from exobench.errors import ConfigError, ExobenchError

BACKENDS = ("local", "ray")
# Environment of every render worker: one llvmpipe thread per worker process.
WORKER_ENV = {"LP_NUM_THREADS": "1"}
RAY_INSTALL = "pip install 'exobench[ray]'"

J = TypeVar("J")
R = TypeVar("R")


class BackendError(ExobenchError, RuntimeError):
    """A render task failed on the backend for a reason that is not the input's (retries used up)."""


def worker_init() -> None:
    """Initializer of each local worker process: the render thread settings."""
    os.environ.update(WORKER_ENV)


class Backend:
    """Maps a job function over jobs and yields each result as it completes."""

    name = "backend"

    def map_unordered(self, fn: Callable[[J], R], jobs: Sequence[J]) -> Generator[R, None, None]:
        raise NotImplementedError

    def describe(self) -> dict[str, Any]:
        """What ran the jobs, for a dataset's metadata (``generation``)."""
        return {"backend": self.name}

    def renderer_config(self) -> dict[str, Any]:
        """Settings the backend imposes on the renderer (GPUs, ``MUJOCO_GL``); merged into metadata."""
        return {}

    def close(self) -> None:
        """Release what the backend started."""

    def __enter__(self) -> Backend:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class LocalBackend(Backend):
    """A spawn pool of ``workers`` processes on this machine; in-process for one."""

    name = "local"

    def __init__(self, workers: int | None = None):
        if workers is not None and workers < 0:
            raise ConfigError(f"--workers must be 0 (all cores) or more, not {workers}")
        self.workers = workers or os.cpu_count() or 1

    def map_unordered(self, fn: Callable[[J], R], jobs: Sequence[J]) -> Generator[R, None, None]:
        import multiprocessing

        if self.workers <= 1 or len(jobs) <= 1:
            yield from map(fn, jobs)
            return
        ctx = multiprocessing.get_context("spawn")
        pool = ctx.Pool(min(self.workers, len(jobs)), initializer=worker_init)
        try:
            yield from pool.imap_unordered(fn, jobs)
        finally:  # running shards finish (each is written whole or not at all)
            pool.close()
            pool.join()

    def describe(self) -> dict[str, Any]:
        return {"backend": self.name, "workers": self.workers}


def _import_ray():
    try:
        import ray
    except ImportError:
        raise ConfigError(f"the ray backend needs Ray, which is not installed: {RAY_INSTALL}") from None
    return ray


def _ray_task(fn: Callable[[Any], Any], job: Any) -> tuple[str, Any]:
    """Body of every Ray task: run ``fn(job)``; exobench's own errors come back as values, unretried."""
    missing = [f for f in _inputs(job) if not Path(f).exists()]
    if missing:
        import socket

        return (
            "error",
            "ConfigError",
            f"the Ray worker on {socket.gethostname()} cannot see {missing[0]}: on a cluster of several "
            "machines --out must be a folder that every node mounts at the same path",
        )
    try:
        return ("ok", fn(job))
    except ExobenchError as err:
        return ("error", type(err).__name__, str(err))


def _inputs(job: Any) -> list[str]:
    """The input files of a ``render_shard`` job (spec, files, episodes, path); none for other jobs."""
    if isinstance(job, tuple) and len(job) == 4 and isinstance(job[1], list):
        return [str(f) for f in job[1]]
    return []


def _rebuild_error(kind: str, message: str) -> ExobenchError:
    """The driver-side error of a task that failed on exobench's own error ``kind``."""
    cls = getattr(errors, kind, None)
    if isinstance(cls, type) and issubclass(cls, ExobenchError):
        try:
            return cls(message)
        except TypeError:  # an error class whose constructor takes more than a message
            pass
    return ConfigError(message)


class RayBackend(Backend):
    """One Ray task per job on a Ray cluster: a private local one, or the one at ``address``.

    Args:
        address: a running cluster (``ray://host:10001``, ``host:6379``, ``auto``); None
            starts a private local cluster of ``workers`` CPUs (all cores when None) that
            ``close`` shuts down. When Ray is already initialised in this process, that
            connection is used as it is.
        workers: the most tasks running at once [default: the cluster's CPUs].
        max_retries: retries of a task whose worker dies or that raises an unexpected error.
    """

    name = "ray"

    def __init__(self, address: str | None = None, workers: int | None = None, max_retries: int = 3):
        if workers is not None and workers < 0:
            raise ConfigError(f"--workers must be 0 (all of the cluster's CPUs) or more, not {workers}")
        if max_retries < 0:
            raise ConfigError(f"max_retries must be 0 or more, not {max_retries}")
        ray = _import_ray()
        self.ray, self.address, self.max_retries = ray, address, max_retries
        self.owns = not ray.is_initialized()
        if self.owns:
            self._connect(workers)
        resources = ray.cluster_resources()
        self.cpus = max(1, int(resources.get("CPU", 1)))
        self.gpus = float(resources.get("GPU", 0))
        self.workers = workers or self.cpus
        gl = os.environ.get("MUJOCO_GL", "").strip().lower()
        if not gl:
            if self.gpus:
                gl = "egl"  # a GPU's EGL device renders in hardware
            else:
                from exobench.render.backend import ensure_backend

                gl = ensure_backend()  # the workers render as this process would
        self.env_vars = {**WORKER_ENV, "MUJOCO_GL": gl}
        if gl in ("egl", "osmesa"):
            self.env_vars["PYOPENGL_PLATFORM"] = gl
        # Fractional GPUs spread the tasks over the GPUs; Ray sets CUDA_VISIBLE_DEVICES, and
        # MuJoCo's EGL picks the device it names.
        share = min(1.0, self.gpus / self.workers) if self.gpus else 0.0
        self.gpus_per_task = math.floor(share * 10_000) / 10_000 if share else 0.0
        self._task = ray.remote(max_retries=max_retries, retry_exceptions=True)(_ray_task)

    def _connect(self, workers: int | None) -> None:
        import logging

        ray = self.ray
        if self.address is not None:
            _check_reachable(self.address)
        try:
            if self.address is None:
                ray.init(
                    address="local",
                    num_cpus=workers or os.cpu_count() or 1,
                    include_dashboard=False,
                    logging_level=logging.WARNING,
                )
            else:
                ray.init(address=self.address, logging_level=logging.WARNING)
        except (ConnectionError, ValueError, RuntimeError) as err:
            where = f"the Ray cluster at {self.address}" if self.address else "a local Ray cluster"
            hint = (
                "check the address (`ray status` on the head node prints it) or leave --address out "
                "to start a local cluster"
                if self.address
                else "`ray start --head` by hand shows why, or use --backend local"
            )
            reason = _last_line(err).rstrip(".")
            raise ConfigError(f"cannot connect to {where}: {reason}; {hint}") from None

    def map_unordered(self, fn: Callable[[J], R], jobs: Sequence[J]) -> Generator[R, None, None]:
        ray = self.ray
        options: dict[str, Any] = {"num_cpus": 1, "runtime_env": {"env_vars": self.env_vars}}
        if self.gpus_per_task:
            options["num_gpus"] = self.gpus_per_task
        task = self._task.options(**options)
        queue = iter(jobs)
        running: dict[Any, Any] = {}

        def submit() -> None:
            job = next(queue, None)
            if job is not None:
                running[task.remote(fn, job)] = job

        try:
            for _ in range(min(self.workers, len(jobs))):
                submit()
            while running:
                done, _ = ray.wait(list(running), num_returns=1)
                for ref in done:
                    job = running.pop(ref)
                    try:
                        status, *value = ray.get(ref)
                    except ray.exceptions.RayError as err:
                        raise BackendError(
                            f"a render task ({_describe_job(job)}) failed after {self.max_retries} "
                            f"retries: {_last_line(err)}; the shards written so far are kept: "
                            "rerun with --resume"
                        ) from err
                    if status == "error":
                        raise _rebuild_error(*value)
                    submit()
                    yield value[0]
        finally:
            for ref in running:  # an error or a stopped consumer: stop the rest (a shard is
                ray.cancel(ref)  # interrupted as by Ctrl-C, so it leaves no temporary file)

    def describe(self) -> dict[str, Any]:
        nodes = [n for n in self.ray.nodes() if n.get("Alive")]
        return {
            "backend": self.name,
            "ray_version": self.ray.__version__,
            "address": self.address or "local",
            "nodes": len(nodes),
            "cpus": self.cpus,
            "gpus": self.gpus,
            "workers": self.workers,
            "max_retries": self.max_retries,
            "worker_env": dict(self.env_vars),
        }

    def renderer_config(self) -> dict[str, Any]:
        if not self.gpus:
            return {}
        return {
            "mujoco_gl": self.env_vars["MUJOCO_GL"],
            "ray_gpus": self.gpus,
            "gpus_per_task": self.gpus_per_task,
        }

    def close(self) -> None:
        if self.owns and self.ray.is_initialized():
            self.ray.shutdown()


def _check_reachable(address: str, timeout: float = 5.0) -> None:
    """Fail at once when nothing listens at a ``host:port`` address (Ray itself waits for minutes)."""
    import socket

    hostport = address.removeprefix("ray://").rsplit("/", 1)[0]
    host, sep, port = hostport.rpartition(":")
    if not sep or not port.isdigit():
        if address == "auto" or "://" in address:
            return  # Ray resolves these itself
        raise ConfigError(
            f"--address {address!r} is not host:port, ray://host:port or auto; "
            "`ray status` on the head node prints the address"
        )
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=timeout).close()
    except OSError as err:
        raise ConfigError(
            f"no Ray cluster answers at {address}: {err.strerror or err}; start one with "
            "`ray start --head` there, or leave --address out to start a local cluster"
        ) from None


def _describe_job(job: Any) -> str:
    return f"shard {job[3]}" if isinstance(job, tuple) and len(job) == 4 else repr(job)[:80]


def _last_line(err: BaseException) -> str:
    lines = [ln for ln in str(err).splitlines() if ln.strip()]
    return lines[-1] if lines else type(err).__name__


def make_backend(name: str | Backend, workers: int | None = None, address: str | None = None) -> Backend:
    """A backend by name (``local`` or ``ray``), or ``name`` itself when it is one already."""
    if isinstance(name, Backend):
        if address is not None:
            raise ConfigError("pass address to the RayBackend itself, not beside a backend object")
        return name
    if name == "local":
        if address is not None:
            raise ConfigError(
                f"--address {address} needs --backend ray (the local backend runs on this machine only)"
            )
        return LocalBackend(workers)
    if name == "ray":
        return RayBackend(address, workers)
    raise errors.UnknownNameError("backend", name, BACKENDS)
