"""The wheel carries what the package needs at run time: installed (not editable) into a fresh
virtual environment, it runs a shipped scenario from an empty folder."""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    dist = tmp_path_factory.mktemp("dist")
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "-q",
            "-w",
            str(dist),
            str(ROOT),
        ],
        check=True,
        capture_output=True,
    )
    (whl,) = dist.glob("oapp_sumo-*.whl")
    return whl


def test_the_wheel_ships_the_data(wheel: Path) -> None:
    names = set(zipfile.ZipFile(wheel).namelist())
    for needed in (
        "oapp_sumo/data/scenarios/paper-occlusion.yaml",
        "oapp_sumo/data/networks/straight/straight.net.xml",
        "oapp_sumo/data/routes/vtypes.add.xml",
        "oapp_sumo/data/controllers/pf-oapp.yaml",
        "oapp_sumo/data/controllers/paper/pf-oapp.yaml",
    ):
        assert needed in names, needed
    # the compiled kernels (oapp_sumo/core/kernels.py), for this platform
    assert any(n.startswith("oapp_sumo/core/_kernels.") for n in names), sorted(names)
    assert "oapp_sumo/core/_kernels.c" not in names  # its source: the sdist's, not the wheel's


@pytest.mark.sumo
@pytest.mark.slow
def test_an_installed_wheel_runs_from_an_empty_folder(wheel: Path, tmp_path: Path) -> None:
    venv = tmp_path / "venv"
    # The dependencies come from this environment; the package itself only from the wheel.
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", str(venv)], check=True)
    py = venv / "bin" / "python"
    subprocess.run(
        [str(py), "-m", "pip", "install", "-q", "--no-deps", "--force-reinstall", str(wheel)],
        check=True,
        capture_output=True,
    )
    empty = tmp_path / "empty"
    empty.mkdir()
    # a PYTHONPATH pointing at the checkout would shadow the installed wheel
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    where = subprocess.run(
        [
            str(py),
            "-c",
            "import oapp_sumo; from oapp_sumo.core import kernels; "
            "print(oapp_sumo.__file__, kernels.compiled.__file__)",
        ],
        cwd=empty,
        env=env,
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    package, compiled = where.split()
    assert str(venv) in package and str(venv) in compiled, where
    out = subprocess.run(
        [
            str(venv / "bin" / "oapp-sumo"),
            "run",
            "paper-occlusion",
            "--end",
            "3",
            "--out",
            "run",
            "--quiet",
        ],
        cwd=empty,
        env=env,
        capture_output=True,
        text=True,
    )
    assert out.returncode == 0, out.stderr
    assert (empty / "run" / "summary.json").is_file()
    assert (empty / "run" / "trace.csv").read_text().count("\n") == 61  # header + 60 steps
