"""What a render returns, and which pixels count as background (no GL needed here)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from exobench.errors import ConfigError

FLOOR_MODES = ("keep", "replace", "blend")


@dataclass(frozen=True)
class BackgroundSpec:
    """Which pixels count as background: the skybox, and the floor unless kept."""

    floor: str = "keep"
    floor_alpha: float = 0.3  # weight of the floor over the background when blending

    def __post_init__(self) -> None:
        if self.floor not in FLOOR_MODES:
            raise ConfigError(f"floor must be one of {', '.join(FLOOR_MODES)}; got {self.floor!r}")
        if not 0.0 <= self.floor_alpha <= 1.0:
            raise ConfigError(f"floor_alpha must lie in [0, 1]; got {self.floor_alpha}")


@dataclass
class Frame:
    """One render: RGB pixels and, when asked for, the background masks.

    ``rgb`` holds key-coloured pixels where ``background`` is true in key mode;
    compositing always replaces them. ``floor`` is set only when blending the floor.
    """

    rgb: np.ndarray
    background: np.ndarray | None = None
    floor: np.ndarray | None = None
