"""One evaluation run (method x dataset x seed), resumable, and the grid of them.

A run's folder ``<out>/runs/<dataset>/<method>/seed<k>/`` holds ``result.json`` (config,
versions, seeds, curves, scores, probes), ``run.log`` and the checkpoints that let a
stopped run resume (``pretrain.pt``, ``td3bc.pt``). A run whose ``result.json`` exists
is not redone.
"""

from __future__ import annotations

import json
import logging
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from exobench.datasets.loader import Dataset
from exobench.errors import ConfigError
from exobench.harness import probes
from exobench.harness.features import embed_dataset, episode_of_rows
from exobench.harness.learners import Learner, LearnerSpec, learners, make_learner
from exobench.harness.protocols import Protocol
from exobench.harness.rollout import rerender_features, run_episodes
from exobench.harness.td3bc import TD3BC, FeatureBatches, TD3BCConfig
from exobench.harness.training import pretrain, resolve_device, restore_rng, rng_state, save_atomic, to_torch

PROBE_ROWS = 40_000  # observations embedded for the probes when there is no offline RL
NEED_KEYS = {
    "obs": "observations/pixels",
    "next_obs": "observations/pixels",
    "action": "actions",
    "action_seq": "actions",
    "reward": "rewards",
    "state": "observations/state",
}


@dataclass(frozen=True)
class RunKey:
    method: str
    dataset: str  # a dataset folder
    seed: int

    def folder(self, out: Path, dataset_id: str) -> Path:
        safe = self.method.replace(":", "_").replace("/", "_")
        return out / "runs" / dataset_id / safe / f"seed{self.seed}"


def learner_spec(dataset: Dataset, protocol: Protocol) -> LearnerSpec:
    """The shapes a learner is built for, read from the dataset."""
    import h5py

    meta = dataset.metadata
    h, w = meta["frame_shape"][:2]
    with h5py.File(dataset.shards[0].path, "r") as f:
        action_dim = int(f["actions"].shape[1])
        state_dim = int(f["observations/state"].shape[1]) if "observations/state" in f else 0
    discrete = (meta.get("action_space") or {}).get("type") == "discrete"
    return LearnerSpec(
        obs_shape=(3 * protocol.frame_stack, int(h), int(w)),
        action_dim=action_dim,
        state_dim=state_dim,
        discrete=discrete,
        encoder=protocol.encoder,
        max_k=protocol.max_k,
        aug_pad=protocol.aug_pad,
    )


def check_dataset(dataset: Dataset, method: str) -> None:
    """ConfigError when the dataset lacks a field the learner (or the offline RL) reads."""
    import h5py

    cls = learners.get(method)
    needed = {NEED_KEYS[n] for n in cls.needs if n in NEED_KEYS} | {"actions", "observations/state"}
    if cls.uses_pixels:
        needed.add("observations/pixels")
    with h5py.File(dataset.shards[0].path, "r") as f:
        missing = sorted(k for k in needed if k not in f)
    if missing:
        raise ConfigError(
            f"dataset {dataset.path} has no {', '.join(missing)}, which learner {method!r} needs; "
            "regenerate it with `exobench generate` (or pick another method)"
        )


def has_environment(dataset: Dataset) -> bool:
    spec = dataset.metadata.get("spec") or {}
    return "variant" in spec and "gridworld" not in dataset.metadata


def _logger(folder: Path) -> logging.Logger:
    log = logging.getLogger(f"exobench.run.{folder}")
    if not log.handlers:
        handler = logging.FileHandler(folder / "run.log")
        handler.setFormatter(logging.Formatter("%(asctime)s %(message)s"))
        log.addHandler(handler)
        log.setLevel(logging.INFO)
        log.propagate = False
    return log


