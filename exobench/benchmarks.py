"""``benchmarks.yaml``: the suites as datasets, validated with errors that name the file and key."""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from exobench.collectors.behaviour import QUALITIES
from exobench.envs.suites import get_variant
from exobench.envs.tasks import get_task
from exobench.errors import ConfigError
from exobench.render.profiles import get_profile

SETTINGS = {
    "size": int,
    "action_repeat": int,
    "profile": str,
    "source": str,
    "steps_per_quality": int,
    "episodes": int,
    "seed": int,
    "exo_mask": bool,
    "episodes_per_shard": int,
    "random_share": float,
    "release": str,
}
SUITE_KEYS = {"summary", "tasks", "variants", "qualities", *SETTINGS}
TOP_KEYS = {"version", "defaults", "suites", "presets", "gridworlds"}
GRIDWORLD_KEYS = {
    "summary",
    "tasks",
    "sizes",
    "samples",
    "episode_length",
    "cell_px",
    "seed",
    "methods",
    "seeds",
}


@dataclass(frozen=True)
class SuiteConfig:
    """One suite of ``benchmarks.yaml``: tasks x variants x qualities, with render settings."""

    name: str
    tasks: tuple[str, ...]
    variants: tuple[str, ...]
    qualities: tuple[str, ...]
    settings: dict[str, Any] = field(default_factory=dict)
    summary: str = ""


@dataclass(frozen=True)
class GridworldSuite:
    """One entry of ``gridworlds:``: the paper's push/pull probe table, for some learners."""

    name: str
    tasks: tuple[str, ...]
    sizes: tuple[int, ...]
    methods: tuple[str, ...]
    samples: int = 500_000
    episode_length: int = 100
    cell_px: int = 4
    seed: int = 0
    seeds: int = 1
    summary: str = ""


@dataclass(frozen=True)
class Benchmarks:
    suites: dict[str, SuiteConfig]
    presets: dict[str, dict[str, Any]]
    path: Path
    gridworlds: dict[str, GridworldSuite] = field(default_factory=dict)


def default_path() -> Path:
    """``./benchmarks.yaml`` when run from a checkout, else the copy shipped in the package."""
    local = Path("benchmarks.yaml")
    if local.is_file():
        return local
    return Path(str(resources.files("exobench") / "benchmarks.yaml"))


def _check_settings(where: str, settings: dict[str, Any]) -> dict[str, Any]:
    for key, value in settings.items():
        if key not in SETTINGS:
            raise ConfigError(f"{where}: unknown key {key!r}; valid: {', '.join(sorted(SETTINGS))}")
        kind = SETTINGS[key]
        if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
            raise ConfigError(f"{where}: {key} must be {kind.__name__}, got {value!r}")
    if "profile" in settings:
        get_profile(settings["profile"])
    return settings


def load_benchmarks(path: str | Path | None = None) -> Benchmarks:
    """Read and check ``benchmarks.yaml``; every name is validated against the registries."""
    path = Path(path) if path is not None else default_path()
    if not path.is_file():
        raise ConfigError(f"{path} not found: run from the exobench checkout or pass --config PATH")
    try:
        raw = yaml.safe_load(path.read_text())
    except yaml.YAMLError as err:
        raise ConfigError(f"{path} is not valid YAML: {err}") from None
    if not isinstance(raw, dict) or not isinstance(raw.get("suites"), dict):
        raise ConfigError(f"{path} needs a top-level 'suites:' mapping")
    unknown = set(raw) - TOP_KEYS
    if unknown:
        raise ConfigError(
            f"{path}: unknown top-level keys {sorted(unknown)}; valid: {', '.join(sorted(TOP_KEYS))}"
        )
    defaults = _check_settings(f"{path}: defaults", dict(raw.get("defaults") or {}))
    suites = {}
    for name, body in raw["suites"].items():
        where = f"{path}: suite {name!r}"
        if not isinstance(body, dict):
            raise ConfigError(f"{where} must be a mapping")
        unknown = set(body) - SUITE_KEYS
        if unknown:
            raise ConfigError(
                f"{where}: unknown keys {sorted(unknown)}; valid: {', '.join(sorted(SUITE_KEYS))}"
            )
        missing = [k for k in ("tasks", "variants", "qualities") if not body.get(k)]
        if missing:
            raise ConfigError(f"{where} needs {', '.join(missing)}")
        try:
            tasks = tuple(get_task(t).name for t in body["tasks"])
            variants = tuple(get_variant(v).id for v in body["variants"])
        except ConfigError as err:
            raise ConfigError(f"{where}: {err}") from None
        bad = [q for q in body["qualities"] if q not in QUALITIES]
        if bad:
            raise ConfigError(f"{where}: unknown qualities {bad}; valid: {', '.join(QUALITIES)}")
        own = {k: v for k, v in body.items() if k in SETTINGS}
        settings = {**defaults, **_check_settings(where, own)}
        suites[name] = SuiteConfig(
            name, tasks, variants, tuple(body["qualities"]), settings, body.get("summary", "")
        )
    presets = {}
    for name, body in (raw.get("presets") or {}).items():
        presets[name] = _check_settings(f"{path}: preset {name!r}", dict(body or {}))
    gridworlds = {
        name: _gridworld_suite(f"{path}: gridworld suite {name!r}", name, body)
        for name, body in (raw.get("gridworlds") or {}).items()
    }
    return Benchmarks(suites, presets, path, gridworlds)


def _gridworld_suite(where: str, name: str, body: Any) -> GridworldSuite:
    """Check one ``gridworlds:`` entry (tasks and sizes against the environments; methods are names)."""
    from exobench.gridworld.envs import check_size, check_task

    if not isinstance(body, dict):
        raise ConfigError(f"{where} must be a mapping")
    unknown = set(body) - GRIDWORLD_KEYS
    if unknown:
        raise ConfigError(
            f"{where}: unknown keys {sorted(unknown)}; valid: {', '.join(sorted(GRIDWORLD_KEYS))}"
        )
    missing = [k for k in ("tasks", "sizes", "methods") if not body.get(k)]
    if missing:
        raise ConfigError(f"{where} needs {', '.join(missing)}")
    for key in ("samples", "episode_length", "cell_px", "seed", "seeds"):
        if key in body and (not isinstance(body[key], int) or isinstance(body[key], bool) or body[key] < 0):
            raise ConfigError(f"{where}: {key} must be a non-negative integer, got {body[key]!r}")
    try:
        for task in body["tasks"]:
            check_task(task)
        for size in body["sizes"]:
            check_size(size)
    except ConfigError as err:
        raise ConfigError(f"{where}: {err}") from None
    if not all(isinstance(m, str) for m in body["methods"]):
        raise ConfigError(f"{where}: methods must be learner names")
    fields = {k: v for k, v in body.items() if k not in ("tasks", "sizes", "methods")}
    return GridworldSuite(name, tuple(body["tasks"]), tuple(body["sizes"]), tuple(body["methods"]), **fields)
