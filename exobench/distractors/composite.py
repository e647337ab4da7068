"""Composed distractors: a frame-producing kind followed by modifiers, ``KIND+camera+colour``."""

from __future__ import annotations

from typing import Any

import numpy as np

from exobench.distractors.base import Distractor, SetupContext
from exobench.distractors.shift import Modifier
from exobench.errors import ConfigError

SHARED = ("difficulty", "scale", "mode", "dynamic")  # given once, passed to every modifier


class Composite(Distractor):
    """The base kind draws and composites the frame; each modifier changes how it is drawn."""

    def __init__(self, base: Distractor, modifiers: list[Modifier]):
        super().__init__()
        if not isinstance(base, Distractor) or isinstance(base, Modifier):
            raise ConfigError(
                "the first part of a composed distractor must be a frame-producing kind, e.g. none"
            )
        for m in modifiers:
            if not isinstance(m, Modifier):
                raise ConfigError(f"{m.kind!r} cannot follow '+': only camera and colour modify a kind")
        self.base, self.modifiers = base, modifiers
        self.kind = "+".join([base.kind, *(m.kind for m in modifiers)])
        self.suite = base.suite
        self.used_assets = base.used_assets

    def setup(self, ctx: SetupContext) -> None:
        first = self.ctx is None
        self.ctx = ctx
        self.base.setup(ctx)
        self.renderer = self.base.renderer
        for m in self.modifiers:
            m.setup(ctx)
            if first:
                m.attach(self.base.renderer)

    def reset(self, rng: np.random.Generator) -> None:
        seeds = rng.integers(2**63, size=1 + len(self.modifiers))
        self.base.reset(np.random.default_rng(seeds[0]))
        for m, s in zip(self.modifiers, seeds[1:], strict=True):
            m.reset(np.random.default_rng(s))

    def step(self) -> None:
        self.base.step()
        for m in self.modifiers:
            m.step()

    def frame_shape(self) -> tuple[int, int]:
        return self.base.frame_shape()

    def render(self, physics) -> tuple[np.ndarray, np.ndarray]:
        return self.base.render(physics)

    def state(self) -> dict[str, Any]:
        out = dict(self.base.state())
        for m in self.modifiers:
            out.update(m.state())
        return out

    def params(self) -> dict[str, Any]:
        return {p.kind: p.params() for p in (self.base, *self.modifiers)}

    def describe(self) -> dict[str, Any]:
        return {**super().describe(), "endogenous_pixels_exact": False}

    def close(self) -> None:
        self.base.close()
        self.renderer = None


def split_params(parts: list[str], params: dict[str, Any]) -> list[dict[str, Any]]:
    """Route parameters: ``{part: {...}}`` to that part, shared keys to modifiers, the rest to the base."""
    routed: list[dict[str, Any]] = [dict(params.pop(p, None) or {}) for p in parts]
    shared = {k: params.pop(k) for k in SHARED if k in params}
    for r in routed[1:]:
        r.update({k: v for k, v in shared.items() if k not in r})
    routed[0].update(params)
    return routed
