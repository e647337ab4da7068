"""A persistent offscreen renderer for one MuJoCo model, with background masks.

One GL context, one ``MjrContext`` and one scene per renderer, reused for every
frame. When a distractor needs to know which pixels are background, the mask is
made in one of two ways, whichever is exact for the profile:

* ``key`` (fast profile, floor kept or replaced): the skybox texture is set to a
  key colour that lit geometry cannot produce, and a replaced floor is made fully
  transparent; the mask is the pixels of exactly that colour. One render pass.
* ``segmentation`` (standard profile, whose multisampling blends edges, or a
  blended floor): a second, segmentation pass gives the object id of each pixel.

Either way the pixels outside the mask are those of the clean render of the same
physics state; ``tests/test_distractors.py`` checks it for every kind.
"""

from __future__ import annotations

import atexit
import contextlib
import weakref

import numpy as np

from exobench.render.backend import ensure_backend, gl_context_class

_BACKEND = ensure_backend()

import mujoco  # noqa: E402 - the backend must be chosen first

from exobench.errors import ConfigError  # noqa: E402
from exobench.render.frame import BackgroundSpec, Frame  # noqa: E402
from exobench.render.profiles import VisualProfile  # noqa: E402

KEY_COLOUR = np.array([3, 252, 5], dtype=np.uint8)
FLOOR_NAMES = ("floor", "ground")
MAX_SIZE = 2048
SYNCED_FIELDS = ("geom_size", "geom_rgba", "site_size", "site_rgba", "mat_rgba")
_LIVE: weakref.WeakSet = weakref.WeakSet()


@atexit.register
def _close_all() -> None:
    """Free GL contexts before interpreter teardown (OSMesa's own __del__ fails then)."""
    for renderer in list(_LIVE):
        with contextlib.suppress(Exception):
            renderer.close()


MIN_SIZE = 8


def check_size(height: int, width: int) -> None:
    """Reject frame sizes that cannot be rendered, naming the valid range."""
    for name, value in (("height", height), ("width", width)):
        if not isinstance(value, (int, np.integer)) or isinstance(value, bool):
            raise ConfigError(f"frame {name} must be an integer; got {value!r}")
        if not MIN_SIZE <= value <= MAX_SIZE:
            raise ConfigError(f"frame {name} {value} cannot be rendered: use {MIN_SIZE} to {MAX_SIZE} pixels")


def floor_geoms(model: mujoco.MjModel) -> np.ndarray:
    """Ids of the floor geoms: looked up by name, else the world body's planes."""
    ids = [
        i for i in range(model.ngeom) if mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, i) in FLOOR_NAMES
    ]
    if not ids:
        ids = [
            i
            for i in range(model.ngeom)
            if model.geom_bodyid[i] == 0 and model.geom_type[i] == mujoco.mjtGeom.mjGEOM_PLANE
        ]
    return np.asarray(ids, dtype=np.int32)


