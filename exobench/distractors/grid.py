"""The multi-agent grid: nine copies of the task in a 3x3 mosaic; the actions move one.

The controlled agent sits in a cell drawn per episode; the other eight are
independent copies of the same task, each reset from its own seed and driven by
uniform random actions (or by a given policy of the state vector). Every cell is
rendered by one shared renderer at cell size, from its own physics state.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import cv2
import numpy as np

from exobench.distractors.base import Distractor, SetupContext
from exobench.distractors.registry import register
from exobench.envs.dmc import flatten_observation, reset_with_seed
from exobench.errors import ConfigError

Policy = Callable[[np.ndarray], np.ndarray]


def cell_bounds(size: int, cells: int) -> np.ndarray:
    """Pixel boundaries of ``cells`` near-equal cells along a side of ``size``."""
    return np.rint(np.linspace(0, size, cells + 1)).astype(int)


@register("multi-agent-grid")
class MultiAgentGrid(Distractor):
    """A 3x3 mosaic of independent agents; one of them is controlled.

    Args:
        rows, cols: the mosaic's shape (3x3 in the paper).
        controlled: the controlled cell's index (row-major), or ``random`` per episode.
        policy: how the other agents act: ``random`` (uniform actions) or a
            callable mapping the state vector to an action.
    """

    suite = "hard-exo"
    summary = "a 3x3 mosaic of nine copies of the task; the actions control one"

    def __init__(
        self, rows: int = 3, cols: int = 3, controlled: int | str = "random", policy: str | Policy = "random"
    ):
        super().__init__()
        if rows < 1 or cols < 1 or rows * cols < 2:
            raise ConfigError(f"multi-agent-grid needs at least two cells; got {rows}x{cols}")
        if controlled != "random" and not (isinstance(controlled, int) and 0 <= controlled < rows * cols):
            raise ConfigError(
                f"controlled must be 'random' or a cell index in 0..{rows * cols - 1}; got {controlled!r}"
            )
        if policy != "random" and not callable(policy):
            raise ConfigError("policy must be 'random' or a callable from state to action")
        self.rows, self.cols, self.controlled, self.policy = rows, cols, controlled, policy
        self.others: list[Any] = []
        self.cell = 0
        self._rng: np.random.Generator | None = None

    def params(self) -> dict[str, Any]:
        policy = self.policy if isinstance(self.policy, str) else getattr(self.policy, "__name__", "callable")
        return {"rows": self.rows, "cols": self.cols, "controlled": self.controlled, "policy": policy}

    def setup(self, ctx: SetupContext) -> None:
        first = self.ctx is None
        self.ctx = ctx
        if first:
            self.ys = cell_bounds(ctx.height, self.rows)
            self.xs = cell_bounds(ctx.width, self.cols)
            ch, cw = int(np.diff(self.ys).max()), int(np.diff(self.xs).max())
            if min(int(np.diff(self.ys).min()), int(np.diff(self.xs).min())) < 8:
                raise ConfigError(
                    f"multi-agent-grid cells of a {ctx.height}x{ctx.width} frame are under 8 pixels: "
                    f"use a frame of at least {8 * max(self.rows, self.cols)} pixels"
                )
            self.renderer = ctx.make_renderer(ch, cw, background=None)
            self.others = [ctx.make_task_env(i) for i in range(self.rows * self.cols - 1)]
            spec = self.others[0].action_spec()
            self._low, self._high = spec.minimum.astype(np.float64), spec.maximum.astype(np.float64)

    def reset(self, rng: np.random.Generator) -> None:
        n = self.rows * self.cols
        self.cell = int(rng.integers(n)) if self.controlled == "random" else int(self.controlled)
        self._rng = rng
        self._steps = [reset_with_seed(env, int(rng.integers(2**31 - 1))) for env in self.others]

    def _action(self, index: int) -> np.ndarray:
        assert self._rng is not None
        if self.policy == "random":
            return self._rng.uniform(self._low, self._high)
        state = flatten_observation(self._steps[index].observation)
        return np.clip(np.asarray(self.policy(state), dtype=np.float64), self._low, self._high)

    def step(self) -> None:
        assert self.ctx is not None and self._rng is not None
        for i, env in enumerate(self.others):
            action = self._action(i)
            for _ in range(self.ctx.action_repeat):
                if self._steps[i].last():
                    self._steps[i] = reset_with_seed(env, int(self._rng.integers(2**31 - 1)))
                self._steps[i] = env.step(action)

    def _cell_physics(self, physics) -> list[Any]:
        others = iter(env.physics for env in self.others)
        return [physics if k == self.cell else next(others) for k in range(self.rows * self.cols)]

    def render(self, physics) -> tuple[np.ndarray, np.ndarray]:
        assert self.ctx is not None
        out = np.empty((self.ctx.height, self.ctx.width, 3), dtype=np.uint8)
        mask = np.ones(out.shape[:2], dtype=bool)
        for k, phys in enumerate(self._cell_physics(physics)):
            r, c = divmod(k, self.cols)
            y0, y1, x0, x1 = self.ys[r], self.ys[r + 1], self.xs[c], self.xs[c + 1]
            rgb = self.renderer.render(phys.data, phys.model).rgb
            if rgb.shape[:2] != (y1 - y0, x1 - x0):
                rgb = cv2.resize(rgb, (x1 - x0, y1 - y0), interpolation=cv2.INTER_AREA)
            out[y0:y1, x0:x1] = rgb
            if k == self.cell:
                mask[y0:y1, x0:x1] = False
        return out, mask

    def cell_box(self, k: int | None = None) -> tuple[int, int, int, int]:
        """(y0, y1, x0, x1) of cell ``k`` (default: the controlled one)."""
        r, c = divmod(self.cell if k is None else k, self.cols)
        return int(self.ys[r]), int(self.ys[r + 1]), int(self.xs[c]), int(self.xs[c + 1])

    def state(self) -> dict[str, Any]:
        phys = [env.physics.data for env in self.others]
        return {
            "controlled_cell": self.cell,
            "others_qpos": np.stack([d.qpos for d in phys]).copy(),
            "others_qvel": np.stack([d.qvel for d in phys]).copy(),
            "others_act": np.stack([d.act for d in phys]).copy(),
        }

    def close(self) -> None:
        super().close()
        for env in self.others:
            env.close()
        self.others = []
