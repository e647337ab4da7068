"""The paper's suites: which distractor kind each Easy/Medium/Hard-Exo variant uses."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from exobench.errors import UnknownNameError


@dataclass(frozen=True)
class Variant:
    """One suite variant: ``hard-video`` is ``background-video-episode`` in hard-exo."""

    suite: str
    name: str
    distractor: str
    params: dict[str, Any] = field(default_factory=dict)
    explicit_id: str | None = None

    @property
    def id(self) -> str:
        return self.explicit_id or f"{self.suite.removesuffix('-exo')}-{self.name}"

    @property
    def spec(self) -> str | dict[str, Any]:
        """What ``exobench.make`` takes as its distractor."""
        return {"kind": self.distractor, **self.params} if self.params else self.distractor


VARIANTS: tuple[Variant, ...] = (
    Variant("easy-exo", "clean", "none"),
    Variant("easy-exo", "image", "background-image-fixed"),
    # V-D4RL's distracting datasets: a fixed background, camera and colour shift at one scale.
    *(
        Variant(
            "easy-exo",
            f"shift-{level}",
            "background-image-fixed+camera+colour",
            {"difficulty": level},
            explicit_id=f"shift-{level}",
        )
        for level in ("easy", "medium", "hard")
    ),
    Variant("medium-exo", "corner", "corner-image"),
    Variant("medium-exo", "side", "side-image"),
    Variant("medium-exo", "video", "background-video-fixed"),
    Variant("hard-exo", "image", "background-image-episode"),
    Variant("hard-exo", "video", "background-video-episode"),
    Variant("hard-exo", "grid", "multi-agent-grid"),
)
SUITES = ("easy-exo", "medium-exo", "hard-exo")


def get_variant(variant_id: str) -> Variant:
    """A variant by id (``medium-corner``)."""
    for v in VARIANTS:
        if v.id == variant_id:
            return v
    raise UnknownNameError("suite variant", variant_id, [v.id for v in VARIANTS])


def suite_variants(suite: str) -> list[Variant]:
    """The variants of one suite (``hard-exo``)."""
    if suite not in SUITES:
        raise UnknownNameError("suite", suite, SUITES)
    return [v for v in VARIANTS if v.suite == suite]
