"""The embedded asset sources: real photos from installed wheels, splits, ids, licences, clips."""

from __future__ import annotations

import numpy as np
import pytest

from exobench.assets import EmbeddedPhotos, PanZoomVideos, image_source, ping_pong, video_source
from exobench.assets.embedded import PHOTOS
from exobench.errors import ConfigError, UnknownNameError


def test_every_embedded_photo_loads_with_a_licence():
    source = EmbeddedPhotos()
    for name in PHOTOS:
        image = source.load(name)
        assert image.dtype == np.uint8 and image.ndim == 3 and image.shape[2] == 3
        assert min(image.shape[:2]) >= 256
        licence, origin = source.licence(name)
        assert licence in ("CC0-1.0", "public-domain", "CC-BY-2.0") and origin


def test_splits_are_disjoint_and_stable():
    source = EmbeddedPhotos()
    train, evalu = source.items("train"), source.items("eval")
    assert train == sorted(train) and evalu == sorted(evalu)
    assert not set(train) & set(evalu)
    assert set(train) | set(evalu) == set(PHOTOS)
    with pytest.raises(ConfigError, match="split must be one of"):
        source.items("test")


def test_samples_are_seeded_distinct_and_identified():
    source = EmbeddedPhotos()
    a = [source.sample(np.random.default_rng(s), "train", 32, 32) for s in range(200)]
    b = [source.sample(np.random.default_rng(s), "train", 32, 32) for s in range(200)]
    ids = {rec.id for _, rec in a}
    assert len(ids) == 200  # crops, scales and flips: every draw a distinct patch
    for (ia, ra), (ib, rb) in zip(a, b, strict=True):
        assert ra == rb
        np.testing.assert_array_equal(ia, ib)
    image, record = a[0]
    assert image.shape == (32, 32, 3) and record.split == "train" and record.id.startswith("embedded/")


def test_pan_zoom_video_moves_smoothly():
    video = video_source("embedded").sample(np.random.default_rng(0), "eval", 40, 40)
    assert isinstance(video.record.id, str) and video.record.split == "eval"
    frames = [video.frame(i).astype(np.int16) for i in range(len(video))]
    assert all(f.shape == (40, 40, 3) for f in frames)
    steps = [np.abs(frames[i + 1] - frames[i]).mean() for i in range(len(frames) - 1)]
    total = np.abs(frames[-1] - frames[0]).mean()
    assert total > 5 and max(steps) < total  # it moves, a little each frame


def test_ping_pong():
    assert [ping_pong(0, t, 4) for t in range(8)] == [0, 1, 2, 3, 2, 1, 0, 1]
    assert [ping_pong(2, t, 3) for t in range(3)] == [2, 1, 0]
    assert ping_pong(5, 3, 1) == 0


def test_source_lookup():
    assert isinstance(image_source("embedded"), EmbeddedPhotos)
    assert isinstance(video_source("embedded"), PanZoomVideos)
    with pytest.raises(UnknownNameError, match="unknown image source 'stl11'"):
        image_source("stl11")
