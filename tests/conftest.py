"""Shared fixtures: paths of the repository's SUMO inputs and a helper to run scenarios."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import settings

# Property tests draw the same examples on every run: a CI run is reproducible.
# no per-example deadline: under load (CI, mutation runs) a slow example is not a failure
settings.register_profile("deterministic", derandomize=True, deadline=None)
settings.load_profile("deterministic")

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenarios" / "paper-occlusion.yaml"


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def paper_scenario() -> Path:
    return PAPER
