"""From a suite of benchmarks.yaml (and a preset, and command-line overrides) to dataset specs."""

from __future__ import annotations

from typing import Any

from exobench.benchmarks import Benchmarks
from exobench.datasets.generate import EPISODES_PER_SHARD, DatasetSpec
from exobench.envs.suites import get_variant
from exobench.envs.tasks import get_task
from exobench.errors import ConfigError, UnknownNameError

EPISODE_STEPS = 1000  # dm_control's control steps per episode


def plan(
    benchmarks: Benchmarks,
    suite: str,
    preset: str | None = None,
    tasks: list[str] | None = None,
    variants: list[str] | None = None,
    qualities: list[str] | None = None,
    overrides: dict[str, Any] | None = None,
) -> list[DatasetSpec]:
    """The datasets of ``suite``: tasks x qualities x variants, in that order."""
    if suite not in benchmarks.suites:
        raise UnknownNameError(f"suite (in {benchmarks.path})", suite, benchmarks.suites)
    config = benchmarks.suites[suite]
    settings = dict(config.settings)
    if preset is not None:
        if preset not in benchmarks.presets:
            raise UnknownNameError(f"preset (in {benchmarks.path})", preset, benchmarks.presets)
        settings.update(benchmarks.presets[preset])
    settings.update({k: v for k, v in (overrides or {}).items() if v is not None})

    def pick(given: list[str] | None, allowed: tuple[str, ...], what: str, normalise) -> list[str]:
        if not given:
            return list(allowed)
        chosen = [normalise(g) for g in given]
        bad = [c for c in chosen if c not in allowed]
        if bad:
            raise ConfigError(f"{what} {bad} not in suite {suite!r}; it has {', '.join(allowed)}")
        return chosen

    task_list = pick(tasks, config.tasks, "tasks", lambda t: get_task(t).name)
    variant_list = pick(variants, config.variants, "variants", lambda v: get_variant(v).id)
    quality_list = pick(qualities, config.qualities, "qualities", str)
    repeat = int(settings.get("action_repeat", 2))
    per_episode = EPISODE_STEPS // repeat
    specs = []
    for task in task_list:
        for quality in quality_list:
            episodes = settings.get("episodes") or max(
                1, int(settings.get("steps_per_quality", 100_000)) // per_episode
            )
            if quality == "medium-expert" and "episodes" not in settings:
                episodes *= 2
            for variant in variant_list:
                specs.append(
                    DatasetSpec(
                        suite=suite,
                        task=task,
                        variant=variant,
                        quality=quality,
                        episodes=int(episodes),
                        size=int(settings.get("size", 84)),
                        profile=str(settings.get("profile", "fast")),
                        action_repeat=repeat,
                        seed=int(settings.get("seed", 0)),
                        source=str(settings.get("source", "embedded")),
                        exo_mask=bool(settings.get("exo_mask", False)),
                        episodes_per_shard=int(settings.get("episodes_per_shard", EPISODES_PER_SHARD)),
                        random_share=float(settings.get("random_share", 0.0)),
                    )
                )
    return specs
