"""Shared fixtures: paths of the repository's SUMO inputs and a helper to run scenarios."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import settings

# Property tests draw the same examples on every run: a CI run is reproducible.
settings.register_profile("deterministic", derandomize=True)
settings.load_profile("deterministic")

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenarios" / "paper-occlusion.yaml"


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def paper_scenario() -> Path:
    return PAPER
