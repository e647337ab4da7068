"""``exobench render`` and ``exobench demo``: distracted episodes to MP4 and PNG."""

from __future__ import annotations

import json
import time
from pathlib import Path

import click
import numpy as np
from tqdm.auto import tqdm

from exobench.cli.options import env_options
from exobench.envs.suites import VARIANTS


def rollout(env, steps: int, seed: int, desc: str = "", progress: bool = True):
    """Frames, exo masks and rewards of one episode under uniform random actions (seeded)."""
    rng = np.random.default_rng(seed)
    obs, info = env.reset(seed=seed)
    frames, masks, reward = [obs["pixels"][..., :3]], [info.get("exo_mask")], 0.0
    low, high = env.action_space.low, env.action_space.high
    for _ in tqdm(range(steps), desc=desc, leave=False, disable=not progress, unit="frame"):
        obs, r, terminated, truncated, info = env.step(rng.uniform(low, high))
        frames.append(obs["pixels"][..., :3])
        masks.append(info.get("exo_mask"))
        reward += r
        if terminated or truncated:
            break
    return frames, masks, reward


EXO_COLOUR = np.array([255, 0, 255], dtype=np.uint8)


def _mask_image(frame: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """The frame with its exogenous pixels painted magenta."""
    out = frame.copy()
    out[mask] = EXO_COLOUR
    return out


@click.command("render")
@click.option(
    "--distractor",
    "-d",
    default="background-video-episode",
    show_default=True,
    help="Distractor kind (exobench distractors), or a suite variant such as hard-video.",
)
@click.option("--steps", default=100, show_default=True, type=int, help="Agent steps to render.")
@click.option(
    "--out",
    default="demo/episode.mp4",
    show_default=True,
    type=click.Path(dir_okay=False),
    help="MP4 to write; a PNG contact sheet and a JSON of provenance go beside it.",
)
@env_options
def render_cmd(distractor, steps, out, task, size, profile, seed, split, action_repeat) -> None:
    """Render one distracted episode under random actions to MP4 + PNG + JSON."""
    from exobench.envs import make
    from exobench.render.media import contact_sheet, save_png, write_mp4

    kind = _kind(distractor)
    env = make(
        task,
        kind,
        size=size,
        profile=profile,
        seed=seed,
        split=split,
        action_repeat=action_repeat,
        exo_mask=True,
    )
    start = time.perf_counter()
    frames, masks, reward = rollout(env, steps, seed, desc=env.distractor.kind)
    elapsed = time.perf_counter() - start
    out = Path(out)
    write_mp4(out, frames)
    picks = np.linspace(0, len(frames) - 1, 6).round().astype(int)
    sheet = contact_sheet(
        [[frames[i] for i in picks], [_mask_image(frames[i], masks[i]) for i in picks]],
        [env.distractor.kind, "exogenous (magenta)"],
    )
    save_png(out.with_suffix(".png"), sheet)
    meta = {
        **env.provenance(),
        "steps": len(frames) - 1,
        "return": reward,
        "frames_per_second": len(frames) / elapsed,
    }
    out.with_suffix(".json").write_text(json.dumps(meta, indent=2, default=str))
    env.close()
    click.echo(
        f"wrote {out} ({len(frames)} frames, {len(frames) / elapsed:.0f} frames/s), "
        f"{out.with_suffix('.png')}, {out.with_suffix('.json')}"
    )


def _kind(name: str) -> str | dict:
    """A distractor kind from a kind name or a suite variant id (hard-video)."""
    for v in VARIANTS:
        if name == v.id:
            return v.spec
    return name


@click.command("demo")
@click.option("--steps", default=60, show_default=True, type=int, help="Agent steps per kind.")
@click.option(
    "--out",
    default="demo",
    show_default=True,
    type=click.Path(file_okay=False),
    help="Folder for kinds.png, kinds.mp4 and provenance.json.",
)
@click.option("--scale", default=2, show_default=True, type=int, help="Upscaling of the contact sheet.")
@env_options
def demo_cmd(steps, out, scale, task, size, profile, seed, split, action_repeat) -> None:
    """Render every suite variant of one task: a contact sheet, a side-by-side clip, provenance."""
    from exobench.envs import make
    from exobench.render.media import contact_sheet, save_png, tile, write_mp4

    out = Path(out)
    rows, labels, clips, provenance = [], [], [], {}
    for v in tqdm(VARIANTS, desc="suite variants", unit="variant"):
        env = make(
            task,
            v.spec,
            size=size,
            profile=profile,
            seed=seed,
            split=split,
            action_repeat=action_repeat,
            exo_mask=True,
        )
        start = time.perf_counter()
        frames, masks, _ = rollout(env, steps, seed, progress=False)
        fps = len(frames) / (time.perf_counter() - start)
        picks = np.linspace(0, len(frames) - 1, 5).round().astype(int)
        rows.append([frames[i] for i in picks] + [_mask_image(frames[picks[-1]], masks[picks[-1]])])
        labels.append(f"{v.id}\n{v.distractor}")
        clips.append(frames)
        provenance[v.id] = {**env.provenance(), "frames_per_second": round(fps, 1)}
        env.close()
    save_png(out / "kinds.png", contact_sheet(rows, labels, scale=scale))
    length = min(len(c) for c in clips)
    write_mp4(out / "kinds.mp4", [tile([c[t] for c in clips], cols=4) for t in range(length)], scale=2)
    (out / "provenance.json").write_text(json.dumps(provenance, indent=2, default=str))
    click.echo(f"wrote {out / 'kinds.png'}, {out / 'kinds.mp4'} and {out / 'provenance.json'}")
    for vid, meta in provenance.items():
        click.echo(f"  {vid:<15} {meta['distractor']['kind']:<38} {meta['frames_per_second']:>7.1f} frames/s")
