"""Policy cards: which checkpoint is which quality, what each returns, how it was made.

The qualities, as V-D4RL defines them:

* ``random``: uniform actions;
* ``expert``: the final policy;
* ``medium``: the first checkpoint whose evaluation return reaches half of the expert's;
* ``medium-replay``: the training episodes collected up to the medium checkpoint;
* ``medium-expert``: medium and expert data together.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from exobench.collectors.policy import Policy
from exobench.collectors.trajectories import episode_files, load_episode

MEDIUM_FRACTION = 0.5


def select_qualities(rows: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Pick the expert (last) and medium (first reaching half of it) checkpoints."""
    if not rows:
        return {}
    expert = rows[-1]
    target = MEDIUM_FRACTION * expert["return_mean"]
    medium = next((r for r in rows if r["return_mean"] >= target), expert)
    return {"expert": expert, "medium": medium}


def _random_returns(out: Path, config) -> list[float]:
    """Evaluation returns of the uniform random policy (computed once, cached)."""
    path = out / "random_eval.json"
    if path.exists():
        return json.loads(path.read_text())["returns"]
    from exobench.collectors.train import EVAL_SEED_OFFSET, evaluate
    from exobench.envs.task_env import TaskEnv

    env = TaskEnv(config.task, config.action_repeat)
    policy = Policy.uniform(env.action_space.low, env.action_space.high)
    env.close()
    returns = evaluate(
        policy, config.task, config.action_repeat, config.eval_episodes, config.seed + EVAL_SEED_OFFSET
    )
    path.write_text(json.dumps({"returns": returns}))
    return returns


def _replay_stats(out: Path, until_step: int) -> dict[str, Any]:
    returns, steps, count = [], 0, 0
    for path in episode_files(out / "replay"):
        episode = load_episode(path)
        if int(episode["end_step"]) > until_step:
            break
        returns.append(float(episode["rewards"].sum()))
        steps += len(episode["rewards"])
        count += 1
    return {
        "episodes": count,
        "steps": steps,
        "until_step": until_step,
        "return_mean": float(np.mean(returns)) if returns else None,
        "return_std": float(np.std(returns)) if returns else None,
    }


def write_card(out: str | Path, config, command: str, final: bool = False) -> dict[str, Any]:
    """Write card.json and card.md from the run's files; with ``final``, copy the chosen policies."""
    out = Path(out)
    rows = (
        [json.loads(line) for line in (out / "checkpoints.jsonl").read_text().splitlines() if line.strip()]
        if (out / "checkpoints.jsonl").exists()
        else []
    )
    chosen = select_qualities(rows)
    random_returns = _random_returns(out, config)
    meta = json.loads((out / "config.json").read_text())
    qualities: dict[str, Any] = {
        "random": {
            "return_mean": float(np.mean(random_returns)),
            "return_std": float(np.std(random_returns)),
            "episodes": len(random_returns),
        },
    }
    for name in ("medium", "expert"):
        if name in chosen:
            r = chosen[name]
            qualities[name] = {
                "step": r["step"],
                "return_mean": r["return_mean"],
                "return_std": r["return_std"],
                "episodes": len(r["returns"]),
                "file": f"policies/{name}.npz",
            }
    if "medium" in chosen:
        qualities["medium-replay"] = _replay_stats(out, chosen["medium"]["step"])
        qualities["medium-expert"] = {"from": ["medium", "expert"]}
    last = rows[-1] if rows else {"step": 0, "wall_s": 0.0}
    card = {
        "task": config.task,
        "algorithm": "SAC (stable-baselines3) on proprioceptive state",
        "command": command,
        "history": meta.get("history", [command]),  # every command of the run, resumes included
        "seed": config.seed,
        "steps": last["step"],
        "steps_planned": config.steps,
        "wall_time_s": last["wall_s"],
        "final": bool(final and last["step"] >= config.steps),
        "config": meta["config"],
        "versions": meta["versions"],
        "evaluation": f"{config.eval_episodes} stochastic episodes per checkpoint, seeds apart from training",
        "qualities": qualities,
        "reference_returns": {
            "random": qualities["random"]["return_mean"],
            "expert": qualities.get("expert", {}).get("return_mean"),
        },
        "checkpoints": [{k: r[k] for k in ("step", "wall_s", "return_mean", "return_std")} for r in rows],
    }
    if final:
        (out / "policies").mkdir(exist_ok=True)
        for name in ("medium", "expert"):
            if name in chosen:
                shutil.copyfile(
                    out / "checkpoints" / f"step_{chosen[name]['step']:07d}.npz",
                    out / "policies" / f"{name}.npz",
                )
    tmp = out / "card.json.tmp"
    tmp.write_text(json.dumps(card, indent=2))
    tmp.replace(out / "card.json")
    (out / "card.md").write_text(card_markdown(card))
    return card


def card_markdown(card: dict[str, Any]) -> str:
    """The card as a short Markdown page."""
    q = card["qualities"]
    lines = [
        f"# Behaviour policies: {card['task']}",
        "",
        f"{card['algorithm']}, seed {card['seed']}, {card['steps']:,} agent steps "
        f"(action repeat {card['config']['action_repeat']}), {card['wall_time_s'] / 60:.1f} min wall time"
        + ("" if card["final"] else f" (in progress: {card['steps_planned']:,} planned)")
        + ".",
        "",
        f"Command: `{card['command']}`",
        "",
        *(
            ["Run history (stopped and resumed): " + "; then ".join(f"`{c}`" for c in card["history"]), ""]
            if len(card.get("history", [])) > 1
            else []
        ),
        f"Evaluation: {card['evaluation']}.",
        "",
        *([f"**Note.** {card['note']}", ""] if card.get("note") else []),
        "| quality | checkpoint step | return mean | return std |",
        "| --- | ---: | ---: | ---: |",
    ]
    for name in ("random", "medium", "expert"):
        if name in q:
            step = q[name].get("step", "-")
            lines.append(f"| {name} | {step} | {q[name]['return_mean']:.1f} | {q[name]['return_std']:.1f} |")
    if "medium-replay" in q and q["medium-replay"]["return_mean"] is not None:
        mr = q["medium-replay"]
        lines.append(
            f"| medium-replay | training episodes up to step {mr['until_step']} ({mr['episodes']} episodes, "
            f"{mr['steps']:,} steps) | {mr['return_mean']:.1f} | {mr['return_std']:.1f} |"
        )
    lines += ["", "Versions: " + ", ".join(f"{k} {v}" for k, v in card["versions"].items()), ""]
    lines += [
        "## Checkpoints",
        "",
        "| step | wall time (min) | return mean | return std |",
        "| ---: | ---: | ---: | ---: |",
    ]
    for r in card["checkpoints"]:
        lines.append(
            f"| {r['step']} | {r['wall_s'] / 60:.1f} | {r['return_mean']:.1f} | {r['return_std']:.1f} |"
        )
    return "\n".join(lines) + "\n"
