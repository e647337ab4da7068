"""``exobench train-policy``: SAC behaviour policies with evaluated checkpoints and a card."""

from __future__ import annotations

import click


@click.command("train-policy")
@click.option("--task", default="cheetah-run", show_default=True, help="dm_control task, domain-task.")
@click.option("--steps", default=300_000, show_default=True, type=int, help="Agent steps (action repeat 2).")
@click.option("--seed", default=0, show_default=True, type=int)
@click.option(
    "--out",
    default=None,
    type=click.Path(file_okay=False),
    help="Run folder [default: runs/policies/TASK-sSEED].",
)
@click.option("--eval-every", default=10_000, show_default=True, type=int, help="Steps between checkpoints.")
@click.option("--eval-episodes", default=10, show_default=True, type=int, help="Episodes per evaluation.")
@click.option(
    "--learning-starts", default=5_000, show_default=True, type=int, help="Uniform random warm-up steps."
)
@click.option("--action-repeat", default=2, show_default=True, type=int)
@click.option(
    "--device", default="cpu", show_default=True, help="torch device (cuda for humanoid-grade runs)."
)
@click.option("--resume", is_flag=True, help="Continue a stopped run from its last checkpoint.")
@click.option("--overwrite", is_flag=True, help="Delete an existing run in --out first.")
def train_policy_cmd(
    task,
    steps,
    seed,
    out,
    eval_every,
    eval_episodes,
    learning_starts,
    action_repeat,
    device,
    resume,
    overwrite,
) -> None:
    """Train SAC on a task's state; keep evaluated checkpoints; write the policy card.

    One run uses one core: start one command per core for several tasks or seeds.
    The run folder holds checkpoints, the training episodes as physics trajectories
    (the medium-replay data), the card, and policies/{medium,expert}.npz.
    """
    from exobench.collectors.train import TrainConfig, train_policy
    from exobench.envs.tasks import get_task

    task = get_task(task).name
    out = out or f"runs/policies/{task}-s{seed}"
    config = TrainConfig(
        task=task,
        steps=steps,
        seed=seed,
        action_repeat=action_repeat,
        eval_every=eval_every,
        eval_episodes=eval_episodes,
        learning_starts=learning_starts,
        device=device,
    )
    card = train_policy(config, out, resume=resume, overwrite=overwrite)
    q = card["qualities"]
    click.echo(f"wrote {out}/card.md")
    for name in ("random", "medium", "expert"):
        if name in q:
            click.echo(
                f"  {name:<7} return {q[name]['return_mean']:8.1f} +- {q[name]['return_std']:.1f}"
                + (f"  (step {q[name]['step']})" if "step" in q[name] else "")
            )
