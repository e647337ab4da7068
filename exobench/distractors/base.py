"""The distractor plugin interface.

A distractor turns the physics state of the controlled agent into the observed
frame, adding exogenous information, and reports what it added:

* :meth:`Distractor.setup` once per environment (and again when the base seed
  changes), with a :class:`SetupContext`: sizes, profile, split, seed, and
  factories for renderers and for more copies of the task.
* :meth:`Distractor.reset` at the start of every episode, with a generator
  drawn from (seed, episode), never from global state.
* :meth:`Distractor.step` after every agent step: advance the exogenous process.
* :meth:`Distractor.render`: ``(frame, exo_mask)``, the composited uint8 frame
  and a boolean mask of its exogenous pixels. Pixels outside the mask must equal
  the clean render of the same physics state.
* :meth:`Distractor.state`: the exogenous ground truth of the current step.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from exobench.assets.base import AssetRecord
from exobench.envs.tasks import TaskSpec
from exobench.render.profiles import VisualProfile


@dataclass
class SetupContext:
    """What a distractor may know about the environment it serves."""

    task: TaskSpec
    height: int
    width: int
    camera: int
    profile: VisualProfile
    split: str
    seed: int
    action_repeat: int
    model: Any  # the controlled agent's MjModel
    make_renderer: Callable[..., Any]  # (height, width, background=None) -> SceneRenderer
    make_task_env: Callable[[int], Any]  # seed -> a new dm_control Environment of the task
    extra: dict[str, Any] = field(default_factory=dict)


class Distractor:
    """Base class: renders the clean frame; subclasses add exogenous information.

    Subclasses set :attr:`background` to a :class:`~exobench.render.BackgroundSpec`
    when they need the background mask, and override :meth:`compose`.
    """

    kind: ClassVar[str] = ""
    suite: ClassVar[str | None] = None
    summary: ClassVar[str] = ""
    background: Any = None  # BackgroundSpec | None

    def __init__(self) -> None:
        self.ctx: SetupContext | None = None
        self.renderer: Any = None
        self.used_assets: dict[str, AssetRecord] = {}

    # -- lifecycle -------------------------------------------------------
    def setup(self, ctx: SetupContext) -> None:
        """Bind to an environment; make the renderer once."""
        first = self.ctx is None
        if not first and ctx.seed != self.ctx.seed:
            self.used_assets.clear()  # a new base seed: the old fixed asset is no longer shown
        self.ctx = ctx
        if first:
            self.renderer = ctx.make_renderer(ctx.height, ctx.width, background=self.background)

    def reset(self, rng: np.random.Generator) -> None:
        """Start an episode: draw whatever is drawn per episode from ``rng``."""

    def step(self) -> None:
        """Advance the exogenous process by one agent step."""

    def close(self) -> None:
        if self.renderer is not None:
            self.renderer.close()
            self.renderer = None

    # -- frames ----------------------------------------------------------
    def frame_shape(self) -> tuple[int, int]:
        """(height, width) of the frames this distractor produces."""
        assert self.ctx is not None, "setup() first"
        return self.ctx.height, self.ctx.width

    def render(self, physics) -> tuple[np.ndarray, np.ndarray]:
        """The observed frame of ``physics`` and its exogenous mask."""
        return self.compose(self.renderer.render(physics.data, physics.model))

    def compose(self, frame) -> tuple[np.ndarray, np.ndarray]:
        """Add exogenous information to a rendered :class:`~exobench.render.Frame`."""
        return frame.rgb, np.zeros(frame.rgb.shape[:2], dtype=bool)

    # -- ground truth ----------------------------------------------------
    def state(self) -> dict[str, Any]:
        """The exogenous state of the current step (JSON-able values or arrays)."""
        return {}

    def params(self) -> dict[str, Any]:
        """The parameters that define this distractor, for metadata."""
        return {}

    def describe(self) -> dict[str, Any]:
        return {"kind": self.kind, "suite": self.suite, "params": self.params()}

    def use_asset(self, record: AssetRecord) -> AssetRecord:
        """Note an asset as used, so that its source and licence are recorded."""
        self.used_assets[record.id] = record
        return record
