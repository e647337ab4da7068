"""Pre-training a learner on a dataset, with checkpoints that make a stopped run resume."""

from __future__ import annotations

import math
import os
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch

from exobench.errors import ConfigError
from exobench.harness.learners.base import Learner

BATCH_KEYS_FLOAT = ("action", "reward", "discount", "state", "next_state", "action_seq")


def resolve_device(device: str) -> str:
    """``auto`` -> cuda when there is one, else cpu; a device that is not there -> ConfigError."""
    if device == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    if device.startswith("cuda") and not torch.cuda.is_available():
        raise ConfigError(f"device {device!r} is not available here (no CUDA); use --device cpu or auto")
    if device.startswith("cuda:"):
        index = device.split(":", 1)[1]
        if not index.isdigit() or int(index) >= torch.cuda.device_count():
            raise ConfigError(
                f"device {device!r}: this machine has {torch.cuda.device_count()} GPU(s), cuda:0.."
            )
    if device == "mps" and not torch.backends.mps.is_available():
        raise ConfigError("device 'mps' is not available here; use --device cpu or auto")
    try:
        torch.device(device)
    except RuntimeError as err:
        raise ConfigError(f"unknown device {device!r}: {err}") from None
    return device


def rng_state() -> dict[str, Any]:
    """Torch's CPU (and CUDA) generator states, for a checkpoint."""
    out: dict[str, Any] = {"torch_rng": torch.get_rng_state()}
    if torch.cuda.is_available() and torch.cuda.is_initialized():
        out["cuda_rng"] = torch.cuda.get_rng_state_all()
    return out


def restore_rng(state: dict[str, Any]) -> None:
    torch.set_rng_state(state["torch_rng"].cpu())
    if "cuda_rng" in state and torch.cuda.is_available():
        torch.cuda.set_rng_state_all([s.cpu() for s in state["cuda_rng"]])


def to_torch(batch: dict[str, np.ndarray], device: str) -> dict[str, torch.Tensor]:
    """A sampler batch as tensors: frames stay uint8, k int64, the rest float32."""
    out = {}
    for key, value in batch.items():
        tensor = torch.from_numpy(np.ascontiguousarray(value))
        if key in BATCH_KEYS_FLOAT:
            tensor = tensor.float()
        out[key] = tensor.to(device, non_blocking=True)
    return out


def save_atomic(obj: Any, path: Path) -> None:
    """``torch.save`` to a temporary name, then rename: a killed run never leaves half a checkpoint."""
    tmp = path.with_name(path.name + ".tmp")
    torch.save(obj, tmp)
    os.replace(tmp, path)


def pretrain(
    learner: Learner,
    dataset,
    steps: int,
    batch_size: int,
    seed: int,
    device: str = "cpu",
    frame_stack: int = 3,
    checkpoint: Path | None = None,
    checkpoint_every: int = 250,
    log_every: int = 25,
    progress: bool = True,
) -> list[dict[str, float]]:
    """Train ``learner`` for ``steps`` updates; return the loss curve (means over ``log_every`` steps).

    With ``checkpoint``, the model, optimiser, sampler and torch RNG states are saved
    every ``checkpoint_every`` steps (atomically) and a later call resumes from them,
    drawing the same batches an uninterrupted run would.
    """
    from tqdm.auto import tqdm

    torch.manual_seed(seed)
    learner.to(device).train()
    optimizer = learner.make_optimizer()
    sampler = dataset.sampler(
        batch_size=batch_size,
        frame_stack=frame_stack,
        max_k=learner.sample_k(),
        seed=seed,
        sequence="action_seq" in learner.needs,
    )
    curve: list[dict[str, float]] = []
    start_step = 0
    if checkpoint is not None and checkpoint.is_file():
        state = torch.load(checkpoint, map_location="cpu", weights_only=False)
        learner.load_state_dict(state["model"])
        optimizer.load_state_dict(state["optimizer"])
        sampler.rng.bit_generator.state = state["sampler_rng"]
        restore_rng(state)
        curve, start_step = state["curve"], int(state["step"])
    log_every = math.gcd(max(1, log_every), max(1, checkpoint_every))  # checkpoints fall on log points
    window: list[dict[str, float]] = []
    began = time.perf_counter()
    bar = tqdm(
        total=steps, initial=start_step, desc=f"pretrain {learner.name}", unit="step", disable=not progress
    )
    for step in range(start_step, steps):
        batch = to_torch(sampler.sample(), device)
        loss, metrics = learner.loss(batch)
        metrics = {**metrics, "loss": loss.item()}
        if not torch.isfinite(loss):
            raise FloatingPointError(f"{learner.name}: loss became {float(loss)} at step {step}")
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
        learner.after_update()
        window.append(metrics)
        bar.update(1)
        if len(window) == log_every or step == steps - 1:
            keys = sorted({k for m in window for k in m})
            point = {k: float(np.nanmean([m[k] for m in window if k in m])) for k in keys}
            point["step"] = step + 1
            curve.append(point)
            bar.set_postfix(loss=f"{point['loss']:.4f}")
            window = []
        if (
            checkpoint is not None
            and ((step + 1) % checkpoint_every == 0 or step == steps - 1)
            and not window
        ):
            save_atomic(
                {
                    "model": learner.state_dict(),
                    "optimizer": optimizer.state_dict(),
                    "sampler_rng": sampler.rng.bit_generator.state,
                    **rng_state(),
                    "curve": curve,
                    "step": step + 1,
                },
                checkpoint,
            )
    bar.close()
    if curve:
        curve[-1]["seconds"] = time.perf_counter() - began
    learner.eval()
    return curve
