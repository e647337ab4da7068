"""The paper's gridworld probe table: train learners on push/pull datasets, probe agent, block, exo cells."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from exobench.errors import ConfigError
from exobench.gridworld.dataset import GridworldSpec, generate_gridworld

# The paper's appendix table (ACRO), in percent: agent, block, exogenous.
PAPER_ACRO = {
    ("push", 4): (100.00, 100.00, 6.24),
    ("push", 8): (94.53, 99.61, 1.62),
    ("pull", 4): (100.00, 100.00, 6.22),
    ("pull", 8): (100.00, 100.00, 1.57),
}


def ensure_dataset(
    task: str, size: int, samples: int, seed: int, root: Path, episode_length: int = 100, cell_px: int = 4
) -> Path:
    """The dataset for (task, size) under ``root``, generated when missing; refused when it differs."""
    spec = GridworldSpec(task, size, samples, seed, episode_length, cell_px)
    folder = root / spec.id
    meta = folder / "metadata.json"
    if meta.is_file():
        have = json.loads(meta.read_text()).get("spec", {})
        want = {"samples": samples, "seed": seed, "episode_length": episode_length, "cell_px": cell_px}
        differs = {k: (have.get(k), v) for k, v in want.items() if have.get(k) != v}
        if differs:
            detail = ", ".join(f"{k} {a} (asked {b})" for k, (a, b) in differs.items())
            raise ConfigError(
                f"{folder} exists with {detail}; pass another --root or delete it to regenerate"
            )
        return folder
    return generate_gridworld(task, size, samples, seed, root, episode_length, cell_px, overwrite=True)


def table_rows(results: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per (task, size, method): probe accuracies in percent, mean and std over seeds."""
    groups: dict[tuple, list[dict]] = {}
    for r in results:
        grid = r["dataset"]["gridworld"]
        groups.setdefault((grid["task"], grid["size"], r["method"]), []).append(r["probes"]["positions"])
    rows = []
    for (task, size, method), runs in sorted(groups.items()):
        row: dict[str, Any] = {"task": task, "size": size, "method": method, "seeds": len(runs)}
        for label in ("agent", "block", "exogenous"):
            acc = [100 * p[label]["accuracy"] for p in runs]
            row[label] = float(np.mean(acc))
            row[f"{label}_std"] = float(np.std(acc))
            row[f"{label}_linear"] = float(np.mean([100 * p[label]["linear"] for p in runs]))
        row["exogenous_chance"] = 100.0 / size**2
        paper = PAPER_ACRO.get((task, size)) if method == "acro" else None
        row["paper"] = list(paper) if paper else None
        rows.append(row)
    return rows


def table_markdown(rows: list[dict[str, Any]]) -> str:
    lines = [
        "| task | size | method | agent | block | exogenous | exo chance | paper (ACRO) |",
        "| --- | --- | --- | ---: | ---: | ---: | ---: | --- |",
    ]
    for r in rows:
        paper = " / ".join(f"{v:.2f}" for v in r["paper"]) if r["paper"] else ""
        cells = [
            f"{r[k]:.2f}" + (f" ± {r[k + '_std']:.2f}" if r["seeds"] > 1 else "")
            for k in ("agent", "block", "exogenous")
        ]
        lines.append(
            f"| {r['task']} | {r['size']}x{r['size']} | {r['method']} | "
            + " | ".join(cells)
            + f" | {r['exogenous_chance']:.2f} | {paper} |"
        )
    return "\n".join(lines) + "\n"


def plot_table(rows: list[dict[str, Any]], path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    settings = sorted({(r["task"], r["size"]) for r in rows})
    methods = sorted({r["method"] for r in rows})
    fig, axes = plt.subplots(1, len(settings), figsize=(3.6 * len(settings), 3.4), squeeze=False)
    colours = {"agent": "tab:blue", "block": "tab:green", "exogenous": "tab:red"}
    for ax, (task, size) in zip(axes[0], settings, strict=True):
        for j, label in enumerate(("agent", "block", "exogenous")):
            vals = [
                next(
                    (r[label] for r in rows if (r["task"], r["size"], r["method"]) == (task, size, m)), np.nan
                )
                for m in methods
            ]
            ax.bar(np.arange(len(methods)) + (j - 1) * 0.27, vals, 0.27, label=label, color=colours[label])
        ax.axhline(100.0 / size**2, color="tab:red", ls="--", lw=0.8)
        ax.set_xticks(range(len(methods)), methods, rotation=45, ha="right", fontsize=7)
        ax.set_ylim(0, 105)
        ax.set_title(f"{task} {size}x{size}", fontsize=9)
    axes[0][0].set_ylabel("probe accuracy (%)")
    axes[0][0].legend(fontsize=7)
    fig.suptitle(
        "what the representation kept: agent and block cells (high) vs exogenous cell (chance: dashed)",
        fontsize=8,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def run_table(
    tasks: list[str],
    sizes: list[int],
    methods: list[str],
    samples: int,
    seeds: list[int],
    root: Path,
    out: Path,
    protocol,
    device: str = "auto",
    progress: bool = True,
    data_seed: int = 0,
    echo=print,
) -> dict[str, Path]:
    """Generate what is missing, run every (task, size, method, seed), write gridworld.{md,csv,json,png}."""
    from exobench.harness.learners import learners
    from exobench.harness.runner import RunKey, run_one
    from exobench.harness.training import resolve_device

    device = resolve_device(device)
    skipped = [m for m in methods if learners.get(m).end_to_end]
    if skipped:
        echo(f"skipping {', '.join(skipped)}: trained through offline RL, which the gridworlds do not run")
        methods = [m for m in methods if m not in skipped]
    out.mkdir(parents=True, exist_ok=True)
    results = []
    for task in tasks:
        for size in sizes:
            folder = ensure_dataset(task, size, samples, data_seed, root)
            for method in methods:
                for seed in seeds:
                    r = run_one(RunKey(method, str(folder), seed), protocol, out, device, progress)
                    r["dataset"]["gridworld"] = {"task": task, "size": size}
                    acc = {k: 100 * v["accuracy"] for k, v in r["probes"]["positions"].items()}
                    echo(
                        f"{task} {size}x{size} {method} seed {seed}: agent {acc['agent']:.1f}%, "
                        f"block {acc['block']:.1f}%, exogenous {acc['exogenous']:.1f}% "
                        f"(chance {100 / size**2:.2f}%)"
                    )
                    results.append(r)
    rows = table_rows(results)
    paths = {"markdown": out / "gridworld.md", "json": out / "gridworld.json", "png": out / "gridworld.png"}
    paths["markdown"].write_text(table_markdown(rows))
    paths["json"].write_text(
        json.dumps({"protocol": protocol.to_dict(), "samples": samples, "rows": rows}, indent=2)
    )
    plot_table(rows, paths["png"])
    return paths
