"""Watching a run in sumo-gui: screenshots under a virtual X server, and no display at all.

The GUI test starts its own Xvfb on a free display number, gives only the child process that
DISPLAY and stops the server afterwards; it is skipped only when Xvfb cannot start.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from helpers import assert_user_error

from oapp_sumo.sim.gui import EGO_COLOR, screenshot_name

pytestmark = pytest.mark.sumo

X11_SOCKETS = Path("/tmp/.X11-unix")


def _cli(*args: str, env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "oapp_sumo.cli.main", *args],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
    )


def _free_display() -> int:
    for n in range(90, 190):
        if not (X11_SOCKETS / f"X{n}").exists() and not Path(f"/tmp/.X{n}-lock").exists():
            return n
    pytest.skip("no free X display number in :90..:189 for Xvfb")


@pytest.fixture
def xvfb() -> Iterator[str]:
    """DISPLAY of an Xvfb of our own (1280x800, 24 bit), stopped afterwards."""
    binary = shutil.which("Xvfb")
    if binary is None:
        pytest.skip("Xvfb is not installed (apt-get install xvfb)")
    n = _free_display()
    proc = subprocess.Popen(
        [binary, f":{n}", "-screen", "0", "1280x800x24", "-nolisten", "tcp"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    try:
        deadline = time.monotonic() + 10.0
        while not (X11_SOCKETS / f"X{n}").exists():
            if proc.poll() is not None:
                err = proc.stderr.read().decode(errors="replace").strip() if proc.stderr else ""
                pytest.skip(f"Xvfb :{n} could not start: {err.splitlines()[-1:] or 'no output'}")
            if time.monotonic() > deadline:
                pytest.skip(f"Xvfb :{n} did not open its socket within 10 s")
            time.sleep(0.05)
        yield f":{n}"
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def test_screenshot_name() -> None:
    assert screenshot_name(12.5) == "t0012.50.png"
    assert screenshot_name(0.0) == "t0000.00.png"


def test_gui_run_writes_screenshots(xvfb: str, tmp_path: Path) -> None:
    from PIL import Image

    shots = tmp_path / "shots"
    env = {**os.environ, "DISPLAY": xvfb}
    proc = _cli(
        "run",
        "paper-occlusion",
        "--planner",
        "paper-pf-oapp",
        "--end",
        "4",
        "--gui",
        "--delay",
        "0",
        "--screenshot",
        str(shots),
        "--screenshot-every",
        "1",
        "--out",
        str(tmp_path / "out"),
        env=env,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    files = sorted(shots.glob("*.png"))
    # one a simulated second from the ego's first controlled step on (the last may be lost
    # when sumo-gui quits at the end before saving it)
    assert len(files) >= 3, files
    assert all(f.name.startswith("t") and f.name.endswith(".png") for f in files)
    ego = np.array(EGO_COLOR[:3])
    with_ego = 0
    for f in files:
        pixels = np.asarray(Image.open(f).convert("RGB"), dtype=float)
        assert pixels.shape[0] >= 100 and pixels.shape[1] >= 100, (f.name, pixels.shape)
        assert pixels.std() > 10.0, f"{f.name} looks blank (std {pixels.std():.1f})"
        close = np.all(np.abs(pixels - ego) <= 30, axis=-1)
        with_ego += int(close.sum() >= 5)
    # the ego is coloured from its first step on; sumo-gui may draw the first frame before
    assert with_ego >= len(files) - 1, f"ego colour in {with_ego} of {len(files)} screenshots"


def test_gui_without_display_is_a_user_error(tmp_path: Path) -> None:
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    proc = _cli(
        "run", "paper-occlusion", "--end", "1", "--gui", "--out", str(tmp_path / "o"), env=env
    )
    assert_user_error(proc, "--gui needs a display", "DISPLAY is not set")
    assert not (tmp_path / "o").exists()


def test_screenshot_needs_gui(tmp_path: Path) -> None:
    proc = _cli("run", "paper-occlusion", "--screenshot", str(tmp_path / "s"), env=dict(os.environ))
    assert_user_error(proc, "--screenshot needs --gui")


def test_gui_with_no_x_server_is_a_user_error(tmp_path: Path) -> None:
    env = {**os.environ, "DISPLAY": f":{_free_display()}"}
    proc = _cli("run", "paper-occlusion", "--end", "1", "--gui", env=env)
    assert_user_error(proc, "--gui needs a display", "X server not reachable")
