"""Safety outcomes of real runs: every collision's RSS blame, crash isolation of ``run``."""

from __future__ import annotations

import csv
import itertools
import json
from pathlib import Path

import pytest
from helpers import run_cli

from oapp_sumo.core.blame import lateral_tolerance_mps

ROOT = Path(__file__).resolve().parents[1]
#: the working directory of runs with the planners of ``tests/safety_planners.py``
TESTS = Path(__file__).resolve().parent
LIMIT_MPS = 33.33  # the speed limit of networks/straight


def _vehicle(
    vid: str, vtype: str, lane: int, pos_m: float, speed_mps: float, pos_lat: str = "center"
) -> str:
    """A vehicle of the route file; ``pos_lat`` is SUMO's ``departPosLat`` (offset [m], left +)."""
    return (
        f'<vehicle id="{vid}" type="{vtype}" route="road" depart="0" departLane="{lane}" '
        f'departPos="{pos_m}" departPosLat="{pos_lat}" departSpeed="{speed_mps}" '
        f'speedFactor="{speed_mps / LIMIT_MPS}"/>'
    )


def _scenario(
    tmp_path: Path, vehicles: list[str], events: str = "", end_s: float = 8.0, extra: str = ""
) -> Path:
    routes = tmp_path / "case.rou.xml"
    routes.write_text(
        '<routes>\n<route id="road" edges="road"/>\n' + "\n".join(vehicles) + "\n</routes>\n"
    )
    path = tmp_path / "case.yaml"
    path.write_text(
        f"name: case\nnetwork: {ROOT / 'networks/straight/straight.net.xml'}\n"
        f"additional: [{ROOT / 'routes/vtypes.add.xml'}]\nroutes: [{routes}]\n"
        f"step_length_s: 0.05\nduration_s: {end_s}\nego: {{id: ego}}\n{extra}" + events
    )
    return path


def _run(scenario: Path, out: Path, planner: str = "Blind"):
    proc = run_cli(
        "run",
        str(scenario),
        "--planner",
        f"safety_planners:{planner}",
        "--out",
        str(out),
        "--quiet",
        cwd=TESTS,
    )
    return proc


@pytest.mark.sumo
def test_the_ego_running_into_a_slower_car_ahead_is_at_fault(tmp_path: Path) -> None:
    sc = _scenario(
        tmp_path,
        [_vehicle("ego", "ego", 0, 12.25, 30.0), _vehicle("slow", "scripted_car", 0, 80.0, 10.0)],
    )
    proc = _run(sc, tmp_path / "run")
    assert proc.returncode == 0, proc.stderr
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert s["collisions"] == 1, s["collision_events"]
    (event,) = s["collision_events"]
    assert event["other"] == "slow"
    assert (event["blame"], event["face"], event["at_fault"]) == (
        "ego_rear_ended",
        "rear_end",
        "ego",
    )
    assert event["ego_at_fault"] is True
    assert s["collisions_at_fault"] == 1
    assert s["collision_blame"] == {"ego_rear_ended": 1}


@pytest.mark.sumo
def test_a_car_swerving_into_the_ego_from_beside_is_at_fault(tmp_path: Path) -> None:
    sc = _scenario(
        tmp_path,
        [
            _vehicle("ego", "ego", 0, 52.25, 25.0),
            _vehicle("swerver", "scripted_car", 1, 52.25, 25.0),
        ],
        "events:\n  - {vehicle: swerver, action: lane_change, when: {at_s: 1.0}, to_lane: 0,"
        " lateral_speed_mps: 2.0}\n",
        end_s=4.0,
    )
    proc = _run(sc, tmp_path / "run")
    assert proc.returncode == 0, proc.stderr
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert s["collisions"] == 1, s["collision_events"]
    (event,) = s["collision_events"]
    assert (event["other"], event["blame"], event["face"], event["at_fault"]) == (
        "swerver",
        "side_swiped_by_other",
        "side_swipe",
        "other",
    )
    assert s["collisions_at_fault"] == 0
    assert s["collision_blame"] == {"side_swiped_by_other": 1}