def train_td3bc(
    agent: TD3BC,
    sample,
    steps: int,
    checkpoint: Path,
    rng_holder,
    every: int,
    progress: bool,
    desc: str,
) -> list[dict[str, float]]:
    """TD3+BC updates with atomic checkpoints (agent, batch RNG, curve); resumes from ``checkpoint``."""
    from tqdm.auto import tqdm

    curve: list[dict[str, float]] = []
    start = 0
    if checkpoint.is_file():
        state = torch.load(checkpoint, map_location="cpu", weights_only=False)
        agent.load_state_dict(state["agent"])
        rng_holder.bit_generator.state = state["rng"]
        restore_rng(state)
        curve, start = state["curve"], int(state["step"])
    window: list[dict[str, float]] = []
    log_every = max(1, min(250, steps // 20))
    bar = tqdm(total=steps, initial=start, desc=desc, unit="step", disable=not progress)
    for step in range(start, steps):
        window.append(agent.update(sample()))
        bar.update(1)
        if len(window) == log_every or step == steps - 1:
            keys = {k for m in window for k in m}
            point = {k: float(np.mean([m[k] for m in window if k in m])) for k in sorted(keys)}
            point["step"] = step + 1
            curve.append(point)
            window = []
            if (step + 1) % every < log_every or step == steps - 1:
                save_atomic(
                    {
                        "agent": agent.state_dict(),
                        "rng": rng_holder.bit_generator.state,
                        **rng_state(),
                        "curve": curve,
                        "step": step + 1,
                    },
                    checkpoint,
                )
    bar.close()
    return curve


def run_one(
    key: RunKey,
    protocol: Protocol,
    out: Path,
    device: str = "cpu",
    progress: bool = True,
    overwrite: bool = False,
) -> dict[str, Any]:
    """Pre-train, freeze, embed, TD3+BC, evaluate and probe; write and return ``result.json``."""
    from exobench.envs.env import versions

    device = resolve_device(device)
    dataset = Dataset(key.dataset)
    dataset_id = dataset.metadata["dataset_id"]
    folder = key.folder(Path(out), dataset_id)
    result_path = folder / "result.json"
    config_path = folder / "config.json"
    config_now = {
        "method": key.method,
        "dataset": dataset_id,
        "dataset_spec": dataset.metadata.get("spec"),  # the id leaves out size, episodes, seed: the spec not
        "seed": key.seed,
        "protocol": protocol.to_dict(),
    }
    if overwrite and folder.is_dir():
        for stale in ("result.json", "pretrain.pt", "td3bc.pt", "config.json"):
            (folder / stale).unlink(missing_ok=True)
    if config_path.is_file():
        before = json.loads(config_path.read_text())
        now = json.loads(json.dumps(config_now))
        if "dataset_spec" not in before:  # folders written before the spec was recorded
            now.pop("dataset_spec")
        if before != now:
            raise ConfigError(
                f"{folder} holds a run of {key.method} with protocol {before['protocol']['name']!r}"
                " and other settings; pick another --out, or pass --overwrite to redo it"
            )
    if result_path.is_file():
        return json.loads(result_path.read_text())
    folder.mkdir(parents=True, exist_ok=True)
    config_path.write_text(json.dumps(config_now, indent=2))
    log = _logger(folder)
    check_dataset(dataset, key.method)
    log.info(
        "run %s on %s, seed %d, protocol %s, device %s",
        key.method,
        dataset_id,
        key.seed,
        protocol.name,
        device,
    )
    timings: dict[str, float] = {}
    torch.manual_seed(key.seed)
    np.random.seed(key.seed % 2**32)
    spec = learner_spec(dataset, protocol)
    learner: Learner = make_learner(key.method, spec).to(device)

    t0 = time.perf_counter()
    pretrain_curve: list[dict[str, float]] = []
    if learner.pretrains:
        pretrain_curve = pretrain(
            learner,
            dataset,
            protocol.pretrain_steps,
            protocol.batch_size,
            key.seed,
            device,
            protocol.frame_stack,
            checkpoint=folder / "pretrain.pt",
            checkpoint_every=protocol.checkpoint_every,
            progress=progress,
        )
        if pretrain_curve:
            log.info(
                "pre-trained %d steps, final loss %.4f", protocol.pretrain_steps, pretrain_curve[-1]["loss"]
            )
    timings["pretrain_s"] = time.perf_counter() - t0
    learner.eval()

    rl_possible = has_environment(dataset) and not spec.discrete
    config = TD3BCConfig(batch_size=protocol.td3bc_batch)
    agent: TD3BC | None = None
    rl_curve: list[dict[str, float]] = []
    t0 = time.perf_counter()
    if learner.end_to_end:
        if not rl_possible:
            raise ConfigError(f"{key.method} trains through offline RL, which {dataset_id} cannot run")
        sampler = dataset.sampler(protocol.end_to_end_batch, protocol.frame_stack, 1, key.seed)
        agent = TD3BC(
            learner.encoder.feature_dim,
            spec.action_dim,
            TD3BCConfig(batch_size=protocol.end_to_end_batch),
            device,
            encoder=learner.encoder,
            aug_pad=spec.aug_pad,
        )
        rl_curve = train_td3bc(
            agent,
            lambda: to_torch(sampler.sample(), device),
            protocol.end_to_end_steps,
            folder / "td3bc.pt",
            sampler.rng,
            protocol.checkpoint_every,
            progress,
            f"drq+bc {dataset_id}",
        )
        learner.eval()
    timings["end_to_end_s"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    # Offline RL needs every row; the probes alone need a sample (they fit on at most 20k rows).
    rows = None
    if not rl_possible and dataset.num_observations > PROBE_ROWS:
        rows = np.sort(
            np.random.default_rng(key.seed).choice(dataset.num_observations, PROBE_ROWS, replace=False)
        )
    features = embed_dataset(
        learner,
        dataset,
        protocol.frame_stack,
        device=device,
        augmented_copies=protocol.augmented_copies,
        seed=key.seed,
        progress=progress,
        rows=rows,
    )
    timings["embed_s"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    if rl_possible and agent is None:
        batches = FeatureBatches(dataset, features, key.seed, protocol.td3bc_batch, device)
        agent = TD3BC(learner.feature_dim, spec.action_dim, config, device)
        agent.set_normalisation(features[0].mean(0), features[0].std(0) + 1e-3)
        rl_curve = train_td3bc(
            agent,
            batches.sample,
            protocol.td3bc_steps,
            folder / "td3bc.pt",
            batches.rng,
            protocol.checkpoint_every,
            progress,
            f"td3+bc {key.method}",
        )
    timings["td3bc_s"] = time.perf_counter() - t0

    evaluation: dict[str, Any] | None = None
    t0 = time.perf_counter()
    if agent is not None:

        def act(pixels: np.ndarray, state: np.ndarray) -> np.ndarray:
            obs = torch.from_numpy(pixels[None]).to(device)
            st = torch.from_numpy(np.asarray(state, np.float32)[None]).to(device)
            x = obs if learner.end_to_end else learner.represent(obs, st)
            return agent.act(x)[0]

        returns = run_episodes(
            act, dataset.metadata, protocol.eval_episodes, key.seed, protocol.frame_stack, progress
        )
        evaluation = {"returns": returns, "mean": float(np.mean(returns)), "std": float(np.std(returns))}
        try:
            scores = dataset.get_normalized_score(returns)
            evaluation.update(normalized=scores.tolist(), normalized_mean=float(np.mean(scores)))
        except ConfigError:
            evaluation.update(normalized=None, normalized_mean=None)
        log.info("evaluation return %.1f (normalised %s)", evaluation["mean"], evaluation["normalized_mean"])
    timings["evaluate_s"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    probe_results = run_probes(learner, dataset, features[0], protocol, key.seed, device, rows)
    timings["probes_s"] = time.perf_counter() - t0
    log.info("probes %s", json.dumps(probe_results)[:500])

    result = {
        "method": key.method,
        "learner": {
            "class": f"{type(learner).__module__}:{type(learner).__qualname__}",
            "reference": learner.reference,
            "summary": ((type(learner).__doc__ or "").strip().splitlines() or [""])[0],
            "feature_dim": learner.feature_dim,
            "pretrains": learner.pretrains,
        },
        "dataset": {
            "id": dataset_id,
            "path": str(Path(key.dataset).resolve()),
            "suite": dataset.metadata.get("suite"),
            "task": dataset.metadata.get("task"),
            "variant": dataset.metadata.get("variant"),
            "quality": dataset.metadata.get("quality"),
            "steps": dataset.num_steps,
            "frame_shape": dataset.metadata.get("frame_shape"),
            "behaviour_return": dataset.metadata.get("return"),
        },
        "seed": key.seed,
        "protocol": protocol.to_dict(),
        "td3bc": (
            {**config.to_dict(), "batch_size": protocol.end_to_end_batch, "steps": protocol.end_to_end_steps}
            if learner.end_to_end
            else {**config.to_dict(), "steps": protocol.td3bc_steps}
        )
        if rl_possible
        else None,
        "device": device,
        "torch_threads": torch.get_num_threads(),
        "versions": versions(),
        "timings": timings,
        "curves": {"pretrain": pretrain_curve, "offline_rl": rl_curve},
        "evaluation": evaluation,
        "probes": probe_results,
    }
    tmp = result_path.with_name("result.json.tmp")
    tmp.write_text(json.dumps(result, indent=2, default=float))
    tmp.replace(result_path)
    return result


def run_probes(
    learner: Learner,
    dataset: Dataset,
    features: np.ndarray,
    protocol: Protocol,
    seed: int,
    device: str,
    rows: np.ndarray | None = None,
) -> dict[str, Any]:
    """Endogenous R², exogenous accuracy against chance, and (with an environment) invariance.

    ``features[j]`` is observation ``rows[j]`` (every observation when ``rows`` is None).
    """
    pick = slice(None) if rows is None else rows
    episode = episode_of_rows(dataset)[pick]
    state = dataset._gather("observations/state").astype(np.float64)[pick]
    physics = np.concatenate([dataset._gather("physics/qpos"), dataset._gather("physics/qvel")], axis=1)[pick]
    out: dict[str, Any] = {"endogenous": {}, "exogenous": {}, "invariance": None}
    if "gridworld" in dataset.metadata:  # positions are the probes that matter; the rest would repeat them
        from exobench.gridworld.labels import position_labels

        out["endogenous"]["state"] = probes.endogenous_probe(features, state, episode, seed, mlp=False)
        out["positions"] = {
            name: probes.classification_probe(features, labels[pick], episode, seed, protocol.probe_mlp)
            for name, labels in position_labels(dataset).items()
        }
        return out
    out["endogenous"]["state"] = probes.endogenous_probe(features, state, episode, seed, protocol.probe_mlp)
    out["endogenous"]["physics"] = probes.endogenous_probe(
        features, physics, episode, seed, protocol.probe_mlp
    )
    for name, labels in probes.exogenous_labels(dataset).items():
        scored = probes.exogenous_probe(features, labels[pick], episode, seed, protocol.probe_mlp)
        if scored is not None:
            out["exogenous"][name] = scored
    if has_environment(dataset) and protocol.probe_states > 1 and protocol.probe_contents > 1:
        rendered = rerender_features(
            learner.represent,
            dataset,
            protocol.probe_states,
            protocol.probe_contents,
            seed,
            protocol.frame_stack,
            device,
        )
        if rendered is not None:
            out["invariance"] = probes.invariance_scores(rendered)
    return out
