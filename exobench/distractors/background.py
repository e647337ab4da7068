"""Background distractors: an image or a video behind the agent, never over it."""

from __future__ import annotations

from typing import Any

import numpy as np

from exobench.assets import ImageSource, Video, VideoSource, image_source, ping_pong, video_source
from exobench.assets.base import AssetRecord
from exobench.distractors.base import Distractor, SetupContext
from exobench.distractors.registry import register
from exobench.envs.seeding import dataset_rng
from exobench.render.frame import BackgroundSpec, Frame


def composite_background(
    frame: Frame, background: np.ndarray, floor_alpha: float
) -> tuple[np.ndarray, np.ndarray]:
    """Put ``background`` where ``frame`` shows sky (and floor); blend a blended floor."""
    assert frame.background is not None
    out = frame.rgb
    mask = frame.background
    out[mask] = background[mask]
    if frame.floor is not None and frame.floor.any():
        floor = frame.floor
        mixed = floor_alpha * out[floor].astype(np.float32) + (1 - floor_alpha) * background[floor]
        out[floor] = np.rint(mixed).astype(np.uint8)
        mask = mask | floor
    return out, mask


class _BackgroundBase(Distractor):
    """Shared by image and video backgrounds: the floor's treatment and the asset draw."""

    per_episode: bool = False

    def __init__(self, source: str | Any = "embedded", floor: str = "keep", floor_alpha: float = 0.3):
        super().__init__()
        self.source_spec = source
        self.background = BackgroundSpec(floor=floor, floor_alpha=floor_alpha)
        self.record: AssetRecord | None = None

    def params(self) -> dict[str, Any]:
        return {
            "source": str(self.source_spec),
            "floor": self.background.floor,
            "floor_alpha": self.background.floor_alpha,
        }

    def setup(self, ctx: SetupContext) -> None:
        super().setup(ctx)
        if not self.per_episode:
            self._draw(dataset_rng(ctx.seed, f"{self.kind}/fixed-asset"))

    def reset(self, rng: np.random.Generator) -> None:
        if self.per_episode:
            self._draw(rng)

    def _draw(self, rng: np.random.Generator) -> None:
        raise NotImplementedError

    def compose(self, frame: Frame) -> tuple[np.ndarray, np.ndarray]:
        return composite_background(frame, self.current_background(), self.background.floor_alpha)

    def current_background(self) -> np.ndarray:
        raise NotImplementedError


class _BackgroundImage(_BackgroundBase):
    def __init__(self, source: str | ImageSource = "embedded", floor: str = "keep", floor_alpha: float = 0.3):
        super().__init__(source, floor, floor_alpha)
        self.images = image_source(source)
        self.image: np.ndarray | None = None

    def _draw(self, rng: np.random.Generator) -> None:
        assert self.ctx is not None
        self.image, record = self.images.sample(rng, self.ctx.split, self.ctx.height, self.ctx.width)
        self.record = self.use_asset(record)

    def current_background(self) -> np.ndarray:
        assert self.image is not None, "reset() first"
        return self.image

    def state(self) -> dict[str, Any]:
        return {"asset_id": self.record.id if self.record else ""}


@register("background-image-fixed")
class BackgroundImageFixed(_BackgroundImage):
    """One image behind the agent for the whole dataset (drawn from the base seed)."""

    suite = "easy-exo"
    summary = "one image behind the agent for the whole dataset"


@register("background-image-episode")
class BackgroundImageEpisode(_BackgroundImage):
    """A new background image every episode."""

    suite = "hard-exo"
    summary = "a new background image each episode"
    per_episode = True


class _BackgroundVideo(_BackgroundBase):
    """A video behind the agent, one frame per agent step, played forth and back."""

    def __init__(
        self,
        source: str | VideoSource = "embedded",
        floor: str = "keep",
        floor_alpha: float = 0.3,
        random_start: bool | None = None,
    ):
        super().__init__(source, floor, floor_alpha)
        self.videos = video_source(source)
        self.video: Video | None = None
        self.random_start = self.per_episode if random_start is None else random_start
        self.start = 0
        self.t = 0
        self._frame: np.ndarray | None = None

    def params(self) -> dict[str, Any]:
        return {**super().params(), "random_start": self.random_start}

    def _draw(self, rng: np.random.Generator) -> None:
        assert self.ctx is not None
        self.video = self.videos.sample(rng, self.ctx.split, self.ctx.height, self.ctx.width)
        self.record = self.use_asset(self.video.record)

    def reset(self, rng: np.random.Generator) -> None:
        super().reset(rng)
        assert self.video is not None
        self.start = int(rng.integers(2 * max(1, len(self.video) - 1))) if self.random_start else 0
        self.t = 0
        self._frame = None

    def step(self) -> None:
        self.t += 1
        self._frame = None

    @property
    def frame_index(self) -> int:
        assert self.video is not None
        return ping_pong(self.start, self.t, len(self.video))

    def current_background(self) -> np.ndarray:
        assert self.video is not None, "reset() first"
        if self._frame is None:
            self._frame = self.video.frame(self.frame_index)
        return self._frame

    def state(self) -> dict[str, Any]:
        return {"asset_id": self.record.id if self.record else "", "frame_index": self.frame_index}


@register("background-video-fixed")
class BackgroundVideoFixed(_BackgroundVideo):
    """One video playing behind the agent in every episode, from its first frame."""

    suite = "medium-exo"
    summary = "one video playing behind the agent in every episode"


@register("background-video-episode")
class BackgroundVideoEpisode(_BackgroundVideo):
    """A new background video every episode, from a random frame."""

    suite = "hard-exo"
    summary = "a new background video each episode"
    per_episode = True
