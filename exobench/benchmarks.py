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
TOP_KEYS = {"version", "defaults", "suites", "presets"}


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
class Benchmarks:
    suites: dict[str, SuiteConfig]
    presets: dict[str, dict[str, Any]]
    path: Path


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
    return Benchmarks(suites, presets, path)
