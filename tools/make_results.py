"""Regenerate the pictures of ``docs/results.md``: the reproduction's figures and sumo-gui
screenshots of the paper's encounter.

    python tools/make_results.py

Runs ``oapp-sumo reproduce`` into a temporary folder and copies its figures into
``docs/img/``; then runs the encounter in sumo-gui under a virtual X server (``xvfb-run``,
Debian's ``xvfb``) and keeps three screenshots. Both are deterministic: the same files again.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
IMG = ROOT / "docs" / "img"
FIGURES = (
    "fig3_scenario.png",
    "fig4_forces_at_emergence.png",
    "fig5_trajectories.png",
    "fig6_vehicle_states.png",
    "fig7_virtual_forces.png",
    "fig8_alpha.png",
    "fig9_occlusion_flag.png",
)
SCREENSHOTS = ("t0008.00.png", "t0010.00.png", "t0013.00.png")


def main() -> None:
    IMG.mkdir(parents=True, exist_ok=True)
    oapp = [sys.executable, "-m", "oapp_sumo"]
    with tempfile.TemporaryDirectory() as tmp:
        rep = Path(tmp) / "reproduce"
        subprocess.run([*oapp, "reproduce", "--out", str(rep), "--quiet"], check=True)
        for name in FIGURES:
            shutil.copyfile(rep / name, IMG / f"reproduce-{name}")
        shots = Path(tmp) / "shots"
        xvfb = shutil.which("xvfb-run")
        if xvfb is None:
            print("xvfb-run not found (apt-get install xvfb): screenshots not regenerated")
            return
        subprocess.run(
            [
                xvfb,
                "-a",
                "-s",
                "-screen 0 1280x800x24",
                *oapp,
                "run",
                "paper-occlusion",
                "--planner",
                "paper-pf-oapp",
                "--gui",
                "--delay",
                "0",
                "--screenshot",
                str(shots),
                "--screenshot-every",
                "1",
                "--out",
                str(Path(tmp) / "run"),
                "--quiet",
            ],
            check=True,
        )
        for name in SCREENSHOTS:
            shutil.copyfile(shots / name, IMG / f"gui-paper-occlusion-{name}")
    print(f"wrote {len(FIGURES)} figures and {len(SCREENSHOTS)} screenshots into {IMG}")


if __name__ == "__main__":
    main()
