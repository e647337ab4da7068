"""``benchmarks.yaml``: the suites as datasets, validated with errors that name the fix."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from exobench.envs.suites import get_variant
from exobench.envs.tasks import get_task
from exobench.errors import ConfigError
from exobench.render.profiles import get_profile

QUALITIES = ("random", "medium-replay", "medium", "medium-expert", "expert")
DEFAULT_PATH = Path("benchmarks.yaml")


@dataclass(frozen=True)
class SuiteConfig:
    """One suite of ``benchmarks.yaml``: tasks x variants x qualities, with render settings."""

    name: str
    tasks: tuple[str, ...]
    variants: tuple[str, ...]
    qualities: tuple[str, ...]
    settings: dict[str, Any] = field(default_factory=dict)
    summary: str = ""


def load_benchmarks(path: str | Path = DEFAULT_PATH) -> dict[str, SuiteConfig]:
    """Read and check ``benchmarks.yaml``; every name is validated against the registries."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path} not found: run from the exobench checkout or pass --config PATH")
    try:
        raw = yaml.safe_load(path.read_text())
    except yaml.YAMLError as err:
        raise ConfigError(f"{path} is not valid YAML: {err}") from None
    if not isinstance(raw, dict) or not isinstance(raw.get("suites"), dict):
        raise ConfigError(f"{path} needs a top-level 'suites:' mapping")
    defaults = raw.get("defaults") or {}
    suites = {}
    for name, body in raw["suites"].items():
        where = f"{path}: suite {name!r}"
        if not isinstance(body, dict):
            raise ConfigError(f"{where} must be a mapping")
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
        settings = {
            **defaults,
            **{k: v for k, v in body.items() if k not in ("tasks", "variants", "qualities", "summary")},
        }
        get_profile(settings.get("profile", "fast"))
        suites[name] = SuiteConfig(
            name, tasks, variants, tuple(body["qualities"]), settings, body.get("summary", "")
        )
    return suites
