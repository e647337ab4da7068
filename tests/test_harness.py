"""The evaluation harness on tiny real datasets: learners, TD3+BC, evaluation episodes, probes, resume."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from conftest import PAPER_METHODS, tiny_dataset

from exobench.datasets import load
from exobench.harness import get_protocol, learner_names, make_learner
from exobench.harness import probes as P
from exobench.harness.features import embed_dataset
from exobench.harness.learners import learners
from exobench.harness.rollout import make_eval_env, rerender_features, run_episodes
from exobench.harness.runner import RunKey, learner_spec, run_one
from exobench.harness.td3bc import TD3BC, TD3BCConfig
from exobench.harness.training import pretrain, resolve_device, to_torch

TEST = get_protocol("test")
PRETRAINING = [n for n in learner_names() if learners.get(n).pretrains]


@pytest.fixture(scope="module")
def corner(tmp_path_factory):
    """medium-corner, expert: 4 episodes of 40 steps at 24x24, a new corner image each episode."""
    return tiny_dataset(tmp_path_factory.mktemp("harness"), "medium-corner", "expert", episodes=4)


@pytest.fixture(scope="module")
def corner_ds(corner):
    return load(corner)


def test_registry_has_the_paper_methods():
    for name in PAPER_METHODS:
        assert name in learner_names()
        assert learners.get(name).__doc__.strip(), f"{name} needs a docstring naming its paper"


@pytest.mark.parametrize("name", PRETRAINING)
def test_learner_loss_is_finite_and_decreases(name, corner_ds):
    torch.manual_seed(0)
    spec = learner_spec(corner_ds, TEST)
    spec = type(spec)(**{**spec.__dict__, "aug_pad": 0, "lr": 1e-3})
    learner = make_learner(name, spec)
    sampler = corner_ds.sampler(16, 3, learner.sample_k(), 0, sequence="action_seq" in learner.needs)
    batch = to_torch(sampler.sample(), "cpu")
    optimizer = learner.make_optimizer()
    losses = []
    for _ in range(25):  # a fixed batch: the objective must go down
        loss, metrics = learner.loss(batch)
        assert torch.isfinite(loss) and all(np.isfinite(v) for v in metrics.values() if v == v)
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        learner.after_update()
        losses.append(loss.item())
    assert np.mean(losses[-3:]) < np.mean(losses[:3]), losses
    feats = learner.eval().represent(batch["obs"], batch["state"])
    assert feats.shape == (16, learner.feature_dim) and torch.isfinite(feats).all()


def test_pretrain_resumes_to_the_same_weights(corner_ds, tmp_path):
    spec = learner_spec(corner_ds, TEST)

    def fresh():
        torch.manual_seed(0)
        return make_learner("acro", spec)

    straight = fresh()
    curve = pretrain(
        straight,
        corner_ds,
        6,
        8,
        seed=3,
        progress=False,
        checkpoint=tmp_path / "a.pt",
        checkpoint_every=3,
        log_every=3,
    )
    assert [p["step"] for p in curve] == [3, 6] and all(np.isfinite(p["loss"]) for p in curve)
    stopped = fresh()
    pretrain(
        stopped, corner_ds, 3, 8, seed=3, progress=False, checkpoint=tmp_path / "b.pt", checkpoint_every=3
    )
    resumed = fresh()
    pretrain(
        resumed, corner_ds, 6, 8, seed=3, progress=False, checkpoint=tmp_path / "b.pt", checkpoint_every=3
    )
    for (k, a), b in zip(straight.state_dict().items(), resumed.state_dict().values(), strict=True):
        assert torch.equal(a, b), k


def test_td3bc_fits_the_critic_and_clones_the_data():
    torch.manual_seed(0)
    agent = TD3BC(8, 2, TD3BCConfig(batch_size=64, alpha=0.1))
    feats = torch.randn(64, 8)
    # One-step episodes (discount 0) with reward 1: Q must become 1; the BC term pulls pi to 0.5.
    batch = {
        "obs": feats,
        "next_obs": feats,
        "action": torch.full((64, 2), 0.5),
        "reward": torch.ones(64),
        "discount": torch.zeros(64),
    }
    first = agent.update(batch)
    for _ in range(400):
        out = agent.update(batch)
    assert out["critic_loss"] < first["critic_loss"] / 10
    assert out["q"] == pytest.approx(1.0, abs=0.1)
    assert np.abs(agent.act(feats) - 0.5).mean() < 0.1


def test_evaluation_episode_in_the_distracted_env_with_eval_assets(corner_ds):
    env = make_eval_env(corner_ds.metadata, seed=0)
    assert env.split == "eval" and env.distractor.kind == "corner-image"
    train = {a["id"] for a in corner_ds.metadata["assets"]}
    env.reset()
    assert not {r.id for r in env.distractor.used_assets.values()} & train
    env.close()
    seen = []

    def act(pixels, state):
        seen.append(pixels.shape)
        return np.zeros(1, np.float32)

    returns = run_episodes(act, corner_ds.metadata, episodes=1, seed=0)
    assert len(returns) == 1 and np.isfinite(returns[0])
    assert seen[0] == (9, 24, 24) and len(seen) == 40


def test_probe_functions_on_known_answers():
    rng = np.random.default_rng(0)
    episode = np.repeat(np.arange(10), 200)
    target = rng.normal(size=(2000, 3))
    informative = np.concatenate([target, rng.normal(size=(2000, 5))], 1)
    assert P.endogenous_probe(informative, target, episode, mlp=False)["ridge_r2"] > 0.99
    assert P.endogenous_probe(rng.normal(size=(2000, 8)), target, episode, mlp=False)["ridge_r2"] < 0.05
    labels = np.repeat(rng.integers(0, 4, 10), 200)  # one label per episode, as exogenous labels are
    onehot = np.eye(4)[labels] + 0.1 * rng.normal(size=(2000, 4))
    kept = P.exogenous_probe(onehot, labels, episode)
    noise = P.exogenous_probe(rng.normal(size=(2000, 4)), labels, episode)
    assert kept["accuracy"] > 0.99
    assert noise["accuracy"] < noise["chance"] + 0.15
    assert P.exogenous_probe(onehot, np.zeros(2000), episode) is None  # one label: nothing to probe
    same = np.repeat(rng.normal(size=(5, 1, 6)), 4, axis=1)  # phi depends on the state only
    assert P.invariance_scores(same)["same_state"] == pytest.approx(1.0)
    assert P.invariance_scores(same)["gap"] > 0.5


def test_state_learner_probes_near_one_and_exact_invariance(corner_ds):
    state = make_learner("state", learner_spec(corner_ds, TEST))
    feats = embed_dataset(state, corner_ds)[0]
    episode = np.searchsorted(corner_ds.obs_offsets, np.arange(len(feats)), side="right") - 1
    target = corner_ds._gather("observations/state")
    assert P.endogenous_probe(feats, target, episode, mlp=False)["ridge_r2"] > 0.95
    rendered = rerender_features(state.represent, corner_ds, n_states=3, n_contents=2, seed=0)
    scores = P.invariance_scores(rendered)
    assert scores["same_state"] == pytest.approx(1.0, abs=1e-5) and scores["gap"] > 0


def test_random_encoder_sees_the_corner_image(corner_ds):
    torch.manual_seed(0)
    random = make_learner("random", learner_spec(corner_ds, TEST))
    rendered = rerender_features(random.represent, corner_ds, n_states=3, n_contents=3, seed=0)
    assert rendered.shape == (3, 3, random.feature_dim)
    assert P.invariance_scores(rendered)["same_state"] < 0.999  # a new corner image changes phi


def test_run_one_writes_a_complete_result_and_resumes(corner, tmp_path):
    key = RunKey("acro", str(corner), 0)
    result = run_one(key, TEST, tmp_path, progress=False)
    path = key.folder(tmp_path, result["dataset"]["id"]) / "result.json"
    assert json.loads(path.read_text())["method"] == "acro"
    for field in ("protocol", "versions", "seed", "curves", "evaluation", "probes", "timings", "td3bc"):
        assert result[field] is not None, field
    assert len(result["curves"]["pretrain"]) >= 1 and len(result["curves"]["offline_rl"]) >= 1
    ev = result["evaluation"]
    assert len(ev["returns"]) == TEST.eval_episodes and ev["normalized_mean"] is not None
    assert "asset_id" in result["probes"]["exogenous"] and result["probes"]["invariance"] is not None
    mtime = path.stat().st_mtime_ns
    assert run_one(key, TEST, tmp_path, progress=False) == result and path.stat().st_mtime_ns == mtime


def test_drq_trains_its_encoder_through_the_critic(corner, tmp_path):
    result = run_one(RunKey("drq", str(corner), 0), TEST, tmp_path, progress=False)
    assert result["curves"]["pretrain"] == [] and len(result["curves"]["offline_rl"]) >= 1
    assert np.isfinite(result["evaluation"]["mean"])


def test_resolve_device():
    assert resolve_device("cpu") == "cpu"
    assert resolve_device("auto") in ("cpu", "cuda")
    if not torch.cuda.is_available():
        with pytest.raises(Exception, match="not available"):
            resolve_device("cuda")


def test_exogenous_probe_sees_the_corner_only_where_it_is_drawn(corner, corner_ds, tmp_path):
    """The same trajectories rendered clean and with corner images; labels: each episode's corner image."""
    clean = load(tiny_dataset(tmp_path, "easy-clean", "expert", episodes=4))
    assert np.array_equal(clean._gather("physics/qpos"), corner_ds._gather("physics/qpos"))
    labels = P.exogenous_labels(corner_ds)["asset_id"]
    episode = np.searchsorted(corner_ds.obs_offsets, np.arange(len(labels)), side="right") - 1
    torch.manual_seed(0)
    random = make_learner("random", learner_spec(corner_ds, TEST))
    drawn = P.exogenous_probe(embed_dataset(random, corner_ds)[0], labels, episode)
    absent = P.exogenous_probe(embed_dataset(random, clean)[0], labels, episode)
    assert drawn["accuracy"] > 0.9
    assert absent["accuracy"] <= absent["chance"] + 0.25 < drawn["accuracy"]


def test_a_run_folder_from_another_protocol_is_refused(corner, tmp_path):
    key = RunKey("state", str(corner), 0)
    run_one(key, TEST, tmp_path, progress=False)
    other = TEST.with_overrides(td3bc_steps=TEST.td3bc_steps + 1)
    with pytest.raises(Exception, match="--overwrite"):
        run_one(key, other, tmp_path, progress=False)
    assert run_one(key, other, tmp_path, progress=False, overwrite=True)["protocol"]["td3bc_steps"] == 21


def test_embedding_some_rows_equals_those_rows_of_the_full_embedding(corner_ds):
    torch.manual_seed(0)
    random = make_learner("random", learner_spec(corner_ds, TEST))
    rows = np.array([0, 5, 41, 42, 163])
    full = embed_dataset(random, corner_ds)[0]
    np.testing.assert_allclose(
        embed_dataset(random, corner_ds, rows=rows, batch_size=2)[0], full[rows], atol=1e-5
    )
