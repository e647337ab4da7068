"""The embedded default: natural photos shipped inside pip packages, and pan/zoom clips of them.

scikit-image and scikit-learn ship these files in their wheels, so they are on
every machine that installs exobench, with no download. Diversity comes from
random crops, flips and scale jitter drawn from the seed: thousands of distinct
patches per split. The train and eval splits hold disjoint photos.
"""

from __future__ import annotations

import importlib.util
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import cv2
import numpy as np

from exobench.assets.base import (
    AssetRecord,
    ImageSource,
    Video,
    VideoSource,
    check_split,
    random_crop,
)
from exobench.errors import AssetError

CC0 = "CC0-1.0"
PD = "public-domain"
CC_BY_2 = "CC-BY-2.0"


@dataclass(frozen=True)
class Photo:
    package: str
    path: str  # inside the package
    split: str
    licence: str
    origin: str
    grey: bool = False


PHOTOS: dict[str, Photo] = {
    "astronaut": Photo("skimage", "data/astronaut.png", "train", PD, "NASA, via scikit-image"),
    "chelsea": Photo("skimage", "data/chelsea.png", "train", CC0, "Stefan van der Walt, via scikit-image"),
    "rocket": Photo("skimage", "data/rocket.jpg", "train", PD, "SpaceX, via scikit-image"),
    "hubble": Photo("skimage", "data/hubble_deep_field.jpg", "train", PD, "NASA/Hubble, via scikit-image"),
    "ihc": Photo("skimage", "data/ihc.png", "train", PD, "immunohistochemistry sample, via scikit-image"),
    "retina": Photo(
        "skimage", "data/retina.jpg", "train", CC0, "Mikael Häggström, Wikimedia, via scikit-image"
    ),
    "china": Photo(
        "sklearn", "datasets/images/china.jpg", "train", CC_BY_2, "danielbuechele on Flickr, via scikit-learn"
    ),
    "camera": Photo("skimage", "data/camera.png", "train", CC0, "Lav Varshney, via scikit-image", grey=True),
    "brick": Photo(
        "skimage", "data/brick.png", "train", CC0, "CC0Textures Bricks25, via scikit-image", grey=True
    ),
    "grass": Photo(
        "skimage", "data/grass.png", "train", CC0, "linolafett on DeviantArt, via scikit-image", grey=True
    ),
    "coffee": Photo("skimage", "data/coffee.png", "eval", CC0, "Rachel Michetti, via scikit-image"),
    "flower": Photo(
        "sklearn", "datasets/images/flower.jpg", "eval", CC_BY_2, "vultilion on Flickr, via scikit-learn"
    ),
    "gravel": Photo(
        "skimage", "data/gravel.png", "eval", CC0, "CC0Textures Gravel04, via scikit-image", grey=True
    ),
}


def _package_dir(package: str) -> Path:
    spec = importlib.util.find_spec(package)
    if spec is None or not spec.submodule_search_locations:
        raise AssetError(
            f"the embedded photos need the {package!r} package, which is not installed: "
            f"pip install {'scikit-image' if package == 'skimage' else 'scikit-learn'}"
        )
    return Path(next(iter(spec.submodule_search_locations)))


@cache
def load_photo(name: str) -> np.ndarray:
    """One embedded photo as HWC uint8 RGB (grey photos repeated to three channels)."""
    photo = PHOTOS[name]
    path = _package_dir(photo.package) / photo.path
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if image is None:
        raise AssetError(f"embedded photo {name!r} is missing or unreadable at {path}")
    image = cv2.cvtColor(image, cv2.COLOR_BGR2RGB)
    image.setflags(write=False)
    return image


class EmbeddedPhotos(ImageSource):
    """Thirteen CC0 / public-domain / CC-BY photos from scikit-image and scikit-learn."""

    name = "embedded"

    def items(self, split: str) -> list[str]:
        check_split(split)
        return sorted(k for k, p in PHOTOS.items() if p.split == split)

    def load(self, item: str) -> np.ndarray:
        return load_photo(item)

    def licence(self, item: str) -> tuple[str, str]:
        photo = PHOTOS[item]
        return photo.licence, photo.origin


class PanZoomVideo(Video):
    """A slow pan and zoom across a photo: the crop box moves linearly from start to end."""

    def __init__(
        self,
        image: np.ndarray,
        start: tuple[float, float, float, float],
        end: tuple[float, float, float, float],
        length: int,
        height: int,
        width: int,
        record: AssetRecord,
    ):
        self._image, self._start, self._end = image, np.asarray(start), np.asarray(end)
        self._length, self._size = length, (width, height)
        self.record = record

    def __len__(self) -> int:
        return self._length

    def frame(self, index: int) -> np.ndarray:
        t = index / max(1, self._length - 1)
        x, y, w, h = (1 - t) * self._start + t * self._end
        # An affine map from the output grid to the box: one warp, no intermediate crop.
        width, height = self._size
        matrix = np.array([[w / width, 0, x], [0, h / height, y]], dtype=np.float64)
        return cv2.warpAffine(
            self._image,
            matrix,
            self._size,
            flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
            borderMode=cv2.BORDER_REFLECT,
        )


class PanZoomVideos(VideoSource):
    """Clips panning and zooming over the photos of an image source."""

    name = "embedded-video"

    def __init__(self, photos: ImageSource | None = None, length: int = 200):
        self.photos = photos or EmbeddedPhotos()
        self.length = length
        self._small: dict[tuple[str, float], np.ndarray] = {}

    def sample(self, rng: np.random.Generator, split: str, height: int, width: int) -> Video:
        items = self.photos.items(check_split(split))
        item = items[int(rng.integers(len(items)))]
        image = self.photos.load(item)
        # Downscale once so that a box is at most ~2x the output: cheap, not aliased.
        scale = min(1.0, 2.5 * max(height, width) / min(image.shape[:2]))
        small = self._downscaled(item, image, scale)
        a = random_crop(rng, small.shape, height, width, min_scale=0.4)
        b = random_crop(rng, small.shape, height, width, min_scale=0.4)
        start, end = (a.x, a.y, a.w, a.h), (b.x, b.y, b.w, b.h)
        box = ",".join(map(str, start)) + "->" + ",".join(map(str, end))
        tag = f"panzoom={box};len={self.length};scale={scale:.4f}"
        licence, origin = self.photos.licence(item)
        record = AssetRecord(self.name, item, f"{self.name}/{item}#{tag}", split, licence, origin)
        return PanZoomVideo(small, start, end, self.length, height, width, record)

    def describe(self) -> dict[str, object]:
        return {**self.photos.describe(), "clip_frames": self.length}

    def _downscaled(self, item: str, image: np.ndarray, scale: float) -> np.ndarray:
        if scale >= 1:
            return image
        key = (item, round(scale, 4))
        if key not in self._small:
            size = (max(1, round(image.shape[1] * scale)), max(1, round(image.shape[0] * scale)))
            self._small[key] = cv2.resize(image, size, interpolation=cv2.INTER_AREA)
        return self._small[key]