class SceneRenderer:
    """Renders one model's states from a fixed camera into (height, width, 3) uint8.

    The renderer keeps its own copy of the model, so the visual changes of the
    profile and the key colour never touch the physics that is being simulated.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        height: int,
        width: int,
        camera: int = 0,
        profile: VisualProfile | None = None,
        background: BackgroundSpec | None = None,
    ):
        check_size(height, width)
        self.height, self.width = int(height), int(width)
        self.model = model.__copy__()
        self.profile = profile
        self.background = background
        if profile is not None:
            profile.apply(self.model)
        fast = profile is not None and profile.multisamples == 0 and not profile.reflections
        self.mode = "none"
        if background is not None:
            self.mode = "key" if fast and background.floor != "blend" else "segmentation"
        self.floor_ids = floor_geoms(self.model)
        # Called after each sync with the renderer's model: re-apply visual overrides.
        self.model_hooks: list = []
        if self.mode == "key":
            self._apply_key()
        vis = self.model.vis.global_
        vis.offwidth = max(int(vis.offwidth), self.width)
        vis.offheight = max(int(vis.offheight), self.height)

        self._gl = gl_context_class(_BACKEND)(self.width, self.height)
        self._gl.make_current()
        self._ctx = mujoco.MjrContext(self.model, mujoco.mjtFontScale.mjFONTSCALE_150)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._ctx)
        self._scene = mujoco.MjvScene(self.model, maxgeom=10_000)
        self._option = mujoco.MjvOption()
        self._perturb = mujoco.MjvPerturb()
        self._camera = mujoco.MjvCamera()
        ncam = self.model.ncam
        if ncam == 0:
            self._camera.type = mujoco.mjtCamera.mjCAMERA_FREE
            mujoco.mjv_defaultFreeCamera(self.model, self._camera)
        else:
            if not 0 <= camera < ncam:
                raise ConfigError(f"camera {camera} does not exist: this model has cameras 0..{ncam - 1}")
            self._camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
            self._camera.fixedcamid = camera
        self.camera = camera
        self._rect = mujoco.MjrRect(0, 0, self.width, self.height)
        self._buffer = np.empty((self.height, self.width, 3), dtype=np.uint8)
        # Called after each scene update with (scene.camera, data): may move the GL cameras.
        self.camera_hooks: list = []
        _LIVE.add(self)

    def _apply_key(self) -> None:
        """Key-colour the skybox texture; make a replaced floor fully transparent."""
        model = self.model
        skyboxes = [t for t in range(model.ntex) if model.tex_type[t] == mujoco.mjtTexture.mjTEXTURE_SKYBOX]
        if not skyboxes:  # the clear colour would show: segmentation stays exact
            self.mode = "segmentation"
            return
        for tex in skyboxes:
            start, channels = model.tex_adr[tex], model.tex_nchannel[tex]
            count = model.tex_width[tex] * model.tex_height[tex]
            texels = model.tex_data[start : start + count * channels].reshape(count, channels)
            texels[:, :3] = KEY_COLOUR
        if self.background is not None and self.background.floor == "replace":
            self.model_hooks.append(self._transparent_floor)
            self._transparent_floor(model)

    def _transparent_floor(self, model) -> None:
        for geom in self.floor_ids:
            model.geom_rgba[geom, 3] = 0.0
            if model.geom_matid[geom] >= 0:
                model.mat_rgba[model.geom_matid[geom], 3] = 0.0

    def sync(self, source) -> None:
        """Copy the visual fields a task may change at reset from ``source``, then re-apply overrides.

        dm_control tasks resize, recolour or hide geoms in ``initialize_episode`` (reacher's
        target, fish's and finger's markers) by writing to the physics model; the renderer's
        private copy must follow, or it would draw the targets of its first episode.
        """
        source = getattr(source, "ptr", source)
        for name in SYNCED_FIELDS:
            getattr(self.model, name)[:] = getattr(source, name)
        for hook in self.model_hooks:
            hook(self.model)

    def _draw(self, data: mujoco.MjData) -> None:
        mujoco.mjv_updateScene(
            self.model,
            data,
            self._option,
            self._perturb,
            self._camera,
            mujoco.mjtCatBit.mjCAT_ALL,
            self._scene,
        )
        for hook in self.camera_hooks:
            hook(self._scene.camera, data)
        mujoco.mjr_render(self._rect, self._scene, self._ctx)
        mujoco.mjr_readPixels(self._buffer, None, self._rect, self._ctx)

    def render(self, data, model=None) -> Frame:
        """Render ``data`` (an MjData, or dm_control's wrapper, of this model's structure).

        With ``model`` (the physics model that ``data`` belongs to), first :meth:`sync`
        the visual fields that tasks change between episodes.
        """
        data = getattr(data, "ptr", data)
        if model is not None:
            self.sync(model)
        self._gl.make_current()
        self._draw(data)
        rgb = self._buffer[::-1].copy()
        if self.mode == "none":
            return Frame(rgb)
        if self.mode == "key":
            return Frame(rgb, background=np.all(rgb == KEY_COLOUR, axis=-1))
        return self._segment(data, rgb)

    def _segment(self, data: mujoco.MjData, rgb: np.ndarray) -> Frame:
        flags = self._scene.flags
        flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = 1
        flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = 1
        try:
            self._draw(data)
        finally:
            flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = 0
            flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = 0
        ids = self._buffer[::-1].astype(np.int32)
        segid = ids[..., 0] | (ids[..., 1] << 8) | (ids[..., 2] << 16)
        background = segid == 0
        floor_segids = [
            i + 1
            for i in range(self._scene.ngeom)
            if self._scene.geoms[i].objtype == mujoco.mjtObj.mjOBJ_GEOM
            and self._scene.geoms[i].objid in self.floor_ids
        ]
        floor = np.isin(segid, floor_segids) if floor_segids else np.zeros_like(background)
        assert self.background is not None
        if self.background.floor == "replace":
            return Frame(rgb, background=background | floor)
        if self.background.floor == "blend":
            return Frame(rgb, background=background, floor=floor)
        return Frame(rgb, background=background)

    def close(self) -> None:
        """Free the GL resources (also done when the renderer is collected)."""
        if getattr(self, "_ctx", None) is not None:
            self._gl.make_current()
            self._ctx.free()
            self._ctx = None
        if getattr(self, "_gl", None) is not None:
            self._gl.free()
            self._gl = None

    def __del__(self) -> None:
        with contextlib.suppress(Exception):  # interpreter shutdown
            self.close()
