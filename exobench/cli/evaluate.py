"""``exobench evaluate`` and ``exobench learners``."""

from __future__ import annotations

from pathlib import Path

import click

from exobench.errors import ConfigError


@click.command("evaluate")
@click.option(
    "--method",
    required=True,
    help="A learner (see `exobench learners`), a comma-separated list, `all`, or package.module:Class.",
)
@click.option("--dataset", "datasets", multiple=True, help="A dataset folder or id (repeatable).")
@click.option("--suite", default=None, help="Every dataset of this suite under --root.")
@click.option(
    "--root",
    default="datasets",
    show_default=True,
    type=click.Path(file_okay=False),
    help="Where dataset ids and --suite are looked up (exobench generate's --out).",
)
@click.option(
    "--protocol",
    default="quick",
    show_default=True,
    type=click.Choice(["quick", "paper", "test"]),
    help="quick: ~30 min per run on a 2-core CPU (small encoder); paper: the paper's schedule, for GPUs.",
)
@click.option("--seeds", default=1, show_default=True, type=click.IntRange(1, 100), help="Seeds 0..N-1.")
@click.option("--device", default="auto", show_default=True, help="auto, cpu, cuda, cuda:1, ...")
@click.option("--out", default="results/evaluate", show_default=True, type=click.Path(file_okay=False))
@click.option("--pretrain-steps", type=click.IntRange(0), default=None, help="Override the protocol's.")
@click.option("--td3bc-steps", type=click.IntRange(0), default=None, help="Override the protocol's.")
@click.option("--eval-episodes", type=click.IntRange(1), default=None, help="Override the protocol's.")
@click.option("--batch-size", type=click.IntRange(2), default=None, help="Pre-training batch size.")
@click.option("--overwrite", is_flag=True, help="Redo runs that already have a result.json.")
@click.option("--quiet", is_flag=True, help="No progress bars.")
def evaluate_cmd(
    method,
    datasets,
    suite,
    root,
    protocol,
    seeds,
    device,
    out,
    pretrain_steps,
    td3bc_steps,
    eval_episodes,
    batch_size,
    overwrite,
    quiet,
) -> None:
    """Pre-train a representation on each dataset, freeze it, score it by TD3+BC and by probes.

    Each (method, dataset, seed) run writes OUT/runs/<dataset>/<method>/seed<k>/result.json and
    resumes from its checkpoints when stopped; finished runs are skipped. At the end OUT holds
    results.csv, leaderboard.md, scores.png, probes.png, curves.png and evaluate.log.

    \b
    exobench evaluate --method acro --dataset datasets/cheetah-run-hard-video-expert
    exobench evaluate --method acro,bc,random --suite smoke --root demo/datasets --seeds 2
    exobench evaluate --method all --suite hard-exo --protocol paper --device cuda
    """
    from exobench.harness.evaluate import evaluate, resolve_dataset, resolve_methods, suite_datasets
    from exobench.harness.protocols import get_protocol

    if bool(datasets) == bool(suite):
        raise ConfigError("pass either --dataset (one or more) or --suite")
    root_path = Path(root)
    names = resolve_methods(method)
    paths = (
        [resolve_dataset(d, root_path) for d in datasets] if datasets else suite_datasets(suite, root_path)
    )
    chosen = get_protocol(protocol).with_overrides(
        pretrain_steps=pretrain_steps,
        td3bc_steps=td3bc_steps,
        eval_episodes=eval_episodes,
        batch_size=batch_size,
    )
    report = evaluate(
        names, paths, list(range(seeds)), chosen, Path(out), device, not quiet, overwrite, echo=click.echo
    )
    click.echo((Path(out) / "leaderboard.md").read_text())
    click.echo("written: " + ", ".join(str(p) for p in report.values()))


@click.command("learners")
def learners_cmd() -> None:
    """List the registered representation learners and the paper each follows."""
    from exobench.harness.learners import learner_names, learner_summary, learners

    for name in learner_names():
        cls = learners.get(name)
        flags = [] if cls.pretrains else ["no pre-training"]
        click.echo(f"{name:14s} {learner_summary(name)}" + (f"  [{', '.join(flags)}]" if flags else ""))
