"""Frames/s of ``exobench generate``: against the bare render loop, 1 against 2 workers, local against Ray.

Measured side by side in one run, on the same task, size and profile, in interleaved
rounds (the median is reported), so load on the machine hits all alike. ``generate``
does everything a dataset needs: physics restore, distractor, ground truth, gzip HDF5
shards, metadata, preview; its clock starts after the trajectories are collected and
includes starting the worker processes.

1. Scaling: the bare loop, ``generate`` with 1 and with 2 local workers
   (default: 8 episodes each of easy-clean and hard-video, 8,016 frames).
2. Ray: 2 local workers against a two-CPU local Ray cluster on a ~2k-frame job (default:
   2 episodes of each variant, 2,004 frames). Each round starts a fresh cluster and lets
   it settle before the clock, so the Ray time includes starting its worker processes as
   the local time includes starting the pool; the cluster's start-up, which a run without
   ``--address`` pays once on top, is reported apart.

    python benchmarks/bench_generate.py                  # cheetah-run, 84x84, fast
    python benchmarks/bench_generate.py --episodes 4 --variants easy-clean,hard-video
    python benchmarks/bench_generate.py --quick          # seconds: a smoke run

Writes benchmarks/results/bench_generate.{json,md} (``--results DIR`` elsewhere).

Goals (issues 4 and 8): generate >= 0.8 of the bare loop per worker; 2 workers >= 1.8x one
(on an idle 2-core machine); Ray >= 0.9 of the local backend (costs at most 10%).
"""

from __future__ import annotations

import importlib.util
import statistics
import sys
import tempfile
import time
from functools import partial
from pathlib import Path

from _common import bare_loop, base_parser, foreign_note, machine, machine_line, measured, write_results

from exobench.benchmarks import load_benchmarks
from exobench.datasets.generate import DatasetSpec, generate
from exobench.datasets.plan import plan

ROOT = Path(__file__).resolve().parents[1]
SCALING_GOAL, RAY_GOAL = 1.8, 0.9


def _specs(args, episodes: int) -> list[DatasetSpec]:
    benchmarks = load_benchmarks(ROOT / "benchmarks.yaml")
    overrides = {
        "episodes": episodes,
        "size": args.size,
        "profile": args.profile,
        "episodes_per_shard": 1,
        "action_repeat": args.action_repeat,
    }
    specs = []
    for variant in args.variants.split(","):
        name = next(n for n, c in benchmarks.suites.items() if variant in c.variants and args.task in c.tasks)
        specs += plan(
            benchmarks, name, tasks=[args.task], variants=[variant], qualities=["random"], overrides=overrides
        )
    return specs


def _bare(args, frames: int) -> tuple[float, int]:
    return bare_loop(args.task, args.size, args.profile, frames, args.action_repeat), frames


def _run(specs: list[DatasetSpec], out: Path, workers: int, backend: str = "local") -> tuple[float, int]:
    """Frames/s and frames of one ``generate`` into ``out`` (rewritten each round)."""
    report = generate(
        specs, out, workers=workers, backend=backend, overwrite=True, progress=False, command="bench"
    )
    return report.frames_per_second, report.frames


def _ray_round(
    specs: list[DatasetSpec], out: Path, settle: float, retries: int
) -> tuple[float, float, float, float]:
    """A fresh two-CPU local Ray cluster: start-up s, frames/s, other processes' cores, shut-down s."""
    import logging

    import ray

    start = time.perf_counter()
    ray.init(num_cpus=2, include_dashboard=False, logging_level=logging.WARNING)
    startup = time.perf_counter() - start
    time.sleep(settle)  # its own start-up work done, as a cluster a user connects to
    try:
        (fps, _), foreign = measured(partial(_run, specs, out, 2, "ray"), retries)
    finally:
        start = time.perf_counter()
        ray.shutdown()
    return startup, fps, foreign, time.perf_counter() - start


