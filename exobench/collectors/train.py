"""Train SAC (stable-baselines3) on a task's state and keep evaluated checkpoints.

Output folder::

    config.json            the run's arguments, versions, exact command
    checkpoints/step_*.npz actor weights at each evaluation (tensors only)
    checkpoints.jsonl      one line per evaluation: step, wall time, returns
    replay/episode_*.npz   every training episode as a physics trajectory (medium-replay)
    resume/                SB3 model and replay buffer, for --resume (not for sharing)
    card.json, card.md     the policy card: qualities, returns, command, versions
    policies/{medium,expert}.npz   the selected checkpoints

One process trains one seed on one core (``torch.set_num_threads(1)``): run one
command per core for several seeds or tasks.
"""

from __future__ import annotations

import json
import shlex
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from exobench.collectors.cards import write_card
from exobench.collectors.policy import Policy, actor_arrays, save_weights
from exobench.collectors.trajectories import RecordEpisodes, episode_files, load_episode
from exobench.envs.seeding import dataset_rng
from exobench.envs.task_env import TaskEnv
from exobench.errors import ConfigError

EVAL_SEED_OFFSET = 1_000_003  # evaluation episodes never share seeds with training ones
REPLAY_SIZE = 1_000_000  # SB3's default; fixed, so that a run extended by --resume trains as one run


@dataclass
class TrainConfig:
    """Arguments of one SAC run (defaults: SB3's SAC, V-D4RL's action repeat)."""

    task: str = "cheetah-run"
    steps: int = 300_000
    seed: int = 0
    action_repeat: int = 2
    eval_every: int = 10_000
    eval_episodes: int = 10
    learning_starts: int = 5_000
    learning_rate: float = 3e-4
    batch_size: int = 256
    hidden: tuple[int, ...] = (256, 256)
    device: str = "cpu"
    threads: int = 1


def evaluate(policy: Policy, task: str, action_repeat: int, episodes: int, seed: int) -> list[float]:
    """Returns of ``episodes`` stochastic episodes (as data is collected), seeded."""
    env = TaskEnv(task, action_repeat=action_repeat, seed=seed)
    rng = dataset_rng(seed, "evaluate")
    returns = []
    for k in range(episodes):
        state, _ = (
            env.reset(seed=seed, options={"episode": k}) if k == 0 else env.reset(options={"episode": k})
        )
        total, done = 0.0, False
        while not done:
            state, reward, terminated, truncated, _ = env.step(policy.act(state, rng))
            total += reward
            done = terminated or truncated
        returns.append(total)
    env.close()
    return returns


class _Run:
    """The files of one training run, and the step at which it stands."""

    def __init__(self, out: Path):
        self.out = out
        self.checkpoints = out / "checkpoints"
        self.replay = out / "replay"
        self.resume = out / "resume"
        self.log = out / "checkpoints.jsonl"

    def rows(self) -> list[dict[str, Any]]:
        if not self.log.exists():
            return []
        return [json.loads(line) for line in self.log.read_text().splitlines() if line.strip()]

    def resume_state(self) -> dict[str, Any] | None:
        path = self.resume / "state.json"
        return json.loads(path.read_text()) if path.exists() else None

    def prune_after(self, step: int) -> int:
        """Drop what was written after the last saved state; return the next episode index."""
        kept = [r for r in self.rows() if r["step"] <= step]
        self.log.write_text("".join(json.dumps(r) + "\n" for r in kept))
        files = episode_files(self.replay)
        for path in files:
            if int(load_episode(path)["end_step"]) > step:
                path.unlink()
        for ckpt in self.checkpoints.glob("step_*.npz"):
            if int(ckpt.stem.split("_")[1]) > step:
                ckpt.unlink()
        return len(episode_files(self.replay))


