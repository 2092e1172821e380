"""Layering: the math core imports neither SUMO nor plotting; the repo is ruff clean."""

from __future__ import annotations

import ast
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CORE = [
    "potential",
    "rss",
    "oapp",
    "occlusion",
    "perception",
    "dynamics",
    "control",
    "frames",
    "geometry",
    "planner",
    "blind_area",
]
FORBIDDEN = {"libsumo", "traci", "matplotlib", "sumolib"}


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module.split(".")[0])
    return names


@pytest.mark.parametrize("module", CORE)
def test_core_module_imports_no_sumo_and_no_plotting(module: str) -> None:
    path = ROOT / "oapp_sumo" / f"{module}.py"
    assert path.is_file(), path
    assert not (_imports(path) & FORBIDDEN)


def test_only_the_adapter_imports_libsumo() -> None:
    users = sorted(
        p.name for p in (ROOT / "oapp_sumo").glob("*.py") if _imports(p) & {"libsumo", "traci"}
    )
    assert set(users) <= {"sumo_adapter.py"}


def test_importing_the_core_loads_no_sumo() -> None:
    code = (
        "import sys; import oapp_sumo.planner, oapp_sumo.dynamics, oapp_sumo.control, "
        "oapp_sumo.occlusion, oapp_sumo.perception; "
        "bad = {'libsumo', 'traci', 'matplotlib'} & set(sys.modules); print(sorted(bad))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_ruff_clean() -> None:
    ruff = shutil.which("ruff")
    if ruff is None:
        pytest.skip("ruff is not installed (it is in the test extras)")
    out = subprocess.run([ruff, "check", "."], cwd=ROOT, capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
