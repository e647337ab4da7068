"""Frames/s of every distractor kind against the bare render loop, measured side by side.

The baseline is what any user would write: a dm_control environment stepped with
action repeat and one persistent ``mujoco.Renderer`` of the same visual profile
and size rendering each agent step. Each kind runs the full exobench
environment (physics, distractor, compositing, ground truth). Rounds are
interleaved and the median is reported, so load on the machine hits all alike.

    python benchmarks/bench_distractors.py                 # fast profile, 84x84
    python benchmarks/bench_distractors.py --profile standard --frames 150
    python benchmarks/bench_distractors.py --quick         # seconds: a smoke run

Writes benchmarks/results/bench_distractors.{json,md} (``-standard`` for that profile; ``--results DIR``).

Goal (issue 2): ratio >= 0.8 for every kind except the grid, which renders nine agents.
"""

from __future__ import annotations

import statistics
import sys
import time
from functools import partial

import numpy as np
from _common import bare_loop, base_parser, foreign_note, machine, machine_line, measured, write_results

import exobench
from exobench.envs.suites import VARIANTS

GOAL = 0.8


def exobench_loop(task: str, kind: str, size: int, profile: str, frames: int) -> float:
    """Frames/s of exobench.make(task, kind) under random actions, ground truth included."""
    env = exobench.make(task, kind, size=size, profile=profile, seed=0)
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    start = time.perf_counter()
    for _ in range(frames):
        _, _, terminated, truncated, _ = env.step(rng.uniform(env.action_space.low, env.action_space.high))
        if terminated or truncated:
            env.reset()
    fps = frames / (time.perf_counter() - start)
    env.close()
    return fps


def main(argv: list[str] | None = None) -> int:
    parser = base_parser(__doc__)
    parser.add_argument("--frames", type=int, default=400, help="frames per measurement")
    parser.add_argument("--rounds", type=int, default=3, help="interleaved rounds; the median is shown")
    args = parser.parse_args(argv)
    if args.quick:
        args.frames, args.rounds = 30, 1

    info = machine()
    kinds = list(dict.fromkeys(v.distractor for v in VARIANTS))
    samples: dict[str, list[float]] = {"bare": [], **{k: [] for k in kinds}}
    foreign: dict[str, list[float]] = {k: [] for k in samples}
    retries = 0 if args.quick else args.retries
    for r in range(args.rounds):
        print(f"round {r + 1}/{args.rounds}", file=sys.stderr)
        loops = {"bare": partial(bare_loop, args.task, args.size, args.profile, args.frames)}
        for kind in kinds:
            n = max(50, args.frames // 4) if kind == "multi-agent-grid" else args.frames
            loops[kind] = partial(exobench_loop, args.task, kind, args.size, args.profile, n)
        for key, loop in loops.items():
            fps, busy = measured(loop, retries)
            samples[key].append(fps)
            foreign[key].append(busy)

    bare = statistics.median(samples["bare"])
    title = f"{args.task}, {args.size}x{args.size}, profile {args.profile}, median of {args.rounds} rounds"
    print(f"\n{title}\n{machine_line(info)}")
    print(f"{'loop':<38} {'frames/s':>9} {'ratio':>7}  goal")
    print(f"{'bare mujoco.Renderer':<38} {bare:>9.1f} {1.0:>7.2f}")
    table = [title, "", "| loop | frames/s | ratio | goal |", "| --- | ---: | ---: | --- |"]
    table.append(f"| bare `mujoco.Renderer` loop | {bare:.1f} | 1.00 | |")
    failed, medians = [], {"bare": bare}
    for kind in kinds:
        fps = medians[kind] = statistics.median(samples[kind])
        ratio = fps / bare
        goal = "(nine renders)" if kind == "multi-agent-grid" else ("ok" if ratio >= GOAL else f"< {GOAL}")
        if kind != "multi-agent-grid" and ratio < GOAL:
            failed.append(kind)
        print(f"{kind:<38} {fps:>9.1f} {ratio:>7.2f}  {goal}")
        table.append(f"| `{kind}` | {fps:.1f} | {ratio:.2f} | {goal} |")
    worst = min((k for k in kinds if k != "multi-agent-grid"), key=lambda k: medians[k])
    summary = [
        f"Lowest ratio (grid aside): {worst} {medians[worst] / bare:.2f} (goal >= {GOAL}); "
        + (f"below the goal: {', '.join(failed)}." if failed else "every kind meets it.")
    ]
    summary.append(foreign_note(foreign, retries))
    print("\n" + "\n".join(summary))
    data = {
        "foreign_cores": foreign,
        "machine": info,
        "frames_per_second": medians,
        "ratio": {k: medians[k] / bare for k in kinds},
        "samples": samples,
        "goal": GOAL,
        "below_goal": failed,
    }
    tag = "" if args.profile == "fast" else args.profile
    write_results("bench_distractors", args, data, table, summary, tag=tag)
    return 0


if __name__ == "__main__":
    sys.exit(main())
