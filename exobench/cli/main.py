"""``exobench``: the command-line entry point; every user error exits 2 with one line."""

from __future__ import annotations

import sys

import click

from exobench._version import __version__
from exobench.cli.assets import assets_cmd
from exobench.cli.datasets import (
    download_cmd,
    export_cmd,
    generate_cmd,
    list_cmd,
    publish_cmd,
    release_cmd,
    show_cmd,
    verify_cmd,
)
from exobench.cli.evaluate import evaluate_cmd, gridworld_cmd, learners_cmd
from exobench.cli.listing import distractors_cmd, envs_cmd
from exobench.cli.policies import train_policy_cmd
from exobench.cli.render import demo_cmd, render_cmd
from exobench.errors import ExobenchError


@click.group(context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(__version__, prog_name="exobench")
def cli() -> None:
    """exobench: visual offline RL under exogenous information.

    Distracted dm_control environments (Easy/Medium/Hard-Exo), rendered
    offscreen with ground truth of what is endogenous and what is exogenous.
    """


cli.add_command(envs_cmd)
cli.add_command(distractors_cmd)
cli.add_command(render_cmd)
cli.add_command(demo_cmd)
cli.add_command(train_policy_cmd)
cli.add_command(assets_cmd)
cli.add_command(generate_cmd)
cli.add_command(show_cmd)
cli.add_command(release_cmd)
cli.add_command(verify_cmd)
cli.add_command(export_cmd)
cli.add_command(publish_cmd)
cli.add_command(download_cmd)
cli.add_command(list_cmd)
cli.add_command(evaluate_cmd)
cli.add_command(learners_cmd)
cli.add_command(gridworld_cmd)


def main(argv: list[str] | None = None) -> None:
    """Run the CLI; turn exobench's errors into ``error: ...`` and exit code 2."""
    try:
        cli.main(args=argv, prog_name="exobench", standalone_mode=False)
    except click.exceptions.Abort:
        click.echo("aborted", err=True)
        sys.exit(130)
    except click.ClickException as err:
        err.show()
        sys.exit(err.exit_code)
    except ExobenchError as err:
        click.echo(f"error: {err}", err=True)
        sys.exit(getattr(err, "exit_code", 2))
    except KeyboardInterrupt:
        click.echo("interrupted", err=True)
        sys.exit(130)


if __name__ == "__main__":
    main()