@pytest.mark.sumo
@pytest.mark.parametrize("response", [True, False])
def test_the_ego_does_not_move_sideways_towards_a_car_merging_into_it(
    tmp_path: Path, response: bool
) -> None:
    """The drivable PF-OAPP's RSS lateral proper response (``rss_lateral_response``).

    The ego starts 0.6 m left of its lane's centre (lane 2); a car beside it, 3 m behind in
    lane 1, moves left into lane 2 at 1.5 m/s without looking. With the response the ego
    holds its lateral position once it has braked its first drift to the centre, and the
    merging car alone is at fault; without it (the set with the key off) the field sends the
    ego away to the left and then back right into the merging car: both at fault, as in
    the safety study (docs/safety.md).
    """
    sc = _scenario(
        tmp_path,
        [
            _vehicle("ego", "ego", 2, 100.0, 25.0, pos_lat="0.6"),
            _vehicle("merger", "scripted_car", 1, 97.0, 25.0),
        ],
        "events:\n  - {vehicle: merger, action: lane_change, when: {at_s: 0.5}, to_lane: 2,"
        " lateral_speed_mps: 1.5}\n",
        end_s=5.0,
        extra="lateral_resolution_m: 0.25\n",
    )
    planner = tmp_path / "pf-oapp-off.yaml"
    planner.write_text(
        f"extends: {ROOT / 'controllers/pf-oapp.yaml'}\nplanner:\n  rss_lateral_response: false\n"
    )
    out = tmp_path / "run"
    proc = run_cli(
        "run",
        str(sc),
        "--planner",
        "pf-oapp" if response else str(planner),
        "--out",
        str(out),
        "--quiet",
    )
    assert proc.returncode == 0, proc.stderr
    s = json.loads((out / "summary.json").read_text())
    (event,) = s["collision_events"]
    assert event["other"] == "merger"
    with (out / "trace.csv").open(encoding="utf-8") as f:
        rows = [(float(r["time_s"]), float(r["d_m"])) for r in csv.DictReader(f)]
    # [m/s] the ego's speed to the right (towards the merger) from 1 s to the contact
    rightward = [
        -(d1 - d0) / (t1 - t0)
        for (t0, d0), (t1, d1) in itertools.pairwise(rows)
        if t0 >= 1.0 and t1 <= event["time_s"]
    ]
    tolerance = lateral_tolerance_mps()
    if response:
        assert event["blame"] == "side_swiped_by_other", event
        assert s["collisions_at_fault"] == 0
        assert max(rightward) <= tolerance
    else:
        assert event["blame"] == "both_side_swiped", event
        assert s["collisions_at_fault"] == 1
        assert max(rightward) > tolerance


@pytest.mark.sumo
def test_a_run_whose_process_dies_keeps_a_summary_and_the_trace_so_far(tmp_path: Path) -> None:
    from safety_planners import CALLS_BEFORE_CRASH
    from test_cli import _complete_rows

    out = tmp_path / "run"
    proc = run_cli(
        "run",
        "paper-occlusion",
        "--planner",
        "safety_planners:Segfaults",
        "--out",
        str(out),
        cwd=TESTS,
    )
    assert proc.returncode == 1, proc.stderr
    assert "Traceback" not in proc.stderr, proc.stderr
    (line,) = proc.stderr.strip().splitlines()
    assert "signal 11 (SIGSEGV)" in line and "SUMO crashed" in line and str(out) in line, line
    assert "sumo_crashed" in proc.stdout  # the run's one-line summary
    summary = json.loads((out / "summary.json").read_text())
    assert summary["end_reason"] == "sumo_crashed"
    assert summary["crash"] == "crashed: signal 11 (SIGSEGV)"
    assert (summary["planner"], summary["scenario"], summary["seed"]) == (
        "segfaults",
        "paper-occlusion",
        42,
    )
    rows = _complete_rows(out / "trace.csv")  # every row whole
    # the trace is flushed at least every simulated second: the rows of the last second may
    # be lost with the process, none before
    assert CALLS_BEFORE_CRASH - 20 <= len(rows) == summary["steps"] <= CALLS_BEFORE_CRASH
    assert summary["sim_time_s"] == pytest.approx(float(rows[-1]["time_s"]) + 0.05)
    assert (out / "config.yaml").is_file()
    assert [p.name for p in tmp_path.iterdir()] == ["run"]  # the staging folder moved into place


@pytest.mark.sumo
def test_a_run_stuck_inside_a_step_is_killed_after_its_timeout(tmp_path: Path) -> None:
    from oapp_sumo.sim.supervise import TIMEOUT_GRACE_S

    out = tmp_path / "run"
    proc = run_cli(
        "run",
        "paper-occlusion",
        "--planner",
        "safety_planners:Hangs",
        "--out",
        str(out),
        "--quiet",
        "--timeout",
        "5",
        cwd=TESTS,
        timeout_s=120,
    )
    assert proc.returncode == 1, proc.stderr
    assert "timed out" in proc.stderr and "Traceback" not in proc.stderr, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["end_reason"] == "timeout"
    assert summary["crash"] == f"timed out after {5 + TIMEOUT_GRACE_S:g} s"
    assert summary["wall_time_s"] >= 5 + TIMEOUT_GRACE_S
    assert summary["steps"] == 0  # it hung in the first step
