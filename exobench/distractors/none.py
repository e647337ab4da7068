"""The clean environment: no exogenous information."""

from __future__ import annotations

from exobench.distractors.base import Distractor
from exobench.distractors.registry import register


@register("none")
class NoDistractor(Distractor):
    """Clean frames, exactly the render of the physics state."""

    suite = "easy-exo"
    summary = "clean frames"
