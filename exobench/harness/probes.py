"""Probes of what a frozen representation kept (the physics state) and ignored (the exogenous content).

* endogenous: R² of ridge and small-MLP regressions from phi to the state, fitted on
  some episodes and scored on held-out ones;
* exogenous: accuracy of predicting each exogenous label (background or corner image
  id, video id, the grid's controlled cell) from phi, against chance (the majority
  label's share of the test rows). Labels are per episode, so these probes fit on the
  first 80% of every episode and score on the last 20%; what identifies an episode other
  than its distractor can leak into them, so read them against the ``state`` learner,
  whose margin over chance measures that leak;
* invariance: cosine similarity of phi between the same physics state rendered with
  different exogenous content and between different states with the same content,
  computed exactly by re-rendering states (the paper's quantitative analysis).
"""

from __future__ import annotations

import json
import warnings
from typing import Any

import numpy as np

EXO_LABELS = {
    "asset_id": "exogenous asset (image or video id)",
    "controlled_cell": "grid cell of the controlled agent",
    "cell": "exogenous object's cell",
}
MAX_ROWS = 20_000
CLASSIFY_ROWS = 8_000


def _standardise(train: np.ndarray, test: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    mean, std = train.mean(0), train.std(0) + 1e-6
    return (train - mean) / std, (test - mean) / std


def _subsample(rng: np.random.Generator, *arrays: np.ndarray, limit: int = MAX_ROWS):
    n = len(arrays[0])
    if n <= limit:
        return arrays
    keep = np.sort(rng.choice(n, limit, replace=False))
    return tuple(a[keep] for a in arrays)


def episode_split(episode: np.ndarray, held_out: float = 0.2, seed: int = 0) -> np.ndarray:
    """True for test rows: a seeded random ``held_out`` share of the episodes (at least one).

    Random, not the last ones: medium-expert datasets put their expert episodes last, and
    medium-replay is in training order. With a single episode, the last ``held_out`` share
    of its rows.
    """
    episodes = np.unique(episode)
    if len(episodes) < 2:
        return within_episode_split(episode, held_out)
    n_test = max(1, round(len(episodes) * held_out))
    test = np.random.default_rng(seed).permutation(episodes)[:n_test]
    return np.isin(episode, test)


def within_episode_split(episode: np.ndarray, held_out: float = 0.2) -> np.ndarray:
    """True for the last ``held_out`` share of every episode's rows."""
    test = np.zeros(len(episode), bool)
    for e in np.unique(episode):
        rows = np.flatnonzero(episode == e)
        cut = round(len(rows) * (1 - held_out))
        test[rows[cut:]] = True
    return test


def _r2(y: np.ndarray, pred: np.ndarray) -> float:
    """Mean R² over target dimensions that vary in the test rows."""
    var = y.var(0)
    keep = var > 1e-10
    if not keep.any():
        return float("nan")
    r2 = 1.0 - ((y - pred) ** 2).mean(0)[keep] / var[keep]
    return float(np.mean(r2))


def endogenous_probe(
    features: np.ndarray, targets: np.ndarray, episode: np.ndarray, seed: int = 0, mlp: bool = True
) -> dict[str, Any]:
    """R² of phi -> targets (ridge, and a one-hidden-layer MLP), on held-out episodes."""
    from sklearn.linear_model import Ridge
    from sklearn.neural_network import MLPRegressor

    rng = np.random.default_rng(seed)
    test = episode_split(episode, seed=seed)
    x_tr, y_tr = _subsample(rng, features[~test], targets[~test])
    x_te, y_te = _subsample(rng, features[test], targets[test])
    x_tr, x_te = _standardise(x_tr, x_te)
    y_mean, y_std = y_tr.mean(0), y_tr.std(0) + 1e-8
    y_tr_n, y_te_n = (y_tr - y_mean) / y_std, (y_te - y_mean) / y_std
    ridge = Ridge(alpha=1.0).fit(x_tr, y_tr_n)
    out: dict[str, Any] = {
        "ridge_r2": _r2(y_te_n, ridge.predict(x_te)),
        "train_rows": len(x_tr),
        "test_rows": len(x_te),
        "targets": int(targets.shape[1]),
    }
    if mlp:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            net = MLPRegressor(
                hidden_layer_sizes=(256,), max_iter=200, early_stopping=True, random_state=seed
            )
            net.fit(x_tr, y_tr_n)
        out["mlp_r2"] = _r2(y_te_n, net.predict(x_te).reshape(y_te_n.shape))
    return out


def exogenous_probe(
    features: np.ndarray, labels: np.ndarray, episode: np.ndarray, seed: int = 0, mlp: bool = False
) -> dict[str, Any] | None:
    """Accuracy of phi -> an exogenous label (logistic regression), and chance; None with one label."""
    from sklearn.linear_model import LogisticRegression
    from sklearn.neural_network import MLPClassifier

    labels = np.asarray(labels).reshape(len(labels), -1)[:, 0]
    if len(np.unique(labels)) < 2:
        return None
    rng = np.random.default_rng(seed)
    test = within_episode_split(episode)
    x_tr, y_tr = _subsample(rng, features[~test], labels[~test])
    x_te, y_te = _subsample(rng, features[test], labels[test])
    x_tr, x_te = _standardise(x_tr, x_te)
    _values, counts = np.unique(y_te, return_counts=True)
    out: dict[str, Any] = {
        "classes": len(np.unique(labels)),
        "chance": float(counts.max() / counts.sum()),
        "test_rows": len(y_te),
    }
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if len(np.unique(y_tr)) < 2:
            out["accuracy"] = float(np.mean(y_te == y_tr[0]))
            return out
        clf = LogisticRegression(max_iter=300, random_state=seed).fit(x_tr, y_tr)
        out["accuracy"] = float(np.mean(clf.predict(x_te) == y_te))
        if mlp:
            net = MLPClassifier(
                hidden_layer_sizes=(256,), max_iter=200, early_stopping=True, random_state=seed
            )
            out["mlp_accuracy"] = float(np.mean(net.fit(x_tr, y_tr).predict(x_te) == y_te))
    return out


def classification_probe(
    features: np.ndarray, labels: np.ndarray, episode: np.ndarray, seed: int = 0, mlp: bool = True
) -> dict[str, Any]:
    """Accuracy of phi -> a per-step categorical label (positions), fitted and scored on different episodes.

    ``linear``: logistic regression; ``mlp``: one hidden layer of 256; ``accuracy``: the
    MLP's (the linear one's when ``mlp=False``); ``chance``: the majority label's share
    of the test rows, ``uniform_chance``: 1 / classes.
    """
    from sklearn.linear_model import LogisticRegression
    from sklearn.neural_network import MLPClassifier

    rng = np.random.default_rng(seed)
    test = episode_split(episode, seed=seed)
    x_tr, y_tr = _subsample(rng, features[~test], labels[~test], limit=CLASSIFY_ROWS)
    x_te, y_te = _subsample(rng, features[test], labels[test], limit=CLASSIFY_ROWS // 2)
    x_tr, x_te = _standardise(x_tr, x_te)
    _, counts = np.unique(y_te, return_counts=True)
    out: dict[str, Any] = {
        "classes": len(np.unique(labels)),
        "chance": float(counts.max() / counts.sum()),
        "uniform_chance": 1.0 / len(np.unique(labels)),
        "test_rows": len(y_te),
    }
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if len(np.unique(y_tr)) < 2:
            out["linear"] = out["accuracy"] = float(np.mean(y_te == y_tr[0]))
            return out
        clf = LogisticRegression(max_iter=300, random_state=seed).fit(x_tr, y_tr)
        out["linear"] = float(np.mean(clf.predict(x_te) == y_te))
        out["accuracy"] = out["linear"]
        if mlp:
            net = MLPClassifier(
                hidden_layer_sizes=(256,), max_iter=200, early_stopping=True, random_state=seed
            )
            out["mlp"] = float(np.mean(net.fit(x_tr, y_tr).predict(x_te) == y_te))
            out["accuracy"] = out["mlp"]
    return out


def exogenous_labels(dataset) -> dict[str, np.ndarray]:
    """The exogenous label arrays of a dataset (per observation), by key."""
    import h5py

    out: dict[str, list[np.ndarray]] = {}
    for shard in dataset.shards:
        with h5py.File(shard.path, "r") as f:
            for key in EXO_LABELS:
                if f"exo/{key}" in f:
                    ds = f[f"exo/{key}"]
                    values = ds[()]
                    if "table" in ds.attrs:  # codes are per shard: map to strings, re-code below
                        table = json.loads(ds.attrs["table"])
                        values = np.asarray([table[v] for v in values])
                    out.setdefault(key, []).append(values)
    labels = {}
    for key, parts in out.items():
        values = np.concatenate(parts)
        if values.dtype.kind in "USO":
            _, values = np.unique(values, return_inverse=True)
        labels[key] = values.astype(np.int64)
    return labels


def cosine_matrix(a: np.ndarray) -> np.ndarray:
    norm = a / (np.linalg.norm(a, axis=-1, keepdims=True) + 1e-8)
    return norm @ norm.T


def invariance_scores(features: np.ndarray) -> dict[str, float]:
    """``features[i, j]``: phi of physics state i rendered with exogenous content j.

    Features are centred by their mean over all (i, j) first, so a shared offset does
    not make everything look similar. ``same_state``: mean cosine between the contents
    of one state; ``same_exo``: mean cosine between the states of one content;
    ``gap = same_state - same_exo`` (> 0: phi groups by physics state, not by content).
    """
    n_states, n_contents, _ = features.shape
    centred = features - features.reshape(-1, features.shape[-1]).mean(0)
    off_c = ~np.eye(n_contents, dtype=bool)
    off_s = ~np.eye(n_states, dtype=bool)
    same_state = np.mean([cosine_matrix(centred[i])[off_c].mean() for i in range(n_states)])
    same_exo = np.mean([cosine_matrix(centred[:, j])[off_s].mean() for j in range(n_contents)])
    return {"same_state": float(same_state), "same_exo": float(same_exo), "gap": float(same_state - same_exo)}
