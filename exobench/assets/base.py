"""The asset-source interface: images and videos with stable ids, splits and licences."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import asdict, dataclass

import cv2
import numpy as np

from exobench.errors import AssetError, ConfigError

SPLITS = ("train", "eval")


@dataclass(frozen=True)
class AssetRecord:
    """Where one distractor asset came from: enough to cite it and to rebuild it.

    Attributes:
        source: the registered source name (``embedded``).
        item: the item inside the source (a photo's name, a video folder).
        id: a stable id of exactly what was shown, transforms included.
        split: ``train`` or ``eval``.
        licence: the item's licence (SPDX-like where one exists).
        origin: where the item was published.
    """

    source: str
    item: str
    id: str
    split: str
    licence: str
    origin: str

    def to_dict(self) -> dict[str, str]:
        return asdict(self)


def check_split(split: str) -> str:
    if split not in SPLITS:
        raise ConfigError(f"split must be one of {', '.join(SPLITS)}; got {split!r}")
    return split


@dataclass(frozen=True)
class Crop:
    """A crop box in source pixels and a horizontal flip: one distinct patch."""

    x: int
    y: int
    w: int
    h: int
    flip: bool

    def tag(self) -> str:
        return f"crop={self.x},{self.y},{self.w},{self.h};flip={int(self.flip)}"

    def apply(self, image: np.ndarray, height: int, width: int) -> np.ndarray:
        patch = image[self.y : self.y + self.h, self.x : self.x + self.w]
        if self.flip:
            patch = patch[:, ::-1]
        interp = cv2.INTER_AREA if self.w >= width else cv2.INTER_LINEAR
        return cv2.resize(np.ascontiguousarray(patch), (width, height), interpolation=interp)


def random_crop(
    rng: np.random.Generator,
    shape: tuple[int, ...],
    height: int,
    width: int,
    min_scale: float = 0.3,
    flip: bool = True,
) -> Crop:
    """A crop of the target aspect ratio covering ``min_scale``..1 of the image's side."""
    ih, iw = shape[:2]
    aspect = width / height
    max_h = min(ih, iw / aspect)
    h = max(1.0, max_h * (rng.uniform(min_scale, 1.0) if min_scale < 1 else 1.0))
    w = min(float(iw), h * aspect)
    x = rng.uniform(0, iw - w) if iw > w else 0.0
    y = rng.uniform(0, ih - h) if ih > h else 0.0
    flipped = bool(rng.integers(2)) if flip else False
    return Crop(int(x), int(y), max(1, int(w)), max(1, int(h)), flipped)


class ImageSource(ABC):
    """A set of images, each with a name, a split and a licence.

    ``min_scale`` and ``flip`` set the augmentation of :meth:`sample`: large
    photos are cropped (0.3..1 of their side) and flipped for diversity; the
    small images of a real dataset (STL-10, CIFAR-10) are shown whole.
    """

    name: str = "images"
    min_scale: float = 0.3
    flip: bool = True

    @abstractmethod
    def items(self, split: str) -> list[str]:
        """The item names of one split, sorted."""

    @abstractmethod
    def load(self, item: str) -> np.ndarray:
        """The full image, HWC uint8 RGB."""

    @abstractmethod
    def licence(self, item: str) -> tuple[str, str]:
        """(licence, origin) of an item."""

    def split_items(self, split: str) -> list[str]:
        """:meth:`items`, listed once per source object."""
        cache = self.__dict__.setdefault("_split_items", {})
        if split not in cache:
            items = self.items(check_split(split))
            if not items:
                raise AssetError(f"image source {self.name!r} has no {split} items")
            cache[split] = items
        return cache[split]

    def record(self, item: str, split: str, transform: str = "") -> AssetRecord:
        licence, origin = self.licence(item)
        ident = f"{self.name}/{item}" + (f"#{transform}" if transform else "")
        return AssetRecord(self.name, item, ident, split, licence, origin)

    def sample(
        self, rng: np.random.Generator, split: str, height: int, width: int
    ) -> tuple[np.ndarray, AssetRecord]:
        """A random patch (crop, scale jitter, flip) of a random item, resized."""
        items = self.split_items(split)
        item = items[int(rng.integers(len(items)))]
        image = self.load(item)
        crop = random_crop(rng, image.shape, height, width, self.min_scale, self.flip)
        return crop.apply(image, height, width), self.record(item, split, crop.tag())

    def describe(self) -> dict[str, object]:
        """Item counts per split and the licences, for ``exobench assets list``."""
        counts = {split: len(self.items(split)) for split in SPLITS}
        licences = sorted({self.licence(i)[0] for split in SPLITS for i in self.items(split)[:1000]})
        return {"items": counts, "licences": licences}


class Video(ABC):
    """A finite sequence of frames at one size."""

    record: AssetRecord

    @abstractmethod
    def __len__(self) -> int: ...

    @abstractmethod
    def frame(self, index: int) -> np.ndarray:
        """Frame ``index`` (0 <= index < len), HWC uint8 at the video's size."""


class VideoSource(ABC):
    """A set of videos, sampled per episode or once per dataset."""

    name: str = "videos"

    @abstractmethod
    def sample(self, rng: np.random.Generator, split: str, height: int, width: int) -> Video:
        """A random video of one split at (height, width)."""

    def describe(self) -> dict[str, object]:
        return {}


def ping_pong(start: int, step: int, length: int) -> int:
    """Frame index at ``step`` when playing forth and back from ``start``."""
    if length <= 1:
        return 0
    period = 2 * (length - 1)
    pos = (start + step) % period
    return pos if pos < length else period - pos
