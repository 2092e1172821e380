"""The default PF-OAPP drives SUMO highways it was not built on: every zoo case and the public
scenarios, each to the end of its route or ``--end``, on its route, with no collision, covering
at least 70 % of the distance SUMO's own driver covers with the same vehicle.

Each run is the command line a new user types: ``oapp-sumo run CFG --ego ID --end 120``.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from sumo_reference import sumo_driver_reference

ROOT = Path(__file__).resolve().parents[1]
ZOO = ROOT / "oapp_sumo" / "data" / "zoo"
PUBLIC = ROOT / "tests" / "data" / "public"
END_S = 120.0
CASES = {
    **{
        f"zoo/{d.name}": (ZOO / d.name / f"{d.name}.sumocfg", "ego")
        for d in ZOO.iterdir()
        if (d / f"{d.name}.sumocfg").is_file()
    },
    "public/flow-i210": (PUBLIC / "flow-i210" / "i210.sumocfg", "ego"),
    "public/flow-i24": (PUBLIC / "flow-i24" / "i24.sumocfg", "ego"),
    "public/sumo-game-highway": (PUBLIC / "sumo-game-highway" / "highway.sumocfg", "highway.0"),
}
#: how the run may end: it finished its route or ran to --end
GOOD_ENDS = {"end_of_route", "end_time"}


@pytest.mark.sumo
@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(CASES))
def test_default_pf_oapp_drives_it(case: str, tmp_path: Path) -> None:
    cfg, ego = CASES[case]
    out = tmp_path / "run"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "oapp_sumo",
            "run",
            str(cfg),
            "--ego",
            ego,
            "--end",
            str(END_S),
            "--out",
            str(out),
            "--quiet",
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["planner"] == "pf-oapp"
    assert s["end_reason"] in GOOD_ENDS, s["end_reason"]
    assert s["collisions"] == 0, s["collision_events"]
    ref = sumo_driver_reference(cfg, ego, s["sim_time_s"], tmp_path / "ref")
    assert ref["departed"]
    assert s["distance_m"] >= 0.7 * ref["distance_m"], (s["distance_m"], ref["distance_m"])
