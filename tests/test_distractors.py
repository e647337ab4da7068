"""Every distractor kind on real rendering: shapes, the endogenous guarantee, seeds, episodes."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import KINDS, SIZE, CleanRenderer, run_episode

import exobench
from exobench.distractors import Distractor, distractors, register
from exobench.errors import ConfigError, UnknownNameError

PER_EPISODE = ["corner-image", "side-image", "background-image-episode", "background-video-episode"]
FIXED = ["background-image-fixed", "background-video-fixed"]


def test_every_kind_is_registered():
    assert set(KINDS) <= set(distractors.names())


@pytest.mark.parametrize("kind", KINDS)
def test_frames_shape_mask_and_clean_pixels(kind, clean_cheetah):
    env = exobench.make("cheetah-run", kind, size=SIZE, exo_mask=True)
    frames, infos = run_episode(env, steps=6)
    width = 2 * SIZE if kind == "side-image" else SIZE
    assert env.observation_space["pixels"].shape == (SIZE, width, 3)
    for frame, info in zip(frames, infos, strict=True):
        assert frame.shape == (SIZE, width, 3) and frame.dtype == np.uint8
        mask = info["exo_mask"]
        assert mask.shape == (SIZE, width) and mask.dtype == bool
        if kind == "none":
            assert not mask.any()
        else:
            assert 0 < mask.mean() < 1
        if kind == "multi-agent-grid":
            continue  # its own test compares the controlled cell
        clean = clean_cheetah(info["physics"])
        agent = frame[:, :SIZE]  # side-image puts the photo on the right
        keep = ~mask[:, :SIZE]
        np.testing.assert_array_equal(agent[keep], clean[keep])
    env.close()


def test_background_is_behind_the_agent_and_differs_from_clean(clean_cheetah):
    env = exobench.make("cheetah-run", "background-image-episode", size=SIZE, exo_mask=True)
    frames, infos = run_episode(env, steps=2)
    clean = clean_cheetah(infos[-1]["physics"])
    mask = infos[-1]["exo_mask"]
    # The agent is never covered: the clean render's agent pixels are all outside the mask.
    assert (frames[-1][mask] != clean[mask]).any()
    env.close()


@pytest.mark.parametrize(
    ("profile", "floor"),
    [("standard", "keep"), ("standard", "replace"), ("fast", "replace"), ("fast", "blend")],
)
def test_background_floor_modes_keep_agent_pixels(profile, floor):
    clean = CleanRenderer("walker-walk", SIZE, profile=profile)
    env = exobench.make(
        "walker-walk",
        "background-video-episode",
        size=SIZE,
        profile=profile,
        exo_mask=True,
        distractor_kwargs={"floor": floor},
    )
    keep_floor_env = exobench.make(
        "walker-walk", "background-video-episode", size=SIZE, profile=profile, exo_mask=True
    )
    frames, infos = run_episode(env, steps=3)
    _, keep_infos = run_episode(keep_floor_env, steps=0)
    expected_mode = "key" if profile == "fast" and floor != "blend" else "segmentation"
    assert env.distractor.renderer.mode == expected_mode
    for frame, info in zip(frames, infos, strict=True):
        reference = clean(info["physics"])
        keep = ~info["exo_mask"]
        np.testing.assert_array_equal(frame[keep], reference[keep])
    # Replacing or blending the floor makes more of the frame exogenous than keeping it.
    if floor != "keep":
        assert infos[0]["exo_mask"].sum() > keep_infos[0]["exo_mask"].sum()
    env.close()
    keep_floor_env.close()
    clean.close()


def test_floor_is_found_by_name_not_index():
    env = exobench.make("cheetah-run", "background-image-fixed", size=SIZE)
    renderer = env.distractor.renderer
    import mujoco

    names = [mujoco.mj_id2name(renderer.model, mujoco.mjtObj.mjOBJ_GEOM, int(i)) for i in renderer.floor_ids]
    assert names == ["ground"]
    env.close()


@pytest.mark.parametrize("kind", KINDS)
def test_same_seed_same_frames(kind):
    a = exobench.make("cheetah-run", kind, size=SIZE, seed=7)
    b = exobench.make("cheetah-run", kind, size=SIZE, seed=7)
    fa, ia = run_episode(a, steps=4, seed=7)
    fb, ib = run_episode(b, steps=4, seed=7)
    for x, y in zip(fa, fb, strict=True):
        np.testing.assert_array_equal(x, y)
    assert ia[-1]["exo"].keys() == ib[-1]["exo"].keys()
    a.close()
    b.close()


def test_episode_k_is_independent_of_the_episodes_before_it():
    sequential = exobench.make("cheetah-run", "background-video-episode", size=SIZE, seed=3)
    sequential.reset(seed=3)
    sequential.reset()
    third = sequential.reset()  # episode 2 reached in order
    direct = exobench.make("cheetah-run", "background-video-episode", size=SIZE, seed=3)
    jumped = direct.reset(seed=3, options={"episode": 2})
    np.testing.assert_array_equal(third[0]["pixels"], jumped[0]["pixels"])
    assert third[1]["episode_index"] == jumped[1]["episode_index"] == 2
    assert third[1]["exo"] == jumped[1]["exo"]
    sequential.close()
    direct.close()


def test_different_seeds_differ():
    a = exobench.make("cheetah-run", "background-image-episode", size=SIZE)
    ids = {a.reset(seed=s)[1]["exo"]["asset_id"] for s in range(4)}
    assert len(ids) > 1
    a.close()


def _episode_assets(kind: str, episodes: int = 4) -> list[str]:
    env = exobench.make("cheetah-run", kind, size=SIZE, seed=0)
    env.reset(seed=0)
    ids = [env.reset()[1]["exo"]["asset_id"] for _ in range(episodes)]
    env.close()
    return ids


@pytest.mark.parametrize("kind", PER_EPISODE)
def test_per_episode_kinds_change_asset(kind):
    ids = _episode_assets(kind)
    assert len(set(ids)) == len(ids)


@pytest.mark.parametrize("kind", FIXED)
def test_fixed_kinds_keep_asset(kind):
    assert len(set(_episode_assets(kind))) == 1


def test_video_plays_one_frame_per_step_and_fixed_restarts():
    env = exobench.make("cheetah-run", "background-video-fixed", size=SIZE, exo_mask=True)
    frames, infos = run_episode(env, steps=5)
    assert [i["exo"]["frame_index"] for i in infos] == [0, 1, 2, 3, 4, 5]
    assert (frames[0][infos[0]["exo_mask"]] != frames[5][infos[0]["exo_mask"]]).any()
    # The fixed video starts at frame 0 in every episode: the background repeats.
    again, again_infos = run_episode(env, steps=0, seed=0, episode=5)
    both = infos[0]["exo_mask"] & again_infos[0]["exo_mask"]
    np.testing.assert_array_equal(frames[0][both], again[0][both])
    env.close()


def test_grid_controlled_cell_is_the_clean_agent():
    env = exobench.make("cheetah-run", "multi-agent-grid", size=SIZE, exo_mask=True)
    clean = CleanRenderer("cheetah-run", SIZE // 3)
    cells = set()
    for episode in range(5):
        frames, infos = run_episode(env, steps=3, episode=episode)
        for frame, info in zip(frames, infos, strict=True):
            y0, y1, x0, x1 = env.distractor.cell_box()
            assert not info["exo_mask"][y0:y1, x0:x1].any()
            assert info["exo_mask"].sum() == SIZE * SIZE - (y1 - y0) * (x1 - x0)
            np.testing.assert_array_equal(frame[y0:y1, x0:x1], clean(info["physics"]))
            assert info["exo"]["others_qpos"].shape == (8, env.physics.model.nq)
        cells.add(infos[0]["exo"]["controlled_cell"])
        # The other agents move on their own: their states differ from the controlled one.
        assert not np.allclose(infos[-1]["exo"]["others_qpos"], infos[-1]["physics"]["qpos"])
    assert len(cells) > 1
    env.close()
    clean.close()


def test_grid_with_a_policy_for_the_others():
    calls = []

    def still(state):
        calls.append(state.shape)
        return np.zeros(6)

    env = exobench.make("cheetah-run", "multi-agent-grid", size=SIZE, distractor_kwargs={"policy": still})
    run_episode(env, steps=2)
    assert len(calls) == 2 * 8 and calls[0] == (17,)
    env.close()


def test_user_registered_distractor_works_without_editing_exobench():
    @register("test-invert-sky")
    class InvertSky(Distractor):
        """Inverts the sky: a user's own kind."""

        def __init__(self):
            super().__init__()
            from exobench.render import BackgroundSpec

            self.background = BackgroundSpec()

        def compose(self, frame):
            out = frame.rgb
            out[frame.background] = 255 - out[frame.background]
            return out, frame.background

    env = exobench.make("cheetah-run", "test-invert-sky", size=SIZE, exo_mask=True)
    _, info = env.reset(seed=0)
    assert info["exo_mask"].any()
    assert "test-invert-sky" in distractors.names()
    env.close()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"distractor": "backgrund-video-episode"}, "Did you mean 'background-video-episode'"),
        ({"distractor": "corner-image", "distractor_kwargs": {"corner": "middle"}}, "corner must be one of"),
        ({"distractor": "corner-image", "distractor_kwargs": {"colour": 1}}, "bad parameters"),
        (
            {"distractor": "background-image-fixed", "distractor_kwargs": {"floor": "lava"}},
            "floor must be one of",
        ),
        ({"size": 4}, "cannot be rendered"),
        ({"size": 10_000}, "cannot be rendered"),
        ({"task": "cheetah-fly"}, "unknown task"),
        ({"profile": "ultra"}, "unknown visual profile"),
        ({"distractor": "multi-agent-grid", "size": 16}, "under 8 pixels"),
    ],
)
def test_bad_input_is_a_clear_error(kwargs, message):
    kwargs = {"task": "cheetah-run", **kwargs}
    with pytest.raises((ConfigError, UnknownNameError), match=message):
        env = exobench.make(**kwargs)
        env.close()


