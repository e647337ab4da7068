"""Camera and colour shift: bounded, seeded, fixed or per episode, dynamic, composable."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SIZE, CleanRenderer, run_episode

import exobench
from exobench.distractors.shift import DIFFICULTIES
from exobench.errors import ConfigError

CAMERA_KEYS = ("camera_elevation", "camera_azimuth", "camera_roll", "camera_zoom")


def _make(kind="none+camera+colour", task="walker-walk", **params):
    return exobench.make(task, kind, size=SIZE, exo_mask=True, distractor_kwargs=params)


@pytest.mark.parametrize("difficulty", list(DIFFICULTIES))
def test_presets_change_frames_by_a_bounded_amount(difficulty):
    scale = DIFFICULTIES[difficulty]
    clean = CleanRenderer("walker-walk", SIZE)
    env = _make(difficulty=difficulty, mode="episode")
    diffs = []
    for episode in range(4):
        frames, infos = run_episode(env, steps=1, episode=episode)
        exo = infos[0]["exo"]
        assert abs(exo["camera_elevation"]) <= np.pi / 2 * scale + 1e-9
        assert (
            abs(exo["camera_azimuth"]) <= np.pi / 2 * scale and abs(exo["camera_roll"]) <= np.pi / 2 * scale
        )
        assert 1 - 0.5 * scale <= exo["camera_zoom"] <= 1 + 1.5 * scale
        assert np.abs(exo["colour_offsets"]).max() <= scale + 1e-6
        diffs.append(np.abs(frames[0].astype(int) - clean(infos[0]["physics"]).astype(int)).mean())
    assert min(diffs) > 0  # every episode's frames are shifted
    env.close()
    clean.close()


def test_bigger_scale_shifts_more():
    clean = CleanRenderer("walker-walk", SIZE)

    def mean_diff(difficulty):
        env = _make("none+colour", difficulty=difficulty, mode="episode")
        out = []
        for episode in range(4):
            frames, infos = run_episode(env, steps=0, episode=episode)
            out.append(np.abs(frames[0].astype(int) - clean(infos[0]["physics"]).astype(int)).mean())
        env.close()
        return np.mean(out)

    assert mean_diff("easy") < mean_diff("hard")
    clean.close()


def test_fixed_mode_keeps_one_setting_episode_mode_draws_new():
    fixed = _make(difficulty="medium", mode="fixed")
    per_episode = _make(difficulty="medium", mode="episode")
    fixed.reset(seed=0)
    per_episode.reset(seed=0)
    f = [fixed.reset()[1]["exo"] for _ in range(3)]
    e = [per_episode.reset()[1]["exo"] for _ in range(3)]
    assert len({x["camera_azimuth"] for x in f}) == 1
    assert all(np.array_equal(f[0]["colour_offsets"], x["colour_offsets"]) for x in f)
    assert len({x["camera_azimuth"] for x in e}) == 3
    fixed.close()
    per_episode.close()


def test_same_seed_same_frames_and_dynamic_drift():
    a = _make(difficulty="hard", mode="episode", dynamic=True)
    b = _make(difficulty="hard", mode="episode", dynamic=True)
    fa, ia = run_episode(a, steps=5, seed=3)
    fb, _ = run_episode(b, steps=5, seed=3)
    for x, y in zip(fa, fb, strict=True):
        np.testing.assert_array_equal(x, y)
    azimuths = [i["exo"]["camera_azimuth"] for i in ia]
    assert len(set(azimuths)) > 1  # the camera moves within the episode
    colours = [i["exo"]["colour_offsets"] for i in ia]
    assert not np.array_equal(colours[0], colours[-1])
    scale = DIFFICULTIES["hard"]
    assert all(abs(z) <= np.pi / 2 * scale for z in azimuths)
    a.close()
    b.close()


def test_composes_with_a_background_and_keeps_physics_exact():
    env = _make("background-video-episode+camera+colour", task="cheetah-run", difficulty="easy")
    plain = exobench.make("cheetah-run", "none", size=SIZE)
    _, infos = run_episode(env, steps=3)
    _, plain_infos = run_episode(plain, steps=3)
    for x, y in zip(infos, plain_infos, strict=True):
        np.testing.assert_array_equal(x["physics"]["qpos"], y["physics"]["qpos"])
    assert infos[-1]["exo"]["asset_id"].startswith("embedded-video/")
    assert 0 < infos[-1]["exo_mask"].mean() < 1
    meta = env.provenance()
    assert meta["distractor"]["endogenous_pixels_exact"] is False
    assert meta["distractor"]["params"]["camera"]["difficulty"] == "easy"
    env.close()
    plain.close()


def test_shift_variants_are_registered():
    import gymnasium as gym

    env = gym.make("exobench/cheetah-run-shift-hard-v0", size=SIZE)
    _, info = env.reset(seed=0)
    assert "camera_zoom" in info["exo"] and info["exo"]["asset_id"]
    env.close()


@pytest.mark.parametrize(
    ("kind", "params", "message"),
    [
        ("none+camera", {"difficulty": "extreme"}, "unknown difficulty 'extreme'"),
        ("none+camera", {"mode": "sometimes"}, "mode must be one of"),
        ("none+colour", {"scale": 2}, "scale must lie in"),
        ("camera", {}, "changes how a frame-producing kind draws"),
        ("none+corner-image", {}, "only camera and colour"),
    ],
)
def test_bad_shift_input(kind, params, message):
    with pytest.raises(ConfigError, match=message):
        exobench.make("cheetah-run", kind, size=SIZE, distractor_kwargs=params)
