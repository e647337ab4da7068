"""Distribution-shift distractors: camera and colour perturbations (V-D4RL's distracting datasets).

They change how the scene is drawn instead of compositing into the frame, so they
are composed with a frame-producing kind: ``background-image-fixed+camera+colour``.
Each has a scale, or a difficulty preset (easy 0.1, medium 0.2, hard 0.3, the
Distracting Control Suite's), a ``mode`` (``fixed``: one setting for the whole
dataset drawn from the seed, as V-D4RL; ``episode``: a new setting each episode)
and ``dynamic`` (the setting also drifts within an episode by a bounded random walk).

**The endogenous guarantee does not hold here, on purpose**: a moved camera moves
the agent in the frame and recoloured materials change its pixels. Their ground
truth (the pose offsets and colour offsets actually applied, each step) is in
``info["exo"]``, the physics state stays exact, and ``describe()`` says
``endogenous_pixels_exact: False``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from exobench.distractors.base import Distractor, SetupContext
from exobench.distractors.registry import register
from exobench.envs.seeding import dataset_rng
from exobench.errors import ConfigError

DIFFICULTIES = {"easy": 0.1, "medium": 0.2, "hard": 0.3}
MODES = ("fixed", "episode")


def _scale(scale: float | None, difficulty: str | None) -> float:
    if difficulty is not None:
        if difficulty not in DIFFICULTIES:
            raise ConfigError(f"unknown difficulty {difficulty!r}: choose from {', '.join(DIFFICULTIES)}")
        return DIFFICULTIES[difficulty]
    if scale is None:
        return DIFFICULTIES["easy"]
    if not 0 <= float(scale) <= 1:
        raise ConfigError(f"shift scale must lie in [0, 1]; got {scale}")
    return float(scale)


def _rotate(v: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues' rotation of ``v`` about the unit ``axis``."""
    axis = axis / (np.linalg.norm(axis) + 1e-12)
    return v * np.cos(angle) + np.cross(axis, v) * np.sin(angle) + axis * axis.dot(v) * (1 - np.cos(angle))


class Modifier(Distractor):
    """A distractor that changes the drawing of the scene; composed after a frame-producing kind."""

    def __init__(
        self,
        scale: float | None = None,
        difficulty: str | None = None,
        mode: str = "fixed",
        dynamic: bool = False,
    ):
        super().__init__()
        if mode not in MODES:
            raise ConfigError(f"mode must be one of {', '.join(MODES)}; got {mode!r}")
        self.scale = _scale(scale, difficulty)
        self.difficulty, self.mode, self.dynamic = difficulty, mode, bool(dynamic)
        self._rng: np.random.Generator | None = None

    def params(self) -> dict[str, Any]:
        return {
            "scale": self.scale,
            "difficulty": self.difficulty,
            "mode": self.mode,
            "dynamic": self.dynamic,
        }

    def setup(self, ctx: SetupContext) -> None:
        self.ctx = ctx
        if self.mode == "fixed":
            self.draw(dataset_rng(ctx.seed, f"{self.kind}/fixed-setting"))

    def attach(self, renderer) -> None:
        """Bind to the renderer that draws the frames."""
        raise NotImplementedError

    def reset(self, rng: np.random.Generator) -> None:
        self._rng = rng
        if self.mode == "episode":
            self.draw(rng)
        else:
            self.restart()

    def step(self) -> None:
        if self.dynamic:
            assert self._rng is not None
            self.drift(self._rng)

    def draw(self, rng: np.random.Generator) -> None:
        """Draw a new setting."""

    def restart(self) -> None:
        """Return to the fixed setting at the start of an episode."""

    def drift(self, rng: np.random.Generator) -> None:
        """One step of the dynamic random walk."""


