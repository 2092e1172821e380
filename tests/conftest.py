"""Shared fixtures: paths of the repository's SUMO inputs and a helper to run scenarios."""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

import pytest
from hypothesis import settings

# Property tests draw the same examples on every run: a CI run is reproducible.
# no per-example deadline: under load (CI, mutation runs) a slow example is not a failure
settings.register_profile("deterministic", derandomize=True, deadline=None)
settings.load_profile("deterministic")


def pytest_configure(config: pytest.Config) -> None:
    """The runs of the tests (and their subprocesses) keep built road models in a folder of
    this session's, never in the user's cache."""
    folder = tempfile.mkdtemp(prefix="oapp-sumo-test-roads-")
    os.environ["OAPP_SUMO_CACHE"] = folder
    config.add_cleanup(lambda: shutil.rmtree(folder, ignore_errors=True))


ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenarios" / "paper-occlusion.yaml"


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def paper_scenario() -> Path:
    return PAPER
