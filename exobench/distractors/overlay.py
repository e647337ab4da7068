"""Image overlays: a photo in a corner of the frame, or beside it (the paper's Medium-Exo)."""

from __future__ import annotations

from typing import Any

import numpy as np

from exobench.assets import ImageSource, image_source
from exobench.assets.base import AssetRecord
from exobench.distractors.base import Distractor
from exobench.distractors.registry import register
from exobench.errors import ConfigError
from exobench.render.frame import Frame

CORNERS = ("top-left", "top-right", "bottom-left", "bottom-right")
SIDES = ("right", "left")


class _EpisodeImage(Distractor):
    """A new image each episode from an image source."""

    def __init__(self, source: str | ImageSource = "embedded"):
        super().__init__()
        self.source_spec = source
        self.images = image_source(source)
        self.image: np.ndarray | None = None
        self.record: AssetRecord | None = None

    def _draw(self, rng: np.random.Generator, height: int, width: int) -> None:
        assert self.ctx is not None
        self.image, record = self.images.sample(rng, self.ctx.split, height, width)
        self.record = self.use_asset(record)


@register("corner-image")
class CornerImage(_EpisodeImage):
    """An image over one corner of the frame, a new image each episode.

    Args:
        source: the image source.
        scale: the patch's side as a fraction of the frame's shorter side.
        corner: one of ``top-left``, ``top-right``, ``bottom-left``, ``bottom-right``,
            or ``random`` (drawn per episode from the seed).
    """

    suite = "medium-exo"
    summary = "an image in a corner of the frame, new image each episode"

    def __init__(self, source: str | ImageSource = "embedded", scale: float = 0.4, corner: str = "top-left"):
        super().__init__(source)
        if not 0.05 <= scale <= 1.0:
            raise ConfigError(f"corner-image scale must lie in [0.05, 1]; got {scale}")
        if corner not in (*CORNERS, "random"):
            raise ConfigError(f"corner must be one of {', '.join(CORNERS)}, random; got {corner!r}")
        self.scale, self.corner = scale, corner
        self.placement = (0, 0, 0, 0)
        self.current_corner = corner

    def params(self) -> dict[str, Any]:
        return {"source": str(self.source_spec), "scale": self.scale, "corner": self.corner}

    def reset(self, rng: np.random.Generator) -> None:
        assert self.ctx is not None
        h, w = self.ctx.height, self.ctx.width
        side = max(1, round(self.scale * min(h, w)))
        corner = CORNERS[int(rng.integers(4))] if self.corner == "random" else self.corner
        y = 0 if corner.startswith("top") else h - side
        x = 0 if corner.endswith("left") else w - side
        self.placement = (y, x, side, side)
        self.current_corner = corner
        self._draw(rng, side, side)

    def compose(self, frame: Frame) -> tuple[np.ndarray, np.ndarray]:
        y, x, ph, pw = self.placement
        out = frame.rgb
        out[y : y + ph, x : x + pw] = self.image
        mask = np.zeros(out.shape[:2], dtype=bool)
        mask[y : y + ph, x : x + pw] = True
        return out, mask

    def state(self) -> dict[str, Any]:
        y, x, h, w = self.placement
        return {
            "asset_id": self.record.id if self.record else "",
            "corner": self.current_corner,
            "placement": [y, x, h, w],
        }


@register("side-image")
class SideImage(_EpisodeImage):
    """An image beside the frame (84x84 becomes 84x168), a new image each episode."""

    suite = "medium-exo"
    summary = "an image beside the frame (HxW becomes Hx2W), new image each episode"

    def __init__(self, source: str | ImageSource = "embedded", side: str = "right"):
        super().__init__(source)
        if side not in SIDES:
            raise ConfigError(f"side must be one of {', '.join(SIDES)}; got {side!r}")
        self.side = side

    def params(self) -> dict[str, Any]:
        return {"source": str(self.source_spec), "side": self.side}

    def frame_shape(self) -> tuple[int, int]:
        assert self.ctx is not None
        return self.ctx.height, 2 * self.ctx.width

    def reset(self, rng: np.random.Generator) -> None:
        assert self.ctx is not None
        self._draw(rng, self.ctx.height, self.ctx.width)

    def compose(self, frame: Frame) -> tuple[np.ndarray, np.ndarray]:
        parts = (frame.rgb, self.image) if self.side == "right" else (self.image, frame.rgb)
        out = np.concatenate(parts, axis=1)
        mask = np.zeros(out.shape[:2], dtype=bool)
        w = frame.rgb.shape[1]
        if self.side == "right":
            mask[:, w:] = True
        else:
            mask[:, :w] = True
        return out, mask

    def state(self) -> dict[str, Any]:
        return {"asset_id": self.record.id if self.record else "", "side": self.side}
