"""What the benchmarks share: the bare render loop, the machine's description, the results files."""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import resource
import shlex
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from exobench.render import ensure_backend, get_profile

try:  # dm_control's model-compiler notes would clutter the tables
    from absl import logging as absl_logging

    absl_logging.set_verbosity(absl_logging.ERROR)
except ImportError:
    pass

RESULTS = Path(__file__).resolve().parent / "results"
T = TypeVar("T")
# A sample during which other processes used more than this many cores on average is taken again.
FOREIGN_LIMIT = 0.15
_CLOCK = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100


def _busy_seconds() -> float:
    """CPU seconds all cores have been busy since boot (Linux ``/proc/stat``)."""
    values = [int(v) for v in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:9]]
    return (sum(values) - values[3] - values[4]) / _CLOCK


def _descendants_cpu() -> dict[int, float]:
    """CPU seconds of every live descendant process of this one (Ray's workers, a pool's)."""
    parent, cpu = {}, {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        pid = int(entry.name)
        parent[pid], cpu[pid] = int(fields[1]), (int(fields[11]) + int(fields[12])) / _CLOCK
    mine, frontier = set(), {os.getpid()}
    while frontier:
        frontier = {pid for pid, ppid in parent.items() if ppid in frontier} - mine
        mine |= frontier
    return {pid: cpu[pid] for pid in mine}


def _own_seconds() -> float:
    me, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + children.ru_utime + children.ru_stime


def _foreign_cores(fn: Callable[[], T]) -> tuple[T, float]:
    """``fn()`` and the cores that processes other than this one and its descendants used meanwhile.

    That is what the whole machine was busy for, less what this process, its reaped
    children (a pool's workers) and its live descendants (a Ray cluster) used.
    """
    busy, own, tree, start = _busy_seconds(), _own_seconds(), _descendants_cpu(), time.perf_counter()
    value = fn()
    seconds = time.perf_counter() - start
    after = _descendants_cpu()
    ours = _own_seconds() - own + sum(c - tree.get(pid, 0.0) for pid, c in after.items())
    return value, max(0.0, _busy_seconds() - busy - ours) / max(seconds, 1e-9)


def measured(fn: Callable[[], T], retries: int = 3, wait: float = 30.0) -> tuple[T, float]:
    """``fn()`` and the cores other processes used meanwhile; taken again (up to ``retries``) when busy.

    Before each retry it waits (up to ``wait`` seconds) for the other processes to quieten.
    """
    if not Path("/proc/stat").is_file():
        return fn(), float("nan")
    for attempt in range(retries + 1):
        value, foreign = _foreign_cores(fn)
        if foreign <= FOREIGN_LIMIT or attempt == retries:
            return value, foreign
        print(f"  other processes used {foreign:.2f} cores meanwhile: measuring again", file=sys.stderr)
        deadline = time.perf_counter() + wait
        while time.perf_counter() < deadline and _foreign_cores(lambda: time.sleep(2.0))[1] > FOREIGN_LIMIT:
            pass
    raise AssertionError("unreachable")


def foreign_note(foreign: dict[str, list[float]], retries: int = 3) -> str:
    """One line on how busy the rest of the machine was during the samples."""
    values = [v for vs in foreign.values() for v in vs if v == v]
    if not values:
        return "Other processes' load during the samples: not measured (no /proc)."
    worst, mean = max(values), sum(values) / len(values)
    return (
        f"Other processes used at most {worst:.2f} cores during any sample (mean {mean:.2f})"
        + ("; " if retries else ".")
        + (f"samples above {FOREIGN_LIMIT} were taken again, up to {retries} times." if retries else "")
    )


def bare_loop(task: str, size: int, profile: str, frames: int, action_repeat: int = 2) -> float:
    """Frames/s of dm_control stepping + a persistent mujoco.Renderer."""
    ensure_backend()
    import mujoco
    from dm_control import suite

    domain, name = task.split("-", 1)
    env = suite.load(domain, name, task_kwargs={"random": 0})
    model = env.physics.model.ptr.__copy__()
    get_profile(profile).apply(model)
    renderer = mujoco.Renderer(model, size, size)
    rng = np.random.default_rng(0)
    spec = env.action_spec()
    env.reset()
    start = time.perf_counter()
    for _ in range(frames):
        action = rng.uniform(spec.minimum, spec.maximum)
        for _ in range(action_repeat):
            if env.step(action).last():
                env.reset()
        renderer.update_scene(env.physics.data.ptr, camera=0)
        renderer.render()
    fps = frames / (time.perf_counter() - start)
    renderer.close()
    return fps


def base_parser(doc: str | None) -> argparse.ArgumentParser:
    """The options every benchmark takes: task, size, profile, --quick and --results."""
    parser = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--task", default="cheetah-run")
    parser.add_argument("--size", type=int, default=84)
    parser.add_argument("--profile", default="fast", choices=["fast", "standard"])
    parser.add_argument(
        "--quick", action="store_true", help="a few seconds' smoke run (its numbers mean little)"
    )
    parser.add_argument(
        "--retries",
        type=int,
        default=3,
        help=f"times a sample during which other processes used > {FOREIGN_LIMIT} cores is taken again",
    )
    parser.add_argument(
        "--results",
        type=Path,
        default=RESULTS,
        help="folder for NAME.json and NAME.md (NAME-quick.* with --quick) [default: benchmarks/results]",
    )
    return parser


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def machine() -> dict[str, Any]:
    """CPU model, cores, load, GL backend and renderer, and the versions of what renders."""
    import exobench
    from exobench.envs.env import versions
    from exobench.render.backend import backend_info

    env = exobench.make("cartpole-swingup", "none", size=16)
    env.reset(seed=0)  # a current GL context, so that the renderer string can be read
    gl = backend_info()
    env.close()
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    return {
        "cpu": _cpu_model(),
        "cores": os.cpu_count(),
        "load_average_1_5_15": [round(x, 2) for x in load],
        "python": platform.python_version(),
        "platform": platform.platform(),
        "gl": gl,
        "versions": versions(),
    }


def machine_line(info: dict[str, Any]) -> str:
    gl = info["gl"]
    return (
        f"{info['cpu']}, {info['cores']} cores, load {'/'.join(map(str, info['load_average_1_5_15']))}; "
        f"{gl.get('mujoco_gl')} / {gl.get('gl_renderer', '?')}"
    )


def write_results(
    name: str,
    args: argparse.Namespace,
    data: dict[str, Any],
    table: list[str],
    summary: list[str],
    tag: str = "",
) -> Path:
    """Write ``NAME[-TAG].json`` and ``.md`` (``-quick`` added for --quick) under ``args.results``."""
    folder = Path(args.results)
    folder.mkdir(parents=True, exist_ok=True)
    stem = "-".join(part for part in (name, tag, "quick" if args.quick else "") if part)
    info = data.setdefault("machine", machine())
    info["load_average_1_5_15_end"] = [round(x, 2) for x in os.getloadavg()]
    command = "python " + " ".join(shlex.quote(a) for a in [f"benchmarks/{name}.py", *sys.argv[1:]])
    record = {
        "benchmark": name,
        "command": command,
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "args": {k: str(v) if isinstance(v, Path) else v for k, v in vars(args).items()},
        **data,
    }
    path = folder / f"{stem}.json"
    path.write_text(json.dumps(record, indent=2, default=str) + "\n")
    md = [
        f"# {stem}",
        "",
        f"`{command}`, {record['date']}",
        "",
        f"Machine: {machine_line(info)}. "
        f"Load average at the end: {'/'.join(map(str, info['load_average_1_5_15_end']))}.",
        "",
        *table,
        "",
        *summary,
        "",
    ]
    (folder / f"{stem}.md").write_text("\n".join(md))
    print(f"\nwrote {path} and {path.with_suffix('.md')}")
    return path
