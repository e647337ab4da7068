"""What the benchmarks share: the bare render loop every ratio is measured against."""

from __future__ import annotations

import argparse
import time

import numpy as np

from exobench.render import ensure_backend, get_profile

try:  # dm_control's model-compiler notes would clutter the tables
    from absl import logging as absl_logging

    absl_logging.set_verbosity(absl_logging.ERROR)
except ImportError:
    pass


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
    """The options every benchmark takes: task, size, profile."""
    parser = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--task", default="cheetah-run")
    parser.add_argument("--size", type=int, default=84)
    parser.add_argument("--profile", default="fast", choices=["fast", "standard"])
    return parser
