"""The training sampler against the pre-training step rate, and peak memory on a dataset larger than a budget.

Part 1 (one run, same dataset): frame-stacked ``(x_t, a_t, x_{t+k}, k)`` batches/s from the
memory-mapped sampler against ACRO pre-training steps/s at the same batch size, for the
``quick`` encoder and the paper's. Part 2: peak memory of a pre-training run on a small
gridworld dataset and on one whose frames exceed ``--budget-mb``, each in its own process;
anonymous memory (heap, tensors) must stay flat while the frames stay on disk (the page
cache holds what it can, reclaimable).

    python benchmarks/bench_loader.py                 # 84x84 cheetah-run, budget 1024 MB
    python benchmarks/bench_loader.py --quick

Goals (issues 5 and 8): sampler >= 5x the pre-training rate; peak anonymous memory flat in
dataset size (large / small <= 1.25).
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _common import base_parser, write_results

ROOT = Path(__file__).resolve().parents[1]


def rate(fn, seconds: float, minimum: int = 3) -> float:
    """Calls of ``fn`` per second, over at least ``seconds`` and ``minimum`` calls (after one warm-up)."""
    fn()
    n, start = 0, time.perf_counter()
    while n < minimum or time.perf_counter() - start < seconds:
        fn()
        n += 1
    return n / (time.perf_counter() - start)


def loader_vs_training(args, folder: Path) -> list[dict]:
    import torch

    from exobench.benchmarks import load_benchmarks
    from exobench.datasets import load
    from exobench.datasets.generate import generate
    from exobench.datasets.plan import plan
    from exobench.harness import get_protocol, make_learner
    from exobench.harness.runner import learner_spec
    from exobench.harness.training import to_torch

    overrides = {"episodes": args.episodes, "size": args.size, "profile": args.profile}
    if args.quick:
        overrides["action_repeat"] = 25
    specs = plan(
        load_benchmarks(ROOT / "benchmarks.yaml"),
        "hard-exo",
        tasks=[args.task],
        variants=["hard-video"],
        qualities=["random"],
        overrides=overrides,
    )
    generate(specs, folder, workers=1, progress=False, command="bench_loader")
    ds = load(folder / specs[0].id)
    ds.pixels()  # the memory map is built once per dataset, not per batch
    rows = []
    for protocol in ("quick", "paper"):
        p = get_protocol(protocol)
        batch = args.batch
        sampler = ds.sampler(batch, p.frame_stack, p.max_k, 0)
        batches = rate(lambda s=sampler: to_torch(s.sample(), "cpu"), args.seconds)
        torch.manual_seed(0)
        learner = make_learner("acro", learner_spec(ds, p))
        opt = learner.make_optimizer()
        fixed = to_torch(sampler.sample(), "cpu")

        def step(learner=learner, opt=opt, fixed=fixed):
            loss, _ = learner.loss(fixed)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()

        steps = rate(step, args.seconds)
        rows.append(
            {
                "encoder": protocol,
                "batch": batch,
                "frames": ds.num_observations,
                "sampler_batches_per_s": batches,
                "pretrain_steps_per_s": steps,
                "ratio": batches / steps,
                "threads": torch.get_num_threads(),
            }
        )
        print(
            f"{protocol:6s} batch {batch}: sampler {batches:8.1f} batches/s, ACRO {steps:6.2f} steps/s, "
            f"ratio {batches / steps:6.1f}"
        )
    return rows


CHILD = r"""
import json, sys, threading, time
from pathlib import Path
from exobench.datasets import load
from exobench.harness import get_protocol, make_learner
from exobench.harness.runner import learner_spec
from exobench.harness.training import pretrain

def status():
    out = {}
    for line in Path("/proc/self/status").read_text().splitlines():
        key, _, value = line.partition(":")
        if key in ("RssAnon", "RssFile", "VmHWM"):
            out[key] = int(value.split()[0]) / 1024
    return out

peak = {"RssAnon": 0.0}
done = False
def poll():
    while not done:
        peak["RssAnon"] = max(peak["RssAnon"], status()["RssAnon"])
        time.sleep(0.02)
