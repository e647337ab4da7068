"""Offscreen rendering: backend choice, visual profiles, the persistent scene renderer.

``exobench.render.scene`` imports MuJoCo (after choosing the GL backend); the
rest of this package does not, so listing plugins never touches OpenGL.
"""

from exobench.render.backend import ensure_backend
from exobench.render.frame import FLOOR_MODES, BackgroundSpec, Frame
from exobench.render.profiles import PROFILES, VisualProfile, get_profile

__all__ = [
    "FLOOR_MODES",
    "PROFILES",
    "BackgroundSpec",
    "Frame",
    "VisualProfile",
    "ensure_backend",
    "get_profile",
]
