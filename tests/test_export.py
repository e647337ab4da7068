"""Exports that other code reads: Minari (loaded by the real minari package) and V-D4RL's layout."""

from __future__ import annotations

import h5py
import numpy as np
import pytest
from conftest import tiny_dataset

import exobench.datasets as D
from exobench.datasets.export import export_minari, export_vd4rl


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    return tiny_dataset(tmp_path_factory.mktemp("export"), "medium-corner", "expert", episodes=3)


def test_minari_loads_it_losslessly(dataset, tmp_path, monkeypatch):
    minari = pytest.importorskip("minari")
    dataset_id = export_minari(dataset, tmp_path)
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path))
    loaded = minari.load_dataset(dataset_id)
    source = D.load(dataset)
    assert loaded.total_episodes == 3 and loaded.total_steps == source.num_steps
    assert loaded.storage.metadata["jpeg_encoding"] is False
    for episode, original in zip(loaded.iterate_episodes(), source.episodes(), strict=True):
        np.testing.assert_array_equal(episode.observations["pixels"], original["pixels"])
        np.testing.assert_array_equal(episode.observations["state"], original["state"])
        np.testing.assert_array_equal(episode.actions, original["actions"])
        np.testing.assert_array_equal(episode.rewards, original["rewards"])
        np.testing.assert_array_equal(episode.truncations, original["truncations"])
    ref = source.metadata["behaviour_policy"]["reference_returns"]
    score = minari.get_normalized_score(loaded, np.array([500.0]))[0]
    assert score == pytest.approx((500.0 - ref["random"]) / (ref["expert"] - ref["random"]))
    assert source.get_normalized_score([500.0])[0] == pytest.approx(100 * score)
    env = loaded.recover_environment()
    obs, _ = env.reset(seed=0)
    assert obs["pixels"].shape == (24, 24, 3)
    env.close()


def test_vd4rl_layout_round_trips(dataset, tmp_path):
    export_vd4rl(dataset, tmp_path, episodes_per_file=2)
    files = sorted(tmp_path.glob("*.hdf5"))
    assert len(files) == 2
    source = D.load(dataset)
    episodes = []
    for path in files:
        with h5py.File(path, "r") as f:
            assert set(f) == {"observation", "action", "reward", "discount", "step_type"}
            assert f["observation"].dtype == np.uint8 and f["observation"].compression == "gzip"
            data = {k: f[k][()] for k in f}
        starts = np.flatnonzero(data["step_type"] == 0)
        ends = np.flatnonzero(data["step_type"] == 2)
        for s, e in zip(starts, ends, strict=True):
            episodes.append({k: v[s : e + 1] for k, v in data.items()})
    assert len(episodes) == 3
    for got, original in zip(episodes, source.episodes(), strict=True):
        assert (
            len(got["observation"]) == len(original["actions"]) + 1
        )  # T+1 rows, V-D4RL's 501 at full length
        np.testing.assert_array_equal(got["observation"], original["pixels"].transpose(0, 3, 1, 2))
        np.testing.assert_array_equal(got["action"][0], 0)
        np.testing.assert_array_equal(got["action"][1:], original["actions"])
        np.testing.assert_array_equal(got["reward"][1:], original["rewards"])
        assert got["reward"][0] == 0 and (got["step_type"][1:-1] == 1).all()
