"""exobench's ``background-video-episode`` against the Distracting Control Suite's background wrapper.

Both run the same dm_control task at the same size, visual profile and action repeat,
under random actions, and play a new background video each episode from the same
folder: a temporary DAVIS-layout folder (``JPEGImages/480p/<video>/00000.jpg`` and
``ImageSets/2017/{train,val}.txt``) of pan/zoom clips made from exobench's embedded
photos at DAVIS's 854x480. Frames/s include the episodes' resets (a video is drawn
and loaded there). Rounds are interleaved and the median is reported.

- DCS: ``DistractingBackgroundEnv`` (``distracting_control.suite.load`` with only the
  background distraction, dynamic, the domain's own ground-plane alpha), stepped
  ``action_repeat`` times per agent step and rendered once by ``physics.render`` at the
  size: how its pixel wrapper renders. The profile is applied to its model before its
  first render.
- exobench: ``exobench.make(task, {"kind": "background-video-episode", "source": "davis:DIR"})``,
  ground truth included.

DCS comes from PyPI (``pip install distracting-control``, which pulls in ``gym``; it is
not a dependency of exobench). As published (2021) it cannot run with MuJoCo >= 3.0: it
reads ``MjModel.tex_rgb``, which MuJoCo 3.0 renamed ``tex_data``. The benchmark runs it
unmodified first and records that error; then, unless ``--no-shim``, it adds exactly that
alias (``tex_rgb`` -> ``tex_data``) to dm_control's ``MjModel`` wrapper, changing nothing
else, and measures it.

    python benchmarks/bench_peer.py                      # cheetah-run, 84x84, fast, 2 episodes
    python benchmarks/bench_peer.py --profile standard --episodes 1
    python benchmarks/bench_peer.py --quick              # seconds: a smoke run

Writes benchmarks/results/bench_peer.{json,md} (``-standard`` for that profile; ``--results DIR``).

Goal (issue 8): exobench >= 2x the frames/s of DCS.
"""

from __future__ import annotations

import statistics
import sys
import tempfile
import time
from functools import partial
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from _common import base_parser, foreign_note, machine, machine_line, measured, write_results

import exobench
from exobench.render import ensure_backend, get_profile

GOAL = 2.0
DAVIS_HEIGHT, DAVIS_WIDTH = 480, 854


def make_davis(root: Path, videos: int, frames: int, seed: int = 0) -> list[str]:
    """Write ``videos`` pan/zoom clips of ``frames`` JPEGs in DAVIS's layout; return the train videos."""
    from exobench.assets import PanZoomVideos

    source, rng = PanZoomVideos(length=frames), np.random.default_rng(seed)
    names = [f"clip{i:02d}" for i in range(videos)]
    for name in names:
        clip = source.sample(rng, "train", DAVIS_HEIGHT, DAVIS_WIDTH)
        folder = root / "JPEGImages" / "480p" / name
        folder.mkdir(parents=True)
        for k in range(len(clip)):
            cv2.imwrite(str(folder / f"{k:05d}.jpg"), cv2.cvtColor(clip.frame(k), cv2.COLOR_RGB2BGR))
    train, val = names[:-1], names[-1:]  # DAVIS's split files; both suites play the train videos
    (root / "ImageSets" / "2017").mkdir(parents=True)
    (root / "ImageSets" / "2017" / "train.txt").write_text("\n".join(train) + "\n")
    (root / "ImageSets" / "2017" / "val.txt").write_text("\n".join(val) + "\n")
    return train


def exobench_loop(args, root: Path, frames: int) -> tuple[float, float]:
    """Frames/s of exobench's background-video-episode over ``root``, resets included; and a change."""
    spec = {"kind": "background-video-episode", "source": f"davis:{root}"}
    env = exobench.make(
        args.task, spec, size=args.size, profile=args.profile, seed=0, action_repeat=args.action_repeat
    )
    rng = np.random.default_rng(0)
    env.reset(seed=0)  # untimed: the renderer's first frame
    start = time.perf_counter()
    obs, _ = env.reset(seed=1)
    first, change = obs["pixels"], 0.0
    for i in range(frames):
        obs, _, terminated, truncated, _ = env.step(rng.uniform(env.action_space.low, env.action_space.high))
        if i == 20:
            change = float(np.abs(obs["pixels"].astype(int) - first).mean())
        if terminated or truncated:
            env.reset()
    fps = frames / (time.perf_counter() - start)
    env.close()
    return fps, change


