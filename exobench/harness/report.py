"""Results of many runs: a CSV, a markdown leaderboard and PNG plots."""

from __future__ import annotations

import csv
import json
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np


def collect(out: str | Path) -> list[dict[str, Any]]:
    """Every finished run's ``result.json`` under ``out/runs``."""
    return [json.loads(p.read_text()) for p in sorted(Path(out).glob("runs/*/*/seed*/result.json"))]


def flat_row(r: dict[str, Any]) -> dict[str, Any]:
    """One run as a flat CSV row."""
    ev = r.get("evaluation") or {}
    probes = r.get("probes") or {}
    endo = probes.get("endogenous") or {}
    row: dict[str, Any] = {
        "dataset": r["dataset"]["id"],
        "suite": r["dataset"].get("suite"),
        "task": r["dataset"].get("task"),
        "variant": r["dataset"].get("variant"),
        "quality": r["dataset"].get("quality"),
        "method": r["method"],
        "seed": r["seed"],
        "protocol": r["protocol"]["name"],
        "return": ev.get("mean"),
        "normalized": ev.get("normalized_mean"),
        "endo_state_r2": (endo.get("state") or {}).get("ridge_r2"),
        "endo_state_mlp_r2": (endo.get("state") or {}).get("mlp_r2"),
        "endo_physics_r2": (endo.get("physics") or {}).get("ridge_r2"),
    }
    for key, value in (probes.get("exogenous") or {}).items():
        row[f"exo_{key}_accuracy"] = value["accuracy"]
        row[f"exo_{key}_chance"] = value["chance"]
    inv = probes.get("invariance") or {}
    row.update({f"invariance_{k}": inv.get(k) for k in ("same_state", "same_exo", "gap")})
    row["seconds"] = sum((r.get("timings") or {}).values())
    return row


def write_csv(results: list[dict[str, Any]], path: Path) -> Path:
    rows = [flat_row(r) for r in results]
    columns: list[str] = []
    for row in rows:
        columns += [c for c in row if c not in columns]
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=columns)
        writer.writeheader()
        writer.writerows(rows)
    return path


def _mean_std(values: list[float | None]) -> tuple[float, float] | None:
    vals = [v for v in values if v is not None and np.isfinite(v)]
    return (float(np.mean(vals)), float(np.std(vals))) if vals else None


def _fmt(ms: tuple[float, float] | None, digits: int = 1) -> str:
    return "-" if ms is None else f"{ms[0]:.{digits}f} ± {ms[1]:.{digits}f}"


def exo_margin(row: dict[str, Any]) -> float | None:
    """Mean over exogenous labels of (accuracy - chance): 0 means the label was discarded."""
    margins = [
        row[k] - row[k.replace("_accuracy", "_chance")]
        for k in row
        if k.startswith("exo_") and k.endswith("_accuracy") and row[k] is not None
    ]
    return float(np.mean(margins)) if margins else None


def leaderboard(results: list[dict[str, Any]]) -> str:
    """Markdown: normalised scores per suite (datasets as columns), then the probes per method."""
    rows = [flat_row(r) for r in results]
    if not rows:
        return "no finished runs\n"
    lines = []
    by_suite: dict[tuple[str, str], list[dict]] = defaultdict(list)
    for row in rows:  # runs of different protocols are never averaged together
        by_suite[(row["suite"] or "?", row["protocol"])].append(row)
    for (suite, protocol), srows in sorted(by_suite.items()):
        datasets = sorted({r["dataset"] for r in srows})
        methods = sorted({r["method"] for r in srows})
        lines += [f"### {suite}, protocol {protocol}: normalised score (mean ± std over seeds)", ""]
        lines.append("| method | " + " | ".join(datasets) + " | mean |")
        lines.append("| --- |" + " ---: |" * (len(datasets) + 1))
        for m in methods:
            cells, means = [], []
            for d in datasets:
                ms = _mean_std([r["normalized"] for r in srows if r["method"] == m and r["dataset"] == d])
                cells.append(_fmt(ms))
                if ms:
                    means.append(ms[0])
            # A mean over only some datasets would not compare with the others' means.
            mean = (
                f"{np.mean(means):.1f}"
                if len(means) == len(datasets)
                else f"- ({len(means)}/{len(datasets)})"
            )
            lines.append(f"| {m} | " + " | ".join(cells) + f" | {mean} |")
        lines.append("")
    lines += ["### probes (mean over datasets, seeds and protocols)", ""]
    lines.append(
        "| method | state R² (ridge) | state R² (MLP) | exo accuracy − chance | invariance gap | runs |"
    )
    lines.append("| --- | ---: | ---: | ---: | ---: | ---: |")
    for m in sorted({r["method"] for r in rows}):
        mr = [r for r in rows if r["method"] == m]
        lines.append(
            f"| {m} | {_fmt(_mean_std([r['endo_state_r2'] for r in mr]), 3)} | "
            f"{_fmt(_mean_std([r['endo_state_mlp_r2'] for r in mr]), 3)} | "
            f"{_fmt(_mean_std([exo_margin(r) for r in mr]), 3)} | "
            f"{_fmt(_mean_std([r['invariance_gap'] for r in mr]), 3)} | {len(mr)} |"
        )
    lines.append("")
    return "\n".join(lines)


