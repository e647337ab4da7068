"""``exobench envs`` and ``exobench distractors``: what is registered."""

from __future__ import annotations

import click

from exobench.envs.suites import VARIANTS
from exobench.envs.tasks import PAPER_TASKS, SUITE_TASKS


@click.command("envs")
@click.option("--all", "show_all", is_flag=True, help="List every Gymnasium id, not only the paper's tasks.")
def envs_cmd(show_all: bool) -> None:
    """List the tasks, the suite variants and their Gymnasium ids."""
    click.echo("Suite variants (gymnasium id: exobench/<task>-<variant>-v0):")
    for v in VARIANTS:
        click.echo(f"  {v.id:<15} {v.suite:<11} {v.distractor}")
    tasks = SUITE_TASKS if show_all else PAPER_TASKS
    which = "all dm_control suite tasks" if show_all else "the paper's; --all for every dm_control task"
    click.echo(f"\nTasks ({which}):")
    for task in tasks:
        click.echo(f"  {task}")
    if show_all:
        click.echo("\nGymnasium ids:")
        for task in tasks:
            click.echo(f"  exobench/{task}-v0")
            for v in VARIANTS:
                click.echo(f"  exobench/{task}-{v.id}-v0")
    else:
        click.echo(
            f"\nExample: gymnasium.make('exobench/{PAPER_TASKS[0]}-hard-video-v0') after 'import exobench'"
        )


@click.command("distractors")
def distractors_cmd() -> None:
    """List the registered distractor kinds (yours too, via the exobench.distractors entry point)."""
    from exobench.distractors import distractors

    click.echo(f"{'kind':<26} {'suite':<11} what it does")
    for name, cls in distractors.items():
        suite = getattr(cls, "suite", None) or "-"
        summary = getattr(cls, "summary", "") or (cls.__doc__ or "").strip().splitlines()[0]
        click.echo(f"{name:<26} {suite:<11} {summary}")