def main(argv: list[str] | None = None) -> int:
    parser = base_parser(__doc__)
    parser.add_argument("--episodes", type=int, default=8, help="episodes per variant, scaling part")
    parser.add_argument("--ray-episodes", type=int, default=2, help="episodes per variant, Ray part")
    parser.add_argument("--variants", default="easy-clean,hard-video")
    parser.add_argument("--action-repeat", type=int, default=2)
    parser.add_argument("--rounds", type=int, default=3, help="interleaved rounds; the median is shown")
    parser.add_argument("--settle", type=float, default=3.0, help="seconds a new Ray cluster settles")
    parser.add_argument("--no-ray", action="store_true", help="skip the Ray part")
    args = parser.parse_args(argv)
    if args.quick:
        args.size, args.episodes, args.ray_episodes, args.rounds = 48, 1, 1, 1
        args.action_repeat, args.settle = 10, 0.5
    has_ray = importlib.util.find_spec("ray") is not None and not args.no_ray
    retries = 0 if args.quick else args.retries

    info = machine()
    samples: dict[str, list[float]] = {"bare": [], "w1": [], "w2": [], "local2_small": []}
    foreign: dict[str, list[float]] = {k: [] for k in [*samples, "ray"]}
    ray_samples: dict[str, list[float]] = {"startup_s": [], "fps": [], "shutdown_s": []}

    def sample(key: str, fn) -> int:
        (fps, n), busy = measured(fn, retries)
        samples[key].append(fps)
        foreign[key].append(busy)
        return n

    big, small = _specs(args, args.episodes), _specs(args, args.ray_episodes)
    with tempfile.TemporaryDirectory() as tmp:
        frames = {}
        for r in range(args.rounds):
            print(f"round {r + 1}/{args.rounds}", file=sys.stderr)
            frames["big"] = sample("w1", partial(_run, big, Path(tmp) / "w1", 1))
            sample("w2", partial(_run, big, Path(tmp) / "w2", 2))
            sample("bare", partial(_bare, args, min(frames["big"], 2000)))
            frames["small"] = sample("local2_small", partial(_run, small, Path(tmp) / "local-small", 2))
            if has_ray:
                out = Path(tmp) / "ray-small"
                startup, fps, busy, shutdown = _ray_round(small, out, args.settle, retries)
                ray_samples["startup_s"].append(startup)
                ray_samples["fps"].append(fps)
                ray_samples["shutdown_s"].append(shutdown)
                foreign["ray"].append(busy)

    med = {k: statistics.median(v) for k, v in samples.items()}
    ray_med = {k: statistics.median(v) for k, v in ray_samples.items() if v}
    bare, w1, w2 = med["bare"], med["w1"], med["w2"]
    scaling = w2 / w1
    title = (
        f"{args.task}, {args.size}x{args.size}, profile {args.profile}, action repeat {args.action_repeat}, "
        f"variants {args.variants}, median of {args.rounds} rounds"
    )
    print(f"\n{title}\n{machine_line(info)}")
    rows = [
        ("bare `mujoco.Renderer` loop", bare, f"{min(frames['big'], 2000)}", 1.0),
        ("`exobench generate`, 1 worker", w1, f"{frames['big']}", w1 / bare),
        ("`exobench generate`, 2 workers", w2, f"{frames['big']}", w2 / bare),
        ("`generate`, 2 local workers, small job", med["local2_small"], f"{frames['small']}", None),
    ]
    if ray_med:
        ray_row = "`generate --backend ray`, 2 CPUs, small job"
        rows.append((ray_row, ray_med["fps"], f"{frames['small']}", None))
    table = [title, "", "| loop | frames/s | frames | ratio to bare |", "| --- | ---: | ---: | ---: |"]
    print(f"{'loop':<46} {'frames/s':>9} {'frames':>7} {'ratio':>7}")
    for name, fps, n, ratio in rows:
        shown = f"{ratio:.2f}" if ratio is not None else ""
        print(f"{name.replace('`', ''):<46} {fps:>9.1f} {n:>7} {shown:>7}")
        table.append(f"| {name} | {fps:.1f} | {n} | {shown} |")
    summary = [
        f"2 workers / 1 worker: {scaling:.2f}x (goal >= {SCALING_GOAL} on an idle 2-core machine)"
        + ("" if scaling >= SCALING_GOAL else " - below the goal")
        + "."
    ]
    summary.append(foreign_note(foreign, retries))
    data = {
        "machine": info,
        "frames": frames,
        "samples": samples,
        "median": med,
        "scaling": scaling,
        "foreign_cores": foreign,
    }
    if ray_med:
        ratio = ray_med["fps"] / med["local2_small"]
        summary.append(
            f"Ray / local (2 workers, {frames['small']} frames): {ratio:.2f} (goal >= {RAY_GOAL}: "
            f"Ray costs at most 10%){'' if ratio >= RAY_GOAL else ' - below the goal'}. A local Ray cluster "
            f"took {ray_med['startup_s']:.1f} s to start and {ray_med['shutdown_s']:.1f} s to stop "
            "(paid once per run without --address, outside these frames/s)."
        )
        data.update(ray=ray_samples, ray_median=ray_med, ray_ratio=ratio)
    else:
        summary.append("Ray part skipped: " + ("--no-ray" if args.no_ray else "Ray is not installed."))
    print("\n" + "\n".join(summary))
    write_results("bench_generate", args, data, table, summary)
    return 0


if __name__ == "__main__":
    sys.exit(main())
