"""Distractor assets: image and video sources with ids, splits and licences."""

from __future__ import annotations

from exobench.assets.base import SPLITS, AssetRecord, ImageSource, Video, VideoSource, ping_pong
from exobench.assets.embedded import EmbeddedPhotos, PanZoomVideos
from exobench.registry import Registry

image_sources: Registry = Registry("image source", "exobench.image_sources")
video_sources: Registry = Registry("video source", "exobench.video_sources")
image_sources.register("embedded", EmbeddedPhotos)
video_sources.register("embedded", PanZoomVideos)


def _resolve(registry: Registry, spec: object, base: type) -> object:
    if isinstance(spec, base):
        return spec
    text = str(spec)
    name, arg = text, ""
    if ":" in text and not _is_import_path(text):
        name, _, arg = text.partition(":")
    factory = registry.get(name)
    return factory(arg) if arg else factory()


def image_source(spec: str | ImageSource = "embedded") -> ImageSource:
    """An image source from a name (``embedded``), a ``name:argument`` string, or as given."""
    return _resolve(image_sources, spec, ImageSource)  # type: ignore[return-value]


def video_source(spec: str | VideoSource = "embedded") -> VideoSource:
    """A video source from a name, a ``name:argument`` string, or as given."""
    return _resolve(video_sources, spec, VideoSource)  # type: ignore[return-value]


def _is_import_path(spec: str) -> bool:
    """``package.module:Class`` (a dotted module) rather than ``source:/some/path``."""
    head = spec.split(":", 1)[0]
    return "." in head and "/" not in head


__all__ = [
    "SPLITS",
    "AssetRecord",
    "EmbeddedPhotos",
    "ImageSource",
    "PanZoomVideos",
    "Video",
    "VideoSource",
    "image_source",
    "image_sources",
    "ping_pong",
    "video_source",
    "video_sources",
]
