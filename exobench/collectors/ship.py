"""Copy what a training run needs to ship into a policy folder: card, medium/expert weights, medium-replay.

    python -m exobench.collectors.ship runs/policies/cheetah-run-s0 exobench/policies/cheetah-run

The replay is cut at the medium checkpoint (medium-replay's data); the SB3 resume
state and the intermediate checkpoints stay behind.
"""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

from exobench.collectors.trajectories import episode_files, load_episode
from exobench.errors import ConfigError


def ship(run: str | Path, dest: str | Path) -> Path:
    run, dest = Path(run), Path(dest)
    card = json.loads((run / "card.json").read_text())
    if not card.get("final"):
        raise ConfigError(
            f"{run} has not finished training ({card['steps']} of {card['steps_planned']} steps)"
        )
    until = card["qualities"]["medium"]["step"]
    if dest.exists():
        shutil.rmtree(dest)
    (dest / "policies").mkdir(parents=True)
    (dest / "replay").mkdir()
    for name in ("card.json", "card.md", "config.json", "checkpoints.jsonl", "random_eval.json"):
        if (run / name).exists():
            shutil.copyfile(run / name, dest / name)
    for quality in ("medium", "expert"):
        shutil.copyfile(run / "policies" / f"{quality}.npz", dest / "policies" / f"{quality}.npz")
    for path in episode_files(run / "replay"):
        if int(load_episode(path)["end_step"]) <= until:
            shutil.copyfile(path, dest / "replay" / path.name)
    return dest


if __name__ == "__main__":
    print(ship(sys.argv[1], sys.argv[2]))