@register("camera")
class CameraShift(Modifier):
    """Moves the camera about the agent: elevation, azimuth, roll and distance.

    Offsets lie within +-pi/2*scale for the three angles, and the distance is
    multiplied by a factor in [1 - 0.5*scale, 1 + 1.5*scale] (zoom in, zoom out).
    The camera stays in the upper quadrant (never below the agent) except for
    reacher, which is seen from above. In dynamic mode each offset has a velocity
    that takes Gaussian steps (std 2% of its range), is capped at 5% of its range
    per step, and reflects at the bounds.
    """

    suite = "easy-exo"
    summary = "camera pose shift (compose: KIND+camera)"
    NAMES = ("elevation", "azimuth", "roll", "zoom")

    def __init__(self, **kwargs: Any):
        super().__init__(**kwargs)
        angle = np.pi / 2 * self.scale
        self.low = np.array([-angle, -angle, -angle, 1 - 0.5 * self.scale])
        self.high = np.array([angle, angle, angle, 1 + 1.5 * self.scale])
        self.fixed = np.array([0.0, 0.0, 0.0, 1.0])
        self.offsets = self.fixed.copy()
        self.velocity = np.zeros(4)
        self.applied = self.offsets.copy()

    def attach(self, renderer) -> None:
        renderer.camera_hooks.append(self._move)
        self._upper = self.ctx is None or self.ctx.task.domain != "reacher"

    def draw(self, rng: np.random.Generator) -> None:
        self.fixed = rng.uniform(self.low, self.high)
        self.offsets = self.fixed.copy()
        self.velocity = np.zeros(4)

    def restart(self) -> None:
        self.offsets = self.fixed.copy()
        self.velocity = np.zeros(4)

    def drift(self, rng: np.random.Generator) -> None:
        span = self.high - self.low
        self.velocity = np.clip(self.velocity + rng.normal(0, 0.02 * span), -0.05 * span, 0.05 * span)
        self.offsets = self.offsets + self.velocity
        over, under = self.offsets > self.high, self.offsets < self.low
        self.offsets = np.where(
            over, 2 * self.high - self.offsets, np.where(under, 2 * self.low - self.offsets, self.offsets)
        )
        self.velocity = np.where(over | under, -self.velocity, self.velocity)
        self.offsets = np.clip(self.offsets, self.low, self.high)

    def _move(self, gl_cameras, data) -> None:
        elevation, azimuth, roll, zoom = self.offsets
        pos = np.array(gl_cameras[0].pos, dtype=np.float64)
        forward = np.array(gl_cameras[0].forward, dtype=np.float64)
        up = np.array(gl_cameras[0].up, dtype=np.float64)
        target = np.array(data.subtree_com[1] if data.subtree_com.shape[0] > 1 else data.subtree_com[0])
        distance = max(float((target - pos) @ forward), 1e-3)
        pivot = pos + forward * distance
        if self._upper:  # keep the camera at or above the pivot, below the zenith
            current = np.arcsin(np.clip(-forward[2], -1, 1))  # angle below the horizon
            elevation = float(np.clip(current + elevation, 0.0, np.pi / 2 - 1e-3) - current)
        right = np.cross(forward, up)
        offset = pos - pivot
        for axis, angle in ((right, -elevation), (np.array([0.0, 0.0, 1.0]), azimuth)):
            offset, forward, up = (_rotate(v, axis, angle) for v in (offset, forward, up))
        up = _rotate(up, forward, roll)
        new_pos = pivot + offset * zoom
        for cam in gl_cameras:
            shift = np.array(cam.pos) - pos  # keeps the stereo pair's offset, zero in mono
            cam.pos[:] = new_pos + shift
            cam.forward[:] = forward
            cam.up[:] = up
        self.applied = np.array([elevation, azimuth, roll, zoom])

    def state(self) -> dict[str, Any]:
        return {"camera_" + name: float(v) for name, v in zip(self.NAMES, self.applied, strict=True)}


@register("colour")
class ColourShift(Modifier):
    """Offsets every material's RGB (and each material-less geom's) uniformly within +-scale.

    In dynamic mode each offset takes a uniform step within +-0.03*scale per agent
    step, clipped to +-scale. Colours are clipped to [0, 1] after the offset.
    """

    suite = "easy-exo"
    summary = "material colour shift (compose: KIND+colour)"

    def __init__(self, **kwargs: Any):
        super().__init__(**kwargs)
        self.fixed: np.ndarray | None = None
        self.offsets: np.ndarray | None = None

    def attach(self, renderer) -> None:
        model = renderer.model
        renderer.model_hooks.append(self._recolour)
        n = model.nmat + int(np.sum(model.geom_matid < 0))
        if self.fixed is None or len(self.fixed) != n:
            self.fixed = np.zeros((n, 3))
            if self.mode == "fixed" and self.ctx is not None:
                self.draw(dataset_rng(self.ctx.seed, f"{self.kind}/fixed-setting"))
        self.offsets = self.fixed.copy()

    def setup(self, ctx: SetupContext) -> None:
        reseeded = self.ctx is not None and ctx.seed != self.ctx.seed
        self.ctx = ctx  # the first fixed draw needs the material count: done in attach()
        if reseeded and self.mode == "fixed" and self.fixed is not None:
            self.draw(dataset_rng(ctx.seed, f"{self.kind}/fixed-setting"))

    def draw(self, rng: np.random.Generator) -> None:
        assert self.fixed is not None, "attach() first"
        self.fixed = rng.uniform(-self.scale, self.scale, self.fixed.shape)
        self.offsets = self.fixed.copy()

    def restart(self) -> None:
        assert self.fixed is not None
        self.offsets = self.fixed.copy()

    def drift(self, rng: np.random.Generator) -> None:
        step = rng.uniform(-0.03 * self.scale, 0.03 * self.scale, self.offsets.shape)
        self.offsets = np.clip(self.offsets + step, -self.scale, self.scale)

    def _recolour(self, model) -> None:
        """Offset the (freshly synced) colours of ``model``: a renderer model hook."""
        nmat = model.nmat
        model.mat_rgba[:, :3] = np.clip(model.mat_rgba[:, :3] + self.offsets[:nmat], 0, 1)
        free = model.geom_matid < 0
        model.geom_rgba[free, :3] = np.clip(model.geom_rgba[free, :3] + self.offsets[nmat:], 0, 1)

    def state(self) -> dict[str, Any]:
        return {"colour_offsets": np.asarray(self.offsets, np.float32).copy()}
