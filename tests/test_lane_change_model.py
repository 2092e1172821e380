"""A forced two-lane change without SUMO's sublane model (a density study's default), with real
headless libsumo.

Two ``scripted_car`` vehicles (``routes/vtypes.add.xml``: Krauss with sigma 0, no lane-change
decisions of their own) on ``networks/straight`` (three 3.5 m lanes, lane ``i`` centred at
y = 3.5 i), both at 20 m/s with a desired speed of 20 m/s: the mover M in lane 0 and the
follower F in lane 2, 12 m behind M's front bumper. After 1 s M is sent two lanes left at
2.5 m/s with :meth:`SumoAdapter.start_lane_change`, SUMO running with the study's options
(:func:`lane_change_options`: no ``--lateral-resolution``, ``--lanechange.duration``).

Derivable: M crosses 7.0 m at 2.5 m/s, 0.125 m per 0.05 s step, in 2.8 s (56 steps), and ends
on lane 2's centre. In lane 2 it is 12 − 4.5 = 7.5 m ahead of F (bumper to bumper), 5 m net of
F's minGap 2.5 m, at F's speed: a Krauss driver needs v τ = 20 m there to keep its speed, so F
must brake (to about v_L + (g − v_L τ) / ((v_L + v_F) / (2 b) + τ) = 17.2 m/s with b = 4.5).
Without the change F keeps 20 m/s. Each case runs in a fresh process (libsumo runs one
simulation per process).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from oapp_sumo.exec.pool import run_one
from oapp_sumo.studies.density.traffic import lane_change_options

pytestmark = pytest.mark.sumo

ROOT = Path(__file__).resolve().parents[1]
NETWORK = ROOT / "networks" / "straight" / "straight.net.xml"
VTYPES = ROOT / "routes" / "vtypes.add.xml"
STEP_S = 0.05
SPEED_MPS = 20.0
LATERAL_SPEED_MPS = 2.5
LANE_WIDTH_M = 3.5
ROUTES = """\
<routes>
    <route id="r" edges="road"/>
    <vehicle id="M" type="scripted_car" route="r" depart="0" departLane="0" departPos="200"
             departSpeed="20" speedFactor="{factor!r}"/>
    <vehicle id="F" type="scripted_car" route="r" depart="0" departLane="2" departPos="188"
             departSpeed="20" speedFactor="{factor!r}"/>
</routes>
"""


def _drive(job: tuple[str, bool]) -> dict[str, list]:
    """Run the scene (in a fresh process); per step after the command: M's box centre y [m]
    and lateral speed [m/s] as the ego's reading gives them, M's lane index and lateral offset
    from its centre [m] as SUMO reports them, F's speed [m/s]."""
    from oapp_sumo.sim.sumo_adapter import SumoAdapter

    folder, change = job
    routes = Path(folder) / "two-cars.rou.xml"
    routes.write_text(ROUTES.format(factor=SPEED_MPS / 33.33))
    args = ["-n", str(NETWORK), "-r", str(routes), "-a", str(VTYPES)]
    args += ["--step-length", str(STEP_S), "--no-step-log", "true", "--seed", "1"]
    args += list(lane_change_options(None))
    out: dict[str, list] = {"y_m": [], "lat_speed_mps": [], "lane": [], "offset_m": [], "f_mps": []}
    sumo = SumoAdapter()
    sumo.start(args)
    try:
        sumo.step()
        sumo.subscribe_around("F", 100.0)  # what an ego at F would read of M
        sumo.subscribe_around("M", 100.0)
        for _ in range(20):
            sumo.step()
        out["sublane_model"] = [sumo.sublane_model]
        if change:
            sumo.start_lane_change("M", 2, LATERAL_SPEED_MPS)
        for _ in range(100):
            sumo.step()
            m = sumo.read_around("F")
            f = sumo.read_around("M")
            i, j = m.ids.index("M"), f.ids.index("F")
            _, lane, offset = sumo.lane_view("M")
            out["y_m"].append(float(m.y_m[i]))
            out["lat_speed_mps"].append(float(m.lat_speed_mps[i]))
            out["lane"].append(lane)
            out["offset_m"].append(offset)
            out["f_mps"].append(float(f.speed_mps[j]))
    finally:
        sumo.close()
    return out


@pytest.fixture(scope="module")
def scenes(tmp_path_factory) -> dict[bool, dict[str, list]]:
    folder = tmp_path_factory.mktemp("lane-change")
    return {change: run_one(_drive, (str(folder), change)) for change in (True, False)}


def test_the_change_crosses_two_lanes_at_the_scripted_lateral_speed(scenes) -> None:
    s = scenes[True]
    assert s["sublane_model"] == [False]
    # SUMO's lateral position of M (lane centre + offset; lane 0's centre is y = 0)
    y = LANE_WIDTH_M * np.array(s["lane"]) + np.array(s["offset_m"])
    dy = np.diff(np.concatenate([[0.0], y]))
    moving = dy > 1e-6
    step_m = LATERAL_SPEED_MPS * STEP_S
    # Continuous, at exactly the lateral speed: 0.125 m per step, 7.0 m in 56 steps.
    assert np.allclose(dy[moving], step_m, atol=1e-6)
    assert moving.sum() == round(2 * LANE_WIDTH_M / step_m)
    assert np.ptp(np.flatnonzero(moving)) == moving.sum() - 1  # no pause between the lanes
    assert y[-1] == pytest.approx(2 * LANE_WIDTH_M, abs=1e-6)
    assert s["lane"][-1] == 2 and s["offset_m"][-1] == pytest.approx(0.0, abs=1e-6)
    # The ego's reading (the context subscription) sees the lateral speed while M moves.
    lat = np.array(s["lat_speed_mps"])
    assert np.allclose(lat[moving], LATERAL_SPEED_MPS, atol=1e-6)
    assert np.all(lat[~moving] == 0.0)
    # Both lanes crossed, one after the other.
    lanes = s["lane"]
    assert lanes[0] == 0 and 1 in lanes and lanes[-1] == 2
    assert lanes == sorted(lanes)
    # The box centre (what perception sees) follows continuously: SUMO turns the car by
    # atan(lateral / forward speed), so the centre lags the front bumper by at most
    # half the length x sin(that angle), and settles on lane 2's centre.
    centre = np.array(s["y_m"])
    lag_m = 0.5 * 4.5 * LATERAL_SPEED_MPS / np.hypot(SPEED_MPS, LATERAL_SPEED_MPS)
    assert np.all(np.abs(np.diff(centre)) <= step_m + 1e-6)
    assert np.all(y - centre <= lag_m + 1e-6) and np.all(y - centre >= -1e-6)
    assert centre[-1] == pytest.approx(2 * LANE_WIDTH_M, abs=0.02)


def test_the_follower_in_the_target_lane_brakes_for_the_mover(scenes) -> None:
    f_change = np.array(scenes[True]["f_mps"])
    f_none = np.array(scenes[False]["f_mps"])
    assert np.allclose(f_none, SPEED_MPS, atol=1e-9)  # undisturbed: F keeps 20 m/s
    assert f_change.min() < 18.5  # Krauss at a 5 m net gap: about 17.2 m/s
    # F reacts while M is still crossing into its lane (M occupies both lanes as it crosses),
    # not only once M's centre is in lane 2.
    first_brake = int(np.flatnonzero(f_change < SPEED_MPS - 1e-6)[0])
    centre_in_lane_2 = scenes[True]["lane"].index(2)
    assert first_brake < centre_in_lane_2
