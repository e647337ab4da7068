"""Options shared by the commands that make environments."""

from __future__ import annotations

import click

from exobench.render.profiles import PROFILES


def env_options(func):
    """--task, --size, --profile, --seed, --split, --action-repeat."""
    options = [
        click.option(
            "--task", default="cheetah-run", show_default=True, help="dm_control task, domain-task."
        ),
        click.option(
            "--size", default=84, show_default=True, type=int, help="Frame height and width in pixels."
        ),
        click.option(
            "--profile",
            default="fast",
            show_default=True,
            type=click.Choice(sorted(PROFILES)),
            help="Visual profile: standard (dm_control's visuals) or fast (no shadows/reflections/MSAA).",
        ),
        click.option(
            "--seed", default=0, show_default=True, type=int, help="Base seed of every random choice."
        ),
        click.option(
            "--split",
            default="train",
            show_default=True,
            type=click.Choice(["train", "eval"]),
            help="Asset split.",
        ),
        click.option("--action-repeat", default=2, show_default=True, type=int),
    ]
    for option in reversed(options):
        func = option(func)
    return func
