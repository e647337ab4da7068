"""The distractor registry, and building a distractor from a name or a config."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from exobench.errors import ConfigError
from exobench.registry import Registry

distractors: Registry = Registry("distractor", "exobench.distractors")


def register(name: str, *, overwrite: bool = False) -> Callable[[type], type]:
    """Class decorator: register a :class:`Distractor` subclass under ``name``."""

    def add(cls: type) -> type:
        cls.kind = name
        distractors.register(name, cls, overwrite=overwrite)
        return cls

    return add


def make_distractor(spec: Any = "none", **params: Any):
    """A distractor from a name, a ``{"kind": ..., **params}`` mapping, or an instance."""
    from exobench.distractors.base import Distractor

    if isinstance(spec, Distractor):
        if params:
            raise ConfigError("parameters cannot be given with a distractor instance")
        return spec
    if isinstance(spec, Mapping):
        spec = dict(spec)
        if "kind" not in spec:
            raise ConfigError(f"a distractor config needs a 'kind'; got keys {sorted(spec)}")
        params = {**{k: v for k, v in spec.items() if k != "kind"}, **params}
        spec = spec["kind"]
    spec = str(spec)
    if "+" in spec:
        from exobench.distractors.composite import Composite, split_params

        parts = spec.split("+")
        routed = split_params(parts, dict(params))
        built = [_build(part, p) for part, p in zip(parts, routed, strict=True)]
        return Composite(built[0], built[1:])
    distractor = _build(spec, params)
    from exobench.distractors.shift import Modifier

    if isinstance(distractor, Modifier):
        raise ConfigError(
            f"{spec!r} changes how a frame-producing kind draws: compose it, e.g. 'none+{spec}' "
            f"or 'background-image-fixed+{spec}'"
        )
    return distractor


def _build(name: str, params: dict[str, Any]):
    cls = distractors.get(name)
    try:
        return cls(**params)
    except TypeError as err:
        raise ConfigError(f"bad parameters for distractor {name!r}: {err}") from None
