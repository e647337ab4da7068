"""Frames/s of every distractor kind against the bare render loop, measured side by side.

The baseline is what any user would write: a dm_control environment stepped with
action repeat and one persistent ``mujoco.Renderer`` of the same visual profile
and size rendering each agent step. Each kind runs the full exobench
environment (physics, distractor, compositing, ground truth). Rounds are
interleaved and the median is reported, so load on the machine hits all alike.

    python benchmarks/bench_distractors.py                 # fast profile, 84x84
    python benchmarks/bench_distractors.py --profile standard --frames 150

Goal (issue 2): ratio >= 0.8 for every kind except the grid, which renders nine agents.
"""

from __future__ import annotations

import json
import statistics
import sys
import time

import numpy as np
from _common import bare_loop, base_parser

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
    parser.add_argument("--json", help="also write the results to this JSON file")
    args = parser.parse_args(argv)

    kinds = list(dict.fromkeys(v.distractor for v in VARIANTS))
    samples: dict[str, list[float]] = {"bare": [], **{k: [] for k in kinds}}
    for r in range(args.rounds):
        print(f"round {r + 1}/{args.rounds}", file=sys.stderr)
        samples["bare"].append(bare_loop(args.task, args.size, args.profile, args.frames))
        for kind in kinds:
            n = max(50, args.frames // 4) if kind == "multi-agent-grid" else args.frames
            samples[kind].append(exobench_loop(args.task, kind, args.size, args.profile, n))

    bare = statistics.median(samples["bare"])
    print(f"\n{args.task}, {args.size}x{args.size}, profile {args.profile}, median of {args.rounds} rounds")
    print(f"{'loop':<26} {'frames/s':>9} {'ratio':>7}  goal")
    print(f"{'bare mujoco.Renderer':<26} {bare:>9.1f} {1.0:>7.2f}")
    failed = []
    for kind in kinds:
        fps = statistics.median(samples[kind])
        ratio = fps / bare
        goal = "(nine renders)" if kind == "multi-agent-grid" else ("ok" if ratio >= GOAL else f"< {GOAL}")
        if kind != "multi-agent-grid" and ratio < GOAL:
            failed.append(kind)
        print(f"{kind:<26} {fps:>9.1f} {ratio:>7.2f}  {goal}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"args": vars(args), "samples": samples}, fh, indent=2)
    if failed:
        print(f"\nbelow the {GOAL} goal: {', '.join(failed)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
