"""Shared helpers: small real environments and clean renders of a physics state."""

from __future__ import annotations

import numpy as np
import pytest

import exobench

SIZE = 48
KINDS = [
    "none",
    "background-image-fixed",
    "corner-image",
    "side-image",
    "background-video-fixed",
    "background-image-episode",
    "background-video-episode",
    "multi-agent-grid",
]

# The paper's methods (ACRO, its ablations and baselines) and the two references, as registered.
PAPER_METHODS = (
    "acro",
    "inverse-1step",
    "bc",
    "acro-kemb",
    "acro-seq",
    "drq",
    "curl",
    "driml",
    "homer",
    "ac-state",
    "autoencoder",
    "random",
    "state",
)


def run_episode(env, steps: int, seed: int = 0, episode: int | None = None):
    """Frames, infos and actions of ``steps`` seeded random steps."""
    options = {"episode": episode} if episode is not None else None
    obs, info = env.reset(seed=seed, options=options) if options else env.reset(seed=seed)
    rng = np.random.default_rng(1234)
    frames, infos = [obs["pixels"].copy()], [info]
    for _ in range(steps):
        obs, _, _, _, info = env.step(rng.uniform(env.action_space.low, env.action_space.high))
        frames.append(obs["pixels"].copy())
        infos.append(info)
    return frames, infos


class CleanRenderer:
    """Renders any physics state of a task without distractors, for comparisons."""

    def __init__(self, task: str, size: int, profile: str = "fast"):
        self.env = exobench.make(task, "none", size=size, profile=profile)
        self.env.reset(seed=0)

    def __call__(self, physics: dict) -> np.ndarray:
        phys = self.env.physics
        with phys.reset_context():
            phys.data.qpos[:] = physics["qpos"]
            phys.data.qvel[:] = physics["qvel"]
            phys.data.act[:] = physics["act"]
        frame, _ = self.env.distractor.render(phys)
        return frame

    def close(self) -> None:
        self.env.close()


@pytest.fixture(scope="session")
def clean_cheetah():
    renderer = CleanRenderer("cheetah-run", SIZE)
    yield renderer
    renderer.close()


def tiny_dataset(folder, variant: str, quality: str, **overrides):
    """Generate one small smoke-suite dataset (24x24, 40-step episodes) into ``folder``; return its path."""
    from pathlib import Path

    from exobench.benchmarks import load_benchmarks
    from exobench.datasets.generate import generate
    from exobench.datasets.plan import plan

    root = Path(__file__).resolve().parents[1]
    settings = {"episodes": 2, "size": 24, "action_repeat": 25, **overrides}
    specs = plan(
        load_benchmarks(root / "benchmarks.yaml"),
        "smoke",
        variants=[variant],
        qualities=[quality],
        overrides=settings,
    )
    generate(specs, folder, workers=1, progress=False, command="test")
    return Path(folder) / specs[0].id
