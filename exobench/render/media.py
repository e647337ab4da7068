"""Writing frames for people: PNG contact sheets and MP4 clips (OpenCV, no system ffmpeg)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np

from exobench.errors import ConfigError


def _pad(image: np.ndarray, height: int, width: int) -> np.ndarray:
    out = np.full((height, width, 3), 235, dtype=np.uint8)
    out[: image.shape[0], : image.shape[1]] = image
    return out


def contact_sheet(
    rows: Sequence[Sequence[np.ndarray]],
    row_labels: Sequence[str] = (),
    scale: int = 2,
    gap: int = 4,
    label_width: int | None = None,
) -> np.ndarray:
    """Tile rows of RGB frames (any sizes) into one RGB image with a label per row."""
    if not rows or not any(rows):
        raise ConfigError("a contact sheet needs at least one frame")
    ch = max(f.shape[0] for r in rows for f in r) * scale
    cw = max(f.shape[1] for r in rows for f in r) * scale
    ncols = max(len(r) for r in rows)
    if label_width is None:  # wide enough for the longest label line
        lines = [line for label in row_labels for line in label.split("\n")]
        widths = [cv2.getTextSize(line, cv2.FONT_HERSHEY_SIMPLEX, 0.45, 1)[0][0] for line in lines]
        label_width = max(widths, default=0) + 14
    lw = label_width if row_labels else 0
    sheet = np.full((len(rows) * (ch + gap) + gap, lw + ncols * (cw + gap) + gap, 3), 255, np.uint8)
    for i, row in enumerate(rows):
        y = gap + i * (ch + gap)
        if row_labels:
            lines = row_labels[i].split("\n")
            for k, line in enumerate(lines):
                ty = y + ch // 2 + 5 + 18 * (k - (len(lines) - 1) / 2)
                cv2.putText(
                    sheet, line, (6, int(ty)), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 1, cv2.LINE_AA
                )
        for j, frame in enumerate(row):
            big = cv2.resize(
                frame, (frame.shape[1] * scale, frame.shape[0] * scale), interpolation=cv2.INTER_NEAREST
            )
            x = lw + gap + j * (cw + gap)
            sheet[y : y + ch, x : x + cw] = _pad(big, ch, cw)
    return sheet


def save_png(path: str | Path, rgb: np.ndarray) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(path), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)):
        raise ConfigError(f"cannot write PNG {path}")
    return path


def write_mp4(path: str | Path, frames: Sequence[np.ndarray], fps: int = 25, scale: int = 4) -> Path:
    """Write RGB frames to an MP4 (mp4v codec), upscaled ``scale`` times with nearest neighbours."""
    if not frames:
        raise ConfigError("no frames to write")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    h, w = frames[0].shape[:2]
    size = (w * scale, h * scale)
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), fps, size)
    if not writer.isOpened():
        raise ConfigError(f"cannot open {path} for writing an MP4")
    try:
        for frame in frames:
            big = cv2.resize(frame, size, interpolation=cv2.INTER_NEAREST)
            writer.write(cv2.cvtColor(big, cv2.COLOR_RGB2BGR))
    finally:
        writer.release()
    return path


def tile(frames: Sequence[np.ndarray], cols: int, gap: int = 2) -> np.ndarray:
    """Tile equally-sized-or-smaller frames into a grid (for side-by-side clips)."""
    h = max(f.shape[0] for f in frames)
    w = max(f.shape[1] for f in frames)
    rows = -(-len(frames) // cols)
    out = np.full((rows * (h + gap) + gap, cols * (w + gap) + gap, 3), 255, np.uint8)
    for k, f in enumerate(frames):
        r, c = divmod(k, cols)
        y, x = gap + r * (h + gap), gap + c * (w + gap)
        out[y : y + f.shape[0], x : x + f.shape[1]] = f
    return out
