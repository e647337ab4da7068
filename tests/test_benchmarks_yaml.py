"""benchmarks.yaml parses, names only registered tasks and variants, and bad files are clear errors."""

from __future__ import annotations

from pathlib import Path

import pytest

from exobench.benchmarks import load_benchmarks
from exobench.envs.suites import SUITES, suite_variants
from exobench.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]


def test_the_paper_suites_are_complete():
    suites = load_benchmarks(ROOT / "benchmarks.yaml").suites
    for name in SUITES:
        assert set(suites[name].variants) == {v.id for v in suite_variants(name)}
        assert suites[name].tasks == ("cheetah-run", "walker-walk", "humanoid-walk")
        assert suites[name].settings["size"] == 84
    assert suites["smoke"].tasks == ("cartpole-swingup",)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("suites: {a: {tasks: [cheetah-fly], variants: [hard-video], qualities: [random]}}", "unknown task"),
        ("suites: {a: {tasks: [cheetah-run], variants: [hard-vid], qualities: [random]}}", "Did you mean"),
        (
            "suites: {a: {tasks: [cheetah-run], variants: [hard-video], qualities: [great]}}",
            "unknown qualities",
        ),
        ("suites: {a: {tasks: [cheetah-run]}}", "needs variants, qualities"),
        ("suites: [1, 2", "not valid YAML"),
        ("version: 1", "top-level 'suites:'"),
        (
            "suites: {a: {tasks: [cheetah-run], variants: [hard-video], qualities: [random], colour: 1}}",
            "unknown keys",
        ),
        (
            "suites: {a: {tasks: [cheetah-run], variants: [hard-video], qualities: [random], size: big}}",
            "size must be int",
        ),
        ("suits: {}\nsuites: {}", "unknown top-level keys"),
    ],
)
def test_bad_files(tmp_path, text, message):
    path = tmp_path / "benchmarks.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=message):
        load_benchmarks(path)


def test_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="not found"):
        load_benchmarks(tmp_path / "nope.yaml")
