"""The distracted dm_control environment, as a Gymnasium environment with ground truth."""

from __future__ import annotations

import importlib.metadata
from collections import deque
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

from exobench._version import __version__
from exobench.assets.base import check_split
from exobench.distractors import SetupContext, make_distractor
from exobench.envs.dmc import flatten_observation, load_task_env, physics_state, reset_with_seed
from exobench.envs.seeding import episode_rng
from exobench.envs.task_env import TaskEnv
from exobench.envs.tasks import get_task
from exobench.errors import ConfigError
from exobench.render.backend import backend_info, ensure_backend
from exobench.render.profiles import get_profile


def _size(size: int | tuple[int, int]) -> tuple[int, int]:
    if isinstance(size, (tuple, list)) and len(size) == 2:
        return int(size[0]), int(size[1])
    if isinstance(size, (int, np.integer)) and not isinstance(size, bool):
        return int(size), int(size)
    raise ConfigError(f"size must be an integer or a (height, width) pair; got {size!r}")


class ExoEnv(gym.Env):
    """A dm_control task rendered offscreen, with a distractor composited into every frame.

    Observations are ``{"pixels": uint8 (H, W, 3 * frame_stack), "state": float32 (n,)}``.
    ``info`` carries the ground truth of every step: ``physics`` (qpos, qvel, act of
    the controlled agent), ``exo`` (the distractor's state: asset id, video frame,
    placement, grid cell, other agents), ``episode_index``, ``episode_seed`` and ``step``, and with
    ``exo_mask=True`` a boolean ``exo_mask`` of the exogenous pixels.

    Every random choice is drawn from (seed, episode index), so episode k is the
    same however many environments run and in whatever order; ``reset(options=
    {"episode": k})`` goes to episode k directly.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 25}

    def __init__(
        self,
        task: str = "cheetah-run",
        distractor: Any = "none",
        size: int | tuple[int, int] = 84,
        action_repeat: int = 2,
        frame_stack: int = 1,
        profile: str = "fast",
        seed: int = 0,
        split: str = "train",
        camera: int | None = None,
        exo_mask: bool = False,
        render_mode: str | None = "rgb_array",
        distractor_kwargs: dict[str, Any] | None = None,
    ):
        self.spec_task = get_task(task)
        self.height, self.width = _size(size)
        if not isinstance(frame_stack, int) or frame_stack < 1:
            raise ConfigError(f"frame_stack must be a positive integer; got {frame_stack!r}")
        self.frame_stack = frame_stack
        self.profile = get_profile(profile)
        self.split = check_split(split)
        self.camera = self.spec_task.camera if camera is None else int(camera)
        self.want_mask = bool(exo_mask)
        self.render_mode = render_mode
        self.distractor = make_distractor(distractor, **(distractor_kwargs or {}))

        ensure_backend()
        from exobench.render.scene import SceneRenderer, check_size

        check_size(self.height, self.width)
        self._renderer_cls = SceneRenderer
        self.task_env = TaskEnv(self.spec_task, action_repeat=action_repeat, seed=seed)
        self.action_repeat = self.task_env.action_repeat
        self._setup_distractor()

        h, w = self.distractor.frame_shape()
        self.observation_space = gym.spaces.Dict(
            {
                "pixels": gym.spaces.Box(0, 255, (h, w, 3 * frame_stack), np.uint8),
                "state": self.task_env.observation_space,
            }
        )
        self.action_space = self.task_env.action_space
        self._frames: deque[np.ndarray] = deque(maxlen=frame_stack)
        self._last_frame: np.ndarray | None = None

    # -- construction helpers ---------------------------------------------
    def _make_renderer(self, height: int, width: int, background=None):
        return self._renderer_cls(
            self.physics.model.ptr, height, width, self.camera, self.profile, background
        )

    def _setup_distractor(self) -> None:
        self.distractor.setup(
            SetupContext(
                task=self.spec_task,
                height=self.height,
                width=self.width,
                camera=self.camera,
                profile=self.profile,
                split=self.split,
                seed=self.base_seed,
                action_repeat=self.action_repeat,
                model=self.physics.model.ptr,
                make_renderer=self._make_renderer,
                make_task_env=lambda s: load_task_env(self.spec_task, seed=s),
            )
        )

    # -- gym API ----------------------------------------------------------
    @property
    def physics(self):
        """The controlled agent's dm_control Physics."""
        return self.task_env.physics

    @property
    def base_seed(self) -> int:
        return self.task_env.base_seed

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        reseed = seed is not None and int(seed) != self.base_seed
        state, info = self.task_env.reset(seed=seed, options=options)
        if reseed:
            self._setup_distractor()
        episode = self.task_env.episode
        self.distractor.reset(episode_rng(self.base_seed, episode, f"distractor/{self.distractor.kind}"))
        frame, mask = self._render()
        self._frames.clear()
        for _ in range(self.frame_stack):
            self._frames.append(frame)
        return self._observation(state), self._info(info, mask)

    def step(self, action):
        state, reward, terminated, truncated, info = self.task_env.step(action)
        self.distractor.step()
        frame, mask = self._render()
        self._frames.append(frame)
        return self._observation(state), reward, terminated, truncated, self._info(info, mask)

    def replay(self, trajectory: dict[str, np.ndarray], episode: int):
        """Render a recorded episode: yield ``(frame, state, info)`` for each of its states.

        The physics is restored from ``trajectory`` (qpos, qvel, act per state); the
        distractor runs as in episode ``episode`` of this environment's seed. The
        state vector is the task's observation of the restored physics.
        """
        phys = self.physics
        task = self.task_env.dm_env.task
        # Re-run the task's episode initialisation (targets, markers) from the recorded seed.
        reset_with_seed(self.task_env.dm_env, int(trajectory["seed"]))
        self.distractor.reset(episode_rng(self.base_seed, episode, f"distractor/{self.distractor.kind}"))
        for t in range(len(trajectory["qpos"])):
            with phys.reset_context():
                phys.data.qpos[:] = trajectory["qpos"][t]
                phys.data.qvel[:] = trajectory["qvel"][t]
                phys.data.act[:] = trajectory["act"][t]
            if t:
                self.distractor.step()
            frame, mask = self._render()
            info = {"episode_index": episode, "step": t, "physics": physics_state(phys)}
            yield frame, flatten_observation(task.get_observation(phys)), self._info(info, mask)

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array":
            return None
        return self._last_frame

    def close(self) -> None:
        self.distractor.close()
        self.task_env.close()
        super().close()

    # -- internals --------------------------------------------------------
    def _render(self) -> tuple[np.ndarray, np.ndarray]:
        frame, mask = self.distractor.render(self.physics)
        self._last_frame = frame
        return frame, mask

    def _observation(self, state: np.ndarray) -> dict[str, np.ndarray]:
        pixels = self._frames[0] if self.frame_stack == 1 else np.concatenate(self._frames, axis=-1)
        return {"pixels": pixels, "state": state}

    def _info(self, info: dict[str, Any], mask: np.ndarray) -> dict[str, Any]:
        info["exo"] = self.distractor.state()
        if self.want_mask:
            info["exo_mask"] = mask
        return info

    def provenance(self) -> dict[str, Any]:
        """Everything needed to reproduce these frames: config, versions, renderer, assets."""
        return {
            "task": self.spec_task.name,
            "size": [self.height, self.width],
            "frame_shape": list(self.distractor.frame_shape()),
            "camera": self.camera,
            "action_repeat": self.action_repeat,
            "frame_stack": self.frame_stack,
            "seed": self.base_seed,
            "split": self.split,
            "profile": self.profile.to_dict(),
            "distractor": self.distractor.describe(),
            "assets": [r.to_dict() for r in self.distractor.used_assets.values()],
            "versions": versions(),
            "renderer": {**backend_info(), "mask_method": getattr(self.distractor.renderer, "mode", "none")},
        }


def versions() -> dict[str, str]:
    """Versions of exobench and of what its frames depend on."""
    out = {"exobench": __version__}
    for dist in (
        "mujoco",
        "dm-control",
        "numpy",
        "opencv-python-headless",
        "gymnasium",
        "torch",
        "stable-baselines3",
    ):
        try:
            out[dist] = importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            out[dist] = "not installed"
    return out


def make(task: str = "cheetah-run", distractor: Any = "none", **kwargs: Any) -> ExoEnv:
    """Make a distracted environment; see :class:`ExoEnv` for the arguments.

    Example::

        env = exobench.make("cheetah-run", "background-video-episode", size=84, seed=0)
        obs, info = env.reset()
    """
    return ExoEnv(task, distractor, **kwargs)