def dcs_env(args, root: Path, videos: list[str]):
    """DCS's background-distracted environment over ``root``, with the profile applied."""
    from distracting_control import suite as dcs_suite
    from distracting_control import suite_utils

    domain, name = args.task.split("-", 1)
    dataset = str(root / "JPEGImages" / "480p")
    kwargs = suite_utils.get_background_kwargs(domain, None, True, dataset, videos)
    env = dcs_suite.load(
        domain,
        name,
        distraction_types=("background",),
        background_dataset_path=dataset,
        background_dataset_videos=videos,
        background_kwargs=kwargs,
        task_kwargs={"random": 0},
        from_pixels=False,
        distraction_seed=0,
    )
    get_profile(args.profile).apply(env.physics.model.ptr)  # before the GL context is made
    return env


def dcs_loop(args, root: Path, videos: list[str], frames: int) -> tuple[float, float]:
    """Frames/s of DCS's background wrapper, resets included; and how much the background changes."""
    env = dcs_env(args, root, videos)
    spec = env.action_spec()
    rng = np.random.default_rng(0)
    env.reset()  # untimed: the GL context and the first frame
    env.physics.render(args.size, args.size, camera_id=0)
    start = time.perf_counter()
    env.reset()
    first, change = env.physics.render(args.size, args.size, camera_id=0), 0.0
    for i in range(frames):
        action = rng.uniform(spec.minimum, spec.maximum)
        for _ in range(args.action_repeat):
            if env.step(action).last():
                env.reset()
        pixels = env.physics.render(args.size, args.size, camera_id=0)
        if i == 20:
            change = float(np.abs(pixels.astype(int) - first).mean())
    return frames / (time.perf_counter() - start), change


def dcs_status(args, root: Path, videos: list[str], shim: bool) -> dict[str, Any]:
    """Can DCS run here? Unmodified first; then with the MuJoCo 3 rename alias when ``shim``."""
    try:
        import distracting_control  # noqa: F401
    except ImportError as err:
        return {
            "runs": False,
            "reason": f"distracting_control is not installed ({err}): pip install distracting-control "
            "(into this environment only; it is not a dependency of exobench)",
        }
    status: dict[str, Any] = {"version": _dcs_version()}
    try:
        dcs_env(args, root, videos).reset()
        status.update(runs=True, unmodified=True, shim=None)
        return status
    except Exception as err:  # report exactly why, whatever it is
        status["unmodified_error"] = f"{type(err).__name__}: {err}"
    from dm_control.mujoco.wrapper import core

    if not shim or hasattr(core.MjModel, "tex_rgb") or not hasattr(core.MjModel, "tex_data"):
        status.update(runs=False, reason=status["unmodified_error"])
        return status
    core.MjModel.tex_rgb = property(lambda self: self.tex_data)  # MuJoCo 3.0 renamed tex_rgb tex_data
    try:
        dcs_env(args, root, videos).reset()
    except Exception as err:
        status.update(runs=False, reason=f"even with the tex_rgb alias: {type(err).__name__}: {err}")
        return status
    status.update(runs=True, unmodified=False, shim="dm_control MjModel.tex_rgb = MjModel.tex_data")
    return status


def _dcs_version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("distracting-control")
    except PackageNotFoundError:
        return "unknown"