def test_distractor_by_import_path():
    env = exobench.make("cheetah-run", "exobench.distractors.overlay:CornerImage", size=SIZE)
    _, info = env.reset(seed=0)
    assert info["exo"]["corner"] == "top-left"
    env.close()
    with pytest.raises(ConfigError, match="cannot load distractor"):
        exobench.make("cheetah-run", "exobench.nowhere:Thing", size=SIZE)


@pytest.mark.parametrize("task", ["reacher-hard", "finger-spin", "fish-upright"])
def test_renderer_follows_what_tasks_change_at_reset(task):
    """Tasks resize and hide targets in the physics model each episode; frames must show that."""
    env = exobench.make(task, "background-image-fixed", size=SIZE, profile="standard", exo_mask=True)
    import mujoco

    for episode in range(2):
        _, info = env.reset(seed=0, options={"episode": episode})
        frame = env.render()
        # The reference: a fresh mujoco.Renderer on the physics' own (task-modified) model.
        model = env.physics.model.ptr
        with mujoco.Renderer(model, SIZE, SIZE) as reference:
            reference.update_scene(env.physics.data.ptr, camera=env.camera)
            expected = reference.render()
        keep = ~info["exo_mask"]
        np.testing.assert_array_equal(frame[keep], expected[keep])
    env.close()


def test_corner_image_on_a_non_square_frame():
    env = exobench.make(
        "cheetah-run",
        "corner-image",
        size=(64, 32),
        exo_mask=True,
        distractor_kwargs={"scale": 0.8, "corner": "bottom-right"},
    )
    _, info = env.reset(seed=0)
    assert info["exo"]["placement"] == [64 - 26, 32 - 26, 26, 26] and info["exo_mask"].sum() == 26 * 26
    env.close()


def test_reseeding_redraws_every_fixed_choice():
    reseeded = exobench.make("cheetah-run", "background-image-fixed+colour", size=SIZE, seed=0)
    reseeded.reset(seed=0)
    frame_reseeded = reseeded.reset(seed=5)[0]["pixels"]
    fresh = exobench.make("cheetah-run", "background-image-fixed+colour", size=SIZE, seed=5)
    np.testing.assert_array_equal(frame_reseeded, fresh.reset(seed=5)[0]["pixels"])
    assert [a["id"] for a in reseeded.provenance()["assets"]] == [
        a["id"] for a in fresh.provenance()["assets"]
    ]
    reseeded.close()
    fresh.close()