def plot(results: list[dict[str, Any]], out: Path) -> list[Path]:
    """``scores.png`` (normalised score per method and suite), ``probes.png``, ``curves.png``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [flat_row(r) for r in results]
    if not rows:
        return []
    methods = sorted({r["method"] for r in rows})
    suites = sorted({r["suite"] or "?" for r in rows})
    colours = plt.cm.tab20(np.linspace(0, 1, max(len(methods), 2)))
    written = []

    fig, ax = plt.subplots(figsize=(max(6, 1.2 * len(suites) * len(methods) / 3), 4))
    width = 0.8 / len(methods)
    for i, m in enumerate(methods):
        means, stds = [], []
        for s in suites:
            per_seed = defaultdict(list)
            for r in rows:
                if r["method"] == m and (r["suite"] or "?") == s and r["normalized"] is not None:
                    per_seed[r["seed"]].append(r["normalized"])
            seed_means = [np.mean(v) for v in per_seed.values()]
            means.append(np.mean(seed_means) if seed_means else np.nan)
            stds.append(np.std(seed_means) if seed_means else 0.0)
        x = np.arange(len(suites)) + (i - (len(methods) - 1) / 2) * width
        ax.bar(x, means, width, yerr=stds, label=m, color=colours[i], capsize=2)
    ax.set_xticks(np.arange(len(suites)), suites)
    ax.set_ylabel("normalised score")
    ax.set_title("TD3+BC on frozen representations (mean over datasets, std over seeds)")
    ax.axhline(0, color="k", lw=0.5)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    written.append(out / "scores.png")
    fig.savefig(written[-1], dpi=120)
    plt.close(fig)

    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
    panels = [
        ("state R² (ridge, held-out episodes)", lambda r: r["endo_state_r2"]),
        ("exogenous accuracy − chance", exo_margin),
        ("invariance gap (same state − same exo)", lambda r: r["invariance_gap"]),
    ]
    for ax, (title, get) in zip(axes, panels, strict=True):
        vals = [_mean_std([get(r) for r in rows if r["method"] == m]) for m in methods]
        ax.bar(
            range(len(methods)),
            [v[0] if v else np.nan for v in vals],
            yerr=[v[1] if v else 0 for v in vals],
            color=colours[: len(methods)],
            capsize=2,
        )
        ax.set_xticks(range(len(methods)), methods, rotation=60, ha="right", fontsize=7)
        ax.set_title(title, fontsize=9)
        ax.axhline(0, color="k", lw=0.5)
    fig.tight_layout()
    written.append(out / "probes.png")
    fig.savefig(written[-1], dpi=120)
    plt.close(fig)

    fig, axes = plt.subplots(1, 2, figsize=(11, 3.6))
    for i, m in enumerate(methods):
        runs = [r for r in results if r["method"] == m]
        for j, r in enumerate(runs):
            label = m if j == 0 else None
            pre = r["curves"].get("pretrain") or []
            if pre:
                loss = np.array([p["loss"] for p in pre])
                axes[0].plot(
                    [p["step"] for p in pre], loss / (abs(loss[0]) + 1e-12), color=colours[i], label=label
                )
            rl = [p for p in (r["curves"].get("offline_rl") or []) if "critic_loss" in p]
            if rl:
                axes[1].plot(
                    [p["step"] for p in rl], [p["critic_loss"] for p in rl], color=colours[i], label=label
                )
    axes[0].set_title("pre-training loss / first loss", fontsize=9)
    axes[1].set_title("TD3+BC critic loss", fontsize=9)
    axes[1].set_yscale("log")
    for ax in axes:
        ax.set_xlabel("step")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=6, ncol=2)
    fig.tight_layout()
    written.append(out / "curves.png")
    fig.savefig(written[-1], dpi=120)
    plt.close(fig)
    return written


def write_report(out: str | Path) -> dict[str, Path]:
    """Collect every run under ``out`` and write results.csv, leaderboard.md and the plots."""
    out = Path(out)
    results = collect(out)
    paths = {"csv": write_csv(results, out / "results.csv")}
    board = out / "leaderboard.md"
    board.write_text("# exobench evaluation\n\n" + leaderboard(results))
    paths["leaderboard"] = board
    for p in plot(results, out):
        paths[p.stem] = p
    return paths
