"""Shared fixtures: the bundled scenarios."""

from __future__ import annotations

from pathlib import Path

import pytest

from stations.scenario import scenario_names

SCENARIO_DIR = Path(__file__).resolve().parent.parent / "models" / "scenarios"


def bundled_scenarios() -> list[tuple[Path, str]]:
    """Every (file, scenario name) pair in models/scenarios/."""
    pairs = []
    for path in sorted(SCENARIO_DIR.glob("*.scenarios.yaml")):
        pairs += [(path, name) for name in scenario_names(path)]
    return pairs


@pytest.fixture
def tmp_scenario(tmp_path):
    """Writes YAML text to a scenario file and returns its path."""

    def write(text: str, name: str = "bad.scenarios.yaml") -> Path:
        path = tmp_path / name
        path.write_text(text)
        return path

    return write
