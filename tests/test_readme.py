"""The README's Python examples run as written."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
BLOCKS = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)


def test_readme_has_examples():
    assert len(BLOCKS) >= 4


def _demo_dataset(folder: Path) -> None:
    """The dataset `make demo` writes, made here at a smaller size for the loading example."""
    from exobench.benchmarks import load_benchmarks
    from exobench.datasets.generate import generate
    from exobench.datasets.plan import plan

    specs = plan(
        load_benchmarks(ROOT / "benchmarks.yaml"),
        "smoke",
        "tiny",
        variants=["hard-video"],
        qualities=["expert"],
        overrides={"size": 24, "action_repeat": 25},
    )
    generate(specs, folder, workers=1, progress=False)


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_readme_example_runs(index, tmp_path, monkeypatch):
    code = BLOCKS[index]
    if "demo/datasets" in code:
        monkeypatch.chdir(tmp_path)
        _demo_dataset(tmp_path / "demo" / "datasets")
    namespace: dict = {}
    exec(compile(code, f"README.md[python block {index}]", "exec"), namespace)
    env = namespace.get("env")
    if env is not None:
        env.reset(seed=0)
        env.step(env.action_space.sample())
        env.close()