def main(argv: list[str] | None = None) -> int:
    parser = base_parser(__doc__)
    parser.add_argument("--episodes", type=int, default=2, help="episodes per measurement")
    parser.add_argument("--frames", type=int, default=0, help="frames per measurement [default: episodes']")
    parser.add_argument("--action-repeat", type=int, default=2)
    parser.add_argument("--videos", type=int, default=5, help="clips in the DAVIS-layout folder")
    parser.add_argument("--clip-frames", type=int, default=60, help="frames per clip (DAVIS's are 50-100)")
    parser.add_argument("--rounds", type=int, default=3, help="interleaved rounds; the median is shown")
    parser.add_argument("--no-shim", action="store_true", help="run DCS only as published")
    args = parser.parse_args(argv)
    if args.quick:
        args.size, args.frames, args.rounds, args.videos, args.clip_frames = 48, 30, 1, 3, 8
    ensure_backend()  # before dm_control is imported, so both render through the same GL backend
    info = machine()
    # dm_control's episodes are 1000 control steps
    frames = args.frames or args.episodes * (1000 // args.action_repeat)
    samples: dict[str, list[float]] = {"exobench": [], "dcs": []}
    foreign: dict[str, list[float]] = {"exobench": [], "dcs": []}
    change: dict[str, float] = {}
    retries = 0 if args.quick else args.retries
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "DAVIS"
        videos = make_davis(root, args.videos, args.clip_frames)
        dcs = dcs_status(args, root, videos, shim=not args.no_shim)
        for r in range(args.rounds):
            print(f"round {r + 1}/{args.rounds}", file=sys.stderr)
            loops = {"exobench": partial(exobench_loop, args, root, frames)}
            if dcs["runs"]:
                loops["dcs"] = partial(dcs_loop, args, root, videos, frames)
            for key, loop in loops.items():
                (fps, change[key]), busy = measured(loop, retries)
                samples[key].append(fps)
                foreign[key].append(busy)

    ours = statistics.median(samples["exobench"])
    title = (
        f"{args.task}, {args.size}x{args.size}, profile {args.profile}, action repeat {args.action_repeat}, "
        f"{frames} frames (resets included), {len(videos)} train clips in DAVIS layout "
        f"of {args.clip_frames} frames at {DAVIS_WIDTH}x{DAVIS_HEIGHT}, median of {args.rounds} rounds"
    )
    print(f"\n{title}\n{machine_line(info)}")
    table = [title, "", "| loop | frames/s | ratio to DCS |", "| --- | ---: | ---: |"]
    data: dict[str, Any] = {"machine": info, "frames": frames, "samples": samples, "dcs": dcs}
    data["foreign_cores"] = foreign
    data["background_change_at_step_20"] = change
    if dcs["runs"]:
        theirs = statistics.median(samples["dcs"])
        ratio = ours / theirs
        label = "DCS `DistractingBackgroundEnv`" + ("" if dcs["unmodified"] else " (tex_rgb alias)")
        rows = [(label, theirs, 1.0), ("exobench `background-video-episode`", ours, ratio)]
        summary = [
            f"exobench / DCS: {ratio:.2f}x (goal >= {GOAL}){'' if ratio >= GOAL else ' - below the goal'}."
        ]
        if not dcs["unmodified"]:
            summary.append(
                f"DCS {dcs['version']} as published fails here ({dcs['unmodified_error']}): MuJoCo 3.0 "
                "renamed MjModel.tex_rgb to tex_data. It was measured with that one alias added to "
                "dm_control's MjModel wrapper and nothing else changed."
            )
        data.update(dcs_fps=theirs, exobench_fps=ours, ratio=ratio)
    else:
        rows = [("exobench `background-video-episode`", ours, None)]
        summary = [f"DCS could not run here: {dcs['reason']}"]
        data.update(exobench_fps=ours, ratio=None)
    print(f"{'loop':<44} {'frames/s':>9} {'ratio':>7}")
    for name, fps, r in rows:
        shown = f"{r:.2f}" if r is not None else ""
        print(f"{name.replace('`', ''):<44} {fps:>9.1f} {shown:>7}")
        table.append(f"| {name} | {fps:.1f} | {shown} |")
    summary.append(foreign_note(foreign, retries))
    print("\n" + "\n".join(summary))
    tag = "" if args.profile == "fast" else args.profile
    write_results("bench_peer", args, data, table, summary, tag=tag)
    return 0


if __name__ == "__main__":
    sys.exit(main())