threading.Thread(target=poll, daemon=True).start()
ds = load(sys.argv[1])
p = get_protocol("gridworld")
ds.pixels()
learner = make_learner("acro", learner_spec(ds, p))
start = time.perf_counter()
pretrain(learner, ds, int(sys.argv[2]), p.batch_size, 0, frame_stack=p.frame_stack, progress=False)
done = True
end = status()
print(json.dumps({"peak_rss_anon_mb": max(peak["RssAnon"], end["RssAnon"]), "rss_file_mb_end": end["RssFile"],
                  "vm_hwm_mb": end["VmHWM"], "seconds": time.perf_counter() - start}))
"""


def memory_flatness(args, folder: Path) -> list[dict]:
    from exobench.gridworld import generate_gridworld

    frame_bytes = 32 * 64 * 3  # an 8x8 gridworld frame at 4 px per cell
    large = int(args.budget_mb * 1024 * 1024 / frame_bytes * 1.2)  # frames 20% over the budget
    rows = []
    for label, samples in (("small", max(2000, large // 20)), ("large", large)):
        path = generate_gridworld("push", 8, samples=samples, out=folder / label, command="bench_loader")
        out = subprocess.run(
            [sys.executable, "-c", CHILD, str(path), str(args.steps)],
            capture_output=True,
            text=True,
            check=True,
        )
        record = json.loads(out.stdout.strip().splitlines()[-1])
        record.update(label=label, samples=samples, frames_mb=samples * frame_bytes / 2**20)
        rows.append(record)
        print(
            f"{label:5s} {samples:8d} samples, frames {record['frames_mb']:7.0f} MB: peak anonymous "
            f"{record['peak_rss_anon_mb']:6.0f} MB, file-backed at the end "
            f"{record['rss_file_mb_end']:6.0f} MB"
        )
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = base_parser(__doc__)
    parser.add_argument("--episodes", type=int, default=4)
    parser.add_argument("--batch", type=int, default=64)
    parser.add_argument("--seconds", type=float, default=8.0, help="time per rate measurement")
    parser.add_argument("--budget-mb", type=float, default=1024.0)
    parser.add_argument("--steps", type=int, default=200, help="pre-training steps in the memory runs")
    args = parser.parse_args(argv)
    if args.quick:
        args.episodes, args.size, args.seconds, args.budget_mb, args.steps = 1, 24, 0.5, 16.0, 5
    with tempfile.TemporaryDirectory() as tmp:
        speed = loader_vs_training(args, Path(tmp) / "dmc")
        memory = memory_flatness(args, Path(tmp) / "grid")
    growth = memory[1]["peak_rss_anon_mb"] / memory[0]["peak_rss_anon_mb"]
    table = [
        "| encoder | batch | sampler batches/s | ACRO steps/s | ratio (goal >= 5) |",
        "| --- | ---: | ---: | ---: | ---: |",
        *[
            f"| {r['encoder']} | {r['batch']} | {r['sampler_batches_per_s']:.1f} | "
            f"{r['pretrain_steps_per_s']:.2f} | {r['ratio']:.1f} |"
            for r in speed
        ],
        "",
        "| dataset | samples | frames (MB) | peak anonymous memory (MB) | file-backed at the end (MB) |",
        "| --- | ---: | ---: | ---: | ---: |",
        *[
            f"| {r['label']} | {r['samples']} | {r['frames_mb']:.0f} | {r['peak_rss_anon_mb']:.0f} | "
            f"{r['rss_file_mb_end']:.0f} |"
            for r in memory
        ],
    ]
    ratios = ", ".join(f"{r['encoder']} {r['ratio']:.1f}x" for r in speed)
    summary = [
        f"Sampler / pre-training: {ratios} (goal >= 5x).",
        f"Peak anonymous memory, large / small dataset: {growth:.2f} (goal <= 1.25) with frames "
        f"{memory[1]['frames_mb']:.0f} MB against a {args.budget_mb:.0f} MB budget.",
    ]
    print("\n".join(["", *table, "", *summary]))
    write_results(
        "bench_loader", args, {"loader": speed, "memory": memory, "anon_growth": growth}, table, summary
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