def train_policy(
    config: TrainConfig,
    out: str | Path,
    resume: bool = False,
    overwrite: bool = False,
    progress: bool = True,
    command: str | None = None,
) -> dict[str, Any]:
    """Train SAC, evaluating and checkpointing every ``eval_every`` steps; return the card."""
    import torch
    from stable_baselines3 import SAC
    from stable_baselines3.common.callbacks import BaseCallback
    from tqdm.auto import tqdm

    if config.steps < 1 or config.eval_every < 1 or config.eval_episodes < 1:
        raise ConfigError("steps, eval_every and eval_episodes must be positive")
    run = _Run(Path(out))
    state = run.resume_state()
    if (run.out / "config.json").exists() and not resume:
        if not overwrite:
            raise ConfigError(
                f"{run.out} already holds a training run: pass --resume to continue it or --overwrite"
            )
        import shutil

        shutil.rmtree(run.out)
        state = None
    if resume and state is None and (run.out / "config.json").exists():
        raise ConfigError(
            f"{run.out} has no saved state to resume from (it stopped before the first checkpoint)"
        )
    run.out.mkdir(parents=True, exist_ok=True)
    if resume and state is not None:
        saved = json.loads((run.out / "config.json").read_text())["config"]
        saved["hidden"] = tuple(saved["hidden"])
        if {**saved, "steps": config.steps} != {**asdict(config), "steps": config.steps}:
            raise ConfigError(f"--resume with different arguments than {run.out / 'config.json'} records")
    torch.set_num_threads(config.threads)
    command = command or " ".join(shlex.quote(a) for a in sys.argv)
    from exobench.envs.env import versions

    history = []
    if resume and (run.out / "config.json").exists():
        old = json.loads((run.out / "config.json").read_text())
        history = old.get("history", [old["command"]])
    (run.out / "config.json").write_text(
        json.dumps(
            {
                "config": asdict(config),
                "command": command,
                "history": [*history, command],
                "versions": versions(),
            },
            indent=2,
        )
    )

    done_steps = int(state["step"]) if state else 0
    elapsed = float(state["wall_s"]) if state else 0.0
    first_episode = run.prune_after(done_steps) if state else 0
    env = RecordEpisodes(
        TaskEnv(config.task, config.action_repeat, seed=config.seed), run.replay, first_episode, done_steps
    )
    if state:
        model = SAC.load(run.resume / "sac.zip", env=env, device=config.device)
        model.load_replay_buffer(run.resume / "replay_buffer.pkl")
    else:
        model = SAC(
            "MlpPolicy",
            env,
            learning_rate=config.learning_rate,
            buffer_size=REPLAY_SIZE,
            learning_starts=config.learning_starts,
            batch_size=config.batch_size,
            policy_kwargs={"net_arch": list(config.hidden)},
            seed=config.seed,
            device=config.device,
            verbose=0,
        )
    low, high = env.action_space.low, env.action_space.high

    class Checkpoints(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.bar = tqdm(
                total=config.steps,
                initial=done_steps,
                desc=f"SAC {config.task}",
                unit="step",
                disable=not progress,
                smoothing=0.05,
            )
            self.start = time.perf_counter()

        def _on_step(self) -> bool:
            self.bar.update(1)
            return True

        def _on_rollout_end(self) -> None:
            # After SB3 stored the step's transition (on_step comes before that).
            if self.num_timesteps % config.eval_every == 0 or self.num_timesteps == config.steps:
                checkpoint(
                    self.model, self.num_timesteps, elapsed + time.perf_counter() - self.start, self.bar
                )

        def _on_training_end(self) -> None:
            self.bar.close()

    def checkpoint(sb3_model, step: int, wall_s: float, bar) -> None:
        meta = {"task": config.task, "step": step, "seed": config.seed, "action_repeat": config.action_repeat}
        path = run.checkpoints / f"step_{step:07d}.npz"
        save_weights(path, actor_arrays(sb3_model), {**meta, "low": low.tolist(), "high": high.tolist()})
        returns = evaluate(
            Policy.load(path),
            config.task,
            config.action_repeat,
            config.eval_episodes,
            config.seed + EVAL_SEED_OFFSET,
        )
        row = {
            "step": step,
            "wall_s": round(wall_s, 1),
            "return_mean": float(np.mean(returns)),
            "return_std": float(np.std(returns)),
            "returns": [round(r, 2) for r in returns],
        }
        with open(run.log, "a") as fh:
            fh.write(json.dumps(row) + "\n")
        run.resume.mkdir(exist_ok=True)
        # Write beside, then rename, state.json last: a kill at any point leaves a consistent set.
        sb3_model.save(run.resume / "sac.tmp.zip")
        sb3_model.save_replay_buffer(run.resume / "replay_buffer.tmp.pkl")
        (run.resume / "sac.tmp.zip").replace(run.resume / "sac.zip")
        (run.resume / "replay_buffer.tmp.pkl").replace(run.resume / "replay_buffer.pkl")
        tmp = run.resume / "state.json.tmp"
        tmp.write_text(json.dumps({"step": step, "wall_s": wall_s, "episodes": env.index}))
        tmp.replace(run.resume / "state.json")
        write_card(run.out, config, command)
        bar.set_postfix(ret=f"{row['return_mean']:.0f}")

    remaining = config.steps - done_steps
    if remaining > 0:
        model.learn(remaining, callback=Checkpoints(), reset_num_timesteps=not state, progress_bar=False)
    env.close()
    return write_card(run.out, config, command, final=True)
