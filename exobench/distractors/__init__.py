"""Distractor plugins: what exogenous information is composited into each frame.

Add your own kind without editing exobench::

    from exobench.distractors import Distractor, register

    @register("my-kind")
    class MyKind(Distractor):
        def compose(self, frame):
            ...

or declare it as an entry point in the ``exobench.distractors`` group.
"""

from __future__ import annotations

from exobench.distractors import background, grid, none, overlay, shift  # noqa: F401 - registers the kinds
from exobench.distractors.base import Distractor, SetupContext
from exobench.distractors.registry import distractors, make_distractor, register

__all__ = ["Distractor", "SetupContext", "distractors", "make_distractor", "register"]
