"""Visual profiles: how a frame is lit and sampled, recorded with every frame source."""

from __future__ import annotations

from dataclasses import asdict, dataclass

from exobench.errors import UnknownNameError


@dataclass(frozen=True)
class VisualProfile:
    """Render settings applied to a model before its GL context is made.

    Attributes:
        name: the profile's name, as recorded in metadata.
        shadows: keep the model's shadow-casting lights.
        reflections: keep the materials' reflectance (the floor's mirror image).
        multisamples: offscreen MSAA samples; None keeps the model's own (4 in dm_control).
    """

    name: str
    shadows: bool
    reflections: bool
    multisamples: int | None

    def apply(self, model) -> None:
        """Change the model's visual settings in place (no effect on dynamics)."""
        if not self.shadows:
            model.light_castshadow[:] = 0
        if not self.reflections:
            model.mat_reflectance[:] = 0
        if self.multisamples is not None:
            model.vis.quality.offsamples = self.multisamples

    def to_dict(self) -> dict:
        return asdict(self)


PROFILES: dict[str, VisualProfile] = {
    # dm_control's own visuals: what V-D4RL's pixels look like. ~30-45 frames/s on a CPU core.
    "standard": VisualProfile("standard", shadows=True, reflections=True, multisamples=None),
    # No shadows, no floor reflection, no MSAA: 7-15x faster on a CPU.
    "fast": VisualProfile("fast", shadows=False, reflections=False, multisamples=0),
}


def get_profile(profile: str | VisualProfile) -> VisualProfile:
    """Look a profile up by name (or pass one through)."""
    if isinstance(profile, VisualProfile):
        return profile
    try:
        return PROFILES[profile]
    except KeyError:
        raise UnknownNameError("visual profile", str(profile), PROFILES) from None
