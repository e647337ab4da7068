"""Frames/s of ``exobench generate`` against the bare render loop, and 1 against 2 workers.

Measured side by side in one run, on the same task, size and profile. ``generate``
does everything a dataset needs: physics restore, distractor, ground truth, gzip
HDF5 shards, metadata; the trajectories are collected before the clock starts.

    python benchmarks/bench_generate.py                  # cheetah-run, 84x84, fast, 8 episodes
    python benchmarks/bench_generate.py --episodes 4 --variants easy-clean,hard-video

Goals (issue 4 and 8): generate >= 0.8 of the bare loop per worker; 2 workers >= 1.8x one.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

from _common import bare_loop, base_parser

from exobench.benchmarks import load_benchmarks
from exobench.collectors.behaviour import behaviour_episodes
from exobench.datasets.generate import generate
from exobench.datasets.plan import plan

ROOT = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> int:
    parser = base_parser(__doc__)
    parser.add_argument("--episodes", type=int, default=8)
    parser.add_argument("--variants", default="easy-clean,hard-video")
    args = parser.parse_args(argv)

    benchmarks = load_benchmarks(ROOT / "benchmarks.yaml")
    overrides = {
        "episodes": args.episodes,
        "size": args.size,
        "profile": args.profile,
        "episodes_per_shard": 1,
    }
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        specs = []
        for variant in args.variants.split(","):
            name = next(
                n for n, c in benchmarks.suites.items() if variant in c.variants and args.task in c.tasks
            )
            specs += plan(
                benchmarks,
                name,
                tasks=[args.task],
                variants=[variant],
                qualities=["random"],
                overrides=overrides,
            )
        for spec in specs:  # collect the behaviour before any clock starts, for both runs
            for run in ("w1", "w2"):
                cache = Path(tmp) / run / "_trajectories"
                behaviour_episodes(spec.task, "random", spec.episodes, spec.seed, cache, progress=False)
        frames = sum(spec.episodes * 501 for spec in specs)
        results["bare"] = bare_loop(args.task, args.size, args.profile, min(frames, 2000))
        for workers in (1, 2):
            report = generate(
                specs, Path(tmp) / f"w{workers}", workers=workers, progress=False, command="bench"
            )
            results[workers] = report.frames_per_second
    print(
        f"\n{args.task}, {args.size}x{args.size}, profile {args.profile}, variants {args.variants}, "
        f"{args.episodes} episodes each ({frames} frames)"
    )
    print(f"{'loop':<32} {'frames/s':>9} {'ratio':>7}")
    print(f"{'bare mujoco.Renderer loop':<32} {results['bare']:>9.1f} {1.0:>7.2f}")
    print(f"{'exobench generate, 1 worker':<32} {results[1]:>9.1f} {results[1] / results['bare']:>7.2f}")
    print(f"{'exobench generate, 2 workers':<32} {results[2]:>9.1f} {results[2] / results['bare']:>7.2f}")
    print(f"\n2 workers / 1 worker: {results[2] / results[1]:.2f}x (goal >= 1.8 on an idle 2-core machine)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
