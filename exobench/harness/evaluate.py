"""``exobench evaluate``: the (method x dataset x seed) grid, each run resumable, and the report."""

from __future__ import annotations

import json
import logging
from pathlib import Path
from typing import Any

from exobench.datasets.loader import Dataset
from exobench.errors import ConfigError
from exobench.harness.learners import learner_names, learners
from exobench.harness.protocols import Protocol
from exobench.harness.report import write_report
from exobench.harness.runner import RunKey, check_dataset, has_environment, run_one


def resolve_methods(method: str) -> list[str]:
    """``all``, one name, or a comma-separated list; each must be registered or importable."""
    names = learner_names() if method == "all" else [m.strip() for m in method.split(",") if m.strip()]
    if not names:
        raise ConfigError("--method is empty; name a learner (see `exobench learners`) or `all`")
    from exobench.harness.learners import Learner

    for name in names:
        cls = learners.get(name)  # UnknownNameError lists the choices
        if not (isinstance(cls, type) and issubclass(cls, Learner)):
            raise ConfigError(f"{name!r} is not an exobench Learner subclass (got {cls!r})")
    return names


def resolve_dataset(name: str, root: Path) -> Path:
    """A dataset folder, a dataset id under ``root``, or a downloaded release id."""
    from exobench.datasets.hub import folder_name, release_cache

    candidates = [Path(name), root / name]
    if name.startswith("exobench/"):
        candidates.append(release_cache() / folder_name(name))
    for path in candidates:
        if path.is_dir() and (path / "metadata.json").is_file():
            return path
    raise ConfigError(
        f"dataset {name!r} not found: it is not a dataset folder, not under {root}, and not a downloaded "
        f"release; make it with `exobench generate ... --out {root}` or fetch it with `exobench download`"
    )


def suite_datasets(suite: str, root: Path) -> list[Path]:
    """Every finished dataset of ``suite`` under ``root``."""
    found = []
    for meta in sorted(root.glob("*/metadata.json")):
        try:
            if json.loads(meta.read_text()).get("suite") == suite:
                found.append(meta.parent)
        except (OSError, json.JSONDecodeError):
            continue
    if not found:
        raise ConfigError(
            f"no datasets of suite {suite!r} under {root}; make them with "
            f"`exobench generate --suite {suite} --out {root}` (or pass --root)"
        )
    return found


def _run_job(job: tuple) -> dict[str, Any]:
    """One run as a pure job (a Ray task or a local call): (key, protocol, out, device, overwrite)."""
    key, protocol, out, device, overwrite = job
    return run_one(key, protocol, Path(out), device, progress=False, overwrite=overwrite)


def _line(i: int, n: int, result: dict[str, Any]) -> str:
    ev = result.get("evaluation") or {}
    score = ev.get("normalized_mean")
    endo = result["probes"]["endogenous"]["state"]["ridge_r2"]
    return (
        f"[{i}/{n}] {result['method']} on {result['dataset']['id']} seed {result['seed']}: "
        + (f"return {ev['mean']:.1f}" if ev else "no offline RL")
        + (f", normalised {score:.1f}" if score is not None else "")
        + f", state R² {endo:.3f}"
    )


def evaluate(
    methods: list[str],
    datasets: list[Path],
    seeds: list[int],
    protocol: Protocol,
    out: Path,
    device: str = "auto",
    progress: bool = True,
    overwrite: bool = False,
    echo=print,
    backend: str = "local",
    address: str | None = None,
    workers: int | None = None,
) -> dict[str, Any]:
    """Run every (method, dataset, seed) not yet done, then write the CSV, leaderboard and plots.

    ``backend="local"`` runs them one after another in this process (each uses every core);
    ``"ray"`` runs them as Ray tasks (one CPU each, GPUs shared when the cluster has them),
    on a private local cluster or the one at ``address``. Either way each run resumes from
    its own checkpoints and the report is the same.
    """
    from exobench.harness.training import resolve_device

    if backend == "local":
        device = resolve_device(device)
    out.mkdir(parents=True, exist_ok=True)
    log = logging.getLogger("exobench.evaluate")
    if not any(
        getattr(h, "baseFilename", None) == str((out / "evaluate.log").resolve()) for h in log.handlers
    ):
        handler = logging.FileHandler(out / "evaluate.log")
        handler.setFormatter(logging.Formatter("%(asctime)s %(message)s"))
        log.addHandler(handler)
        log.setLevel(logging.INFO)
        log.propagate = False
    keys = [RunKey(m, str(Path(d).resolve()), s) for d in datasets for m in methods for s in seeds]
    echo(
        f"{len(keys)} run(s): {len(methods)} method(s) x {len(datasets)} dataset(s) x {len(seeds)} seed(s), "
        f"protocol {protocol.name}, device {device}, backend {backend} -> {out}"
    )
    for key in keys:  # bad input fails before any run starts
        dataset = Dataset(key.dataset)
        check_dataset(dataset, key.method)
        if learners.get(key.method).end_to_end and not has_environment(dataset):
            raise ConfigError(
                f"{key.method} trains through offline RL, which {dataset.metadata['dataset_id']} cannot run "
                "(no environment to evaluate in); leave it out of --method"
            )
    if backend == "local":
        for i, key in enumerate(keys, 1):
            log.info("start %s %s seed %d", key.method, key.dataset, key.seed)
            line = _line(i, len(keys), run_one(key, protocol, out, device, progress, overwrite))
            echo(line)
            log.info(line)
    else:
        from exobench.datasets.backends import make_backend

        jobs = [(key, protocol, str(out.resolve()), device, overwrite) for key in keys]
        with make_backend(backend, workers, address) as runner:
            log.info("backend %s", runner.describe())
            for i, result in enumerate(runner.map_unordered(_run_job, jobs), 1):
                line = _line(i, len(keys), result)
                echo(line)
                log.info(line)
    paths = write_report(out)
    log.info("report: %s", {k: str(v) for k, v in paths.items()})
    return paths
