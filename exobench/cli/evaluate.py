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
@click.option(
    "--augmented-copies",
    type=click.IntRange(0),
    default=None,
    help="Also embed N random-shifted copies of every frame for TD3+BC (augmentation-aware).",
)
@click.option("--overwrite", is_flag=True, help="Redo runs that already have a result.json.")
@click.option(
    "--backend",
    type=click.Choice(["local", "ray"]),
    default="local",
    show_default=True,
    help="local: runs one after another here; ray: one Ray task per run (pip install 'exobench[ray]').",
)
@click.option("--address", default=None, help="A running Ray cluster (host:6379, ray://..., auto).")
@click.option(
    "--workers", type=click.IntRange(0), default=None, help="Ray tasks at once [the cluster's CPUs]."
)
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
    augmented_copies,
    overwrite,
    backend,
    address,
    workers,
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
    exobench evaluate --method all --suite hard-exo --backend ray --address auto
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
        augmented_copies=augmented_copies,
    )
    if address and backend != "ray":
        raise ConfigError("--address needs --backend ray")
    report = evaluate(
        names,
        paths,
        list(range(seeds)),
        chosen,
        Path(out),
        device,
        not quiet,
        overwrite,
        echo=click.echo,
        backend=backend,
        address=address,
        workers=workers or None,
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


@click.command("gridworld")
@click.option(
    "--suite", default=None, help="A `gridworlds:` entry of benchmarks.yaml (e.g. acro-manipulation)."
)
@click.option("--task", "tasks", default=None, help="push, pull or push,pull.")
@click.option("--size", "sizes", default=None, help="Grid sizes, 4..8, comma-separated.")
@click.option("--method", default=None, help="Learners, comma-separated, or `all`.")
@click.option("--samples", type=click.IntRange(200), default=None, help="Dataset size [default 500000].")
@click.option("--steps", type=click.IntRange(0), default=None, help="Pre-training steps [protocol: 2000].")
@click.option("--seeds", default=None, type=click.IntRange(1, 100), help="Seeds 0..N-1 [default 1].")
@click.option("--device", default="auto", show_default=True)
@click.option("--root", default="datasets", show_default=True, type=click.Path(file_okay=False))
@click.option("--out", default="results/gridworld", show_default=True, type=click.Path(file_okay=False))
@click.option("--config", type=click.Path(dir_okay=False), default=None, help="Another benchmarks.yaml.")
@click.option("--quiet", is_flag=True, help="No progress bars.")
def gridworld_cmd(
    suite, tasks, sizes, method, samples, steps, seeds, device, root, out, config, quiet
) -> None:
    """The paper's manipulation-gridworld probes: are agent and block kept, and the noise dropped?

    Generates the random-policy datasets that are missing (500,000 samples by default, as in the
    paper), pre-trains each learner, and probes agent, block and exogenous position from the
    frozen representation on held-out episodes. Writes OUT/gridworld.md (the table), .json, .png.

    \b
    exobench gridworld --task push --size 4 --method acro
    exobench gridworld --suite acro-manipulation
    """
    from exobench.benchmarks import load_benchmarks
    from exobench.gridworld.table import run_table
    from exobench.harness.evaluate import resolve_methods
    from exobench.harness.protocols import get_protocol

    entry = None
    if suite:
        bench = load_benchmarks(config)
        if suite not in bench.gridworlds:
            from exobench.errors import UnknownNameError

            raise UnknownNameError("gridworld suite", suite, bench.gridworlds)
        entry = bench.gridworlds[suite]
    elif not (tasks and sizes and method):
        raise ConfigError("pass --suite NAME, or all of --task, --size and --method")
    task_list = tasks.split(",") if tasks else list(entry.tasks)
    try:
        size_list = [int(s) for s in sizes.split(",")] if sizes else list(entry.sizes)
    except ValueError:
        raise ConfigError(f"--size must be integers from 4 to 8, comma-separated; got {sizes!r}") from None
    methods = resolve_methods(method or ",".join(entry.methods))
    n_samples = samples or (entry.samples if entry else 500_000)
    n_seeds = seeds or (entry.seeds if entry else 1)
    protocol = get_protocol("gridworld").with_overrides(pretrain_steps=steps)
    paths = run_table(
        task_list,
        size_list,
        methods,
        n_samples,
        list(range(n_seeds)),
        Path(root),
        Path(out),
        protocol,
        device,
        not quiet,
        entry.seed if entry else 0,
        echo=click.echo,
    )
    click.echo(paths["markdown"].read_text())
    click.echo("written: " + ", ".join(str(p) for p in paths.values()))
