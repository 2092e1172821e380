"""Co-simulation with real headless libsumo (never sumo-gui).

Each test runs whole simulations through the runner; libsumo allows one simulation per
process at a time, which the runner respects by closing SUMO at the end of every run.
"""

from __future__ import annotations

import csv
import gzip
import json
import math
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from oapp_sumo.config.scenario import Event, EventTrigger, load_scenario
from oapp_sumo.sim.callbacks import RunCallback
from oapp_sumo.sim.runner import RunJob, run_isolated
from oapp_sumo.sim.step import StepRecord

pytestmark = pytest.mark.sumo


class Watch(RunCallback):
    """Collects what the tests look at, from the loop and from SUMO itself."""

    def __init__(self, vehicle: str = "hidden") -> None:
        self.vehicle = vehicle
        self.lat: list[float] = []
        self.labels: list[int] = []
        self.sumo_view: list[tuple[str, int, float]] = []
        self.sumo_pose: list[tuple[float, float, float, float]] = []
        self.our_speed: list[float] = []
        self.follower: list[tuple[float, float]] = []
        self.run = None

    def on_start(self, run) -> None:
        self.run = run

    def on_step(self, r: StepRecord) -> None:
        if self.vehicle in r.around.ids:
            i = r.around.ids.index(self.vehicle)
            self.lat.append(float(r.around.y_m[i]))
            self.labels.append(int(r.perception.labels[i]))
        self.sumo_view.append(self.run.sumo.lane_view("ego"))
        st = self.run.sumo.ego_state("ego", 0.0)  # the front bumper
        self.sumo_pose.append((st.x_m, st.y_m, st.yaw_rad, st.vx_mps))
        self.our_speed.append(r.ego.vx_mps)
        if "follower" in r.around.ids:
            i = r.around.ids.index("follower")
            self.follower.append((r.ego.vx_mps, float(r.around.speed_mps[i])))

    def result(self) -> Watch:
        self.run = None
        return self


def _run(scenario_path: Path, planner: str, out: Path, **kw) -> tuple[dict, Watch]:
    sc = kw.pop("scenario", None) or load_scenario(scenario_path)
    summary, (watch,) = run_isolated(RunJob(sc, planner, out, callbacks=(Watch,), **kw))
    return summary, watch


@pytest.mark.parametrize("planner", ["pf-cs", "pf-sp", "pf-oapp"])
def test_paper_scenario_runs_with_each_planner(paper_scenario, tmp_path, planner) -> None:
    summary, watch = _run(paper_scenario, f"paper-{planner}", tmp_path)
    # PF-CS cannot brake: pushed right by the cut-in car it leaves the road (docs/
    # reproduction.md); the paper scenario lets it drive on (ego.off_road_end_m: null), so
    # every run reaches the end and the summary says when PF-CS left the road.
    assert summary["end_reason"] == "end_time"
    n_steps = summary["steps"]
    assert n_steps == 500
    if planner == "pf-cs":
        assert 10.0 < summary["left_road_at_s"] < 25.0
        assert summary["max_lateral_deviation_m"] > summary["max_lateral_deviation_on_road_m"]
    else:
        assert summary["left_road_at_s"] is None
        assert summary["max_lateral_deviation_m"] == summary["max_lateral_deviation_on_road_m"]
    assert summary["planner"] == planner
    # The hidden car is occluded at first, then emerges exactly once.
    # (PF-CS and PF-SP swerve into lane 1, where the occluder can hide the hidden car once
    # more: a second emergence is geometry, not a perception fault.)
    assert summary["emergence_vehicles"][0] == "hidden"
    assert set(summary["emergence_vehicles"]) == {"hidden"}
    if planner == "pf-oapp":
        assert summary["emergence_vehicles"] == ["hidden"]
    # Every emergence is analysed (oapp_sumo.sim.emergence), in the same order.
    events = summary["emergence_events"]
    assert [e["vehicle"] for e in events] == summary["emergence_vehicles"]
    assert [e["time_s"] for e in events] == summary["emergence_times_s"]
    first = events[0]
    assert first["hidden_s"] >= 0.1 and first["gap_m"] > 0.0
    assert first["center_distance_m"] > first["gap_m"]
    assert first["rss_violation"] == (first["rss_lon_unsafe"] and first["rss_lat_unsafe"])
    assert first["rel_lat_mps"] < 0.0  # the hidden car moves right, towards the ego's lane
    assert first["time_to_react_s"] is not None and first["time_to_react_s"] > 0.0
    assert 0.0 < first["response_s"] <= 5.0 + 1e-9  # less if the run ends before
    assert 0.0 < first["peak_lat_accel_mps2"] < 10.0 and 0.0 <= first["peak_decel_mps2"] < 10.0
    assert first["max_lat_dev_m"] > 0.0
    labels = np.array(watch.labels)
    first_occluded = int(np.argmax(labels == 1))
    assert labels[first_occluded] == 1
    emerged_at = int(np.argmax(labels == 2))
    assert emerged_at > first_occluded
    # Human lane changes are continuous: at most lateral speed x step per step.
    steps = np.abs(np.diff(watch.lat))
    assert steps.max() <= 2.5 * 0.05 + 1e-6
    assert max(watch.lat) - min(watch.lat) == pytest.approx(7.0, abs=0.05)
    for name in ("summary.json", "trace.csv", "config.yaml"):
        assert (tmp_path / name).is_file()
    rows = list(csv.DictReader((tmp_path / "trace.csv").open()))
    assert len(rows) == n_steps
    for col in (
        "time_s",
        "x_m",
        "y_m",
        "yaw_deg",
        "sideslip_deg",
        "yaw_rate_dps",
        "steer_deg",
        "speed_mps",
        "speed_ref_mps",
        "accel_mps2",
        "fx",
        "fy",
        "alpha1",
        "alpha2",
        "occluded_count",
        "emerged_count",
        "lane_index",
    ):
        assert col in rows[0]
    assert all(math.isfinite(float(r["fx"])) for r in rows)
    required = {
        "planner",
        "scenario",
        "seed",
        "steps",
        "sim_time_s",
        "wall_time_s",
        "sumo_version",
        "collisions",
        "max_lateral_deviation_m",
        "max_abs_yaw_deg",
        "max_abs_sideslip_deg",
        "max_abs_steer_deg",
        "steer_saturated_s",
        "min_speed_mps",
        "min_ttc_s",
        "emergence_times_s",
        "emergence_events",
        "local_minimum",
        "rss_violation_s",
        "end_reason",
    }
    assert required <= set(json.loads((tmp_path / "summary.json").read_text()))


def _trace_rows(folder: Path) -> list[dict[str, str]]:
    with (folder / "trace.csv").open() as f:
        return list(csv.DictReader(f))


def test_off_road_end_decides_only_where_the_run_ends(paper_scenario, tmp_path) -> None:
    """PF-CS leaves the paper road on the right. With ``ego.off_road_end_m`` 0.9 (the
    default) the run ends there, ``left_road``, with the very trace the run without an end
    (null, the paper scenario's) has up to then; with 5 m it ends 5 m beyond the edge. Off
    the network the other cars are still read and perceived (SUMO's moveToXY keeps the ego;
    our box check of collisions needs them), and every run records ``left_road_at_s``."""
    base = load_scenario(paper_scenario)
    assert base.ego.off_road_end_m is None
    free, _ = _run(paper_scenario, "paper-pf-cs", tmp_path / "null", scenario=base)
    runs = {}
    for margin in (0.9, 5.0):
        sc = replace(base, ego=replace(base.ego, off_road_end_m=margin))
        runs[margin], _ = _run(paper_scenario, "paper-pf-cs", tmp_path / f"m{margin}", scenario=sc)
    t_off = free["left_road_at_s"]
    assert free["end_reason"] == "end_time" and t_off is not None
    default, five = runs[0.9], runs[5.0]
    assert default["end_reason"] == five["end_reason"] == "left_road"
    assert default["left_road_at_s"] == five["left_road_at_s"] == t_off
    rows_free = _trace_rows(tmp_path / "null")
    rows_default = _trace_rows(tmp_path / "m0.9")
    assert float(rows_default[-1]["time_s"]) == pytest.approx(t_off)
    assert rows_default == rows_free[: len(rows_default)]  # bit for bit up to the end
    for key in ("max_lateral_deviation_m", "max_lateral_deviation_on_road_m"):
        assert default[key] == free["max_lateral_deviation_on_road_m"]
    assert five["max_lateral_deviation_on_road_m"] == free["max_lateral_deviation_on_road_m"]
    # the ego's centre, 1.75 m from lane 0's centre to the right edge, ends 5 m beyond it
    d_five = [abs(float(r["d_m"])) for r in _trace_rows(tmp_path / "m5.0")]
    assert 1.75 + 5.0 - 1.5 < d_five[-1] <= 1.75 + 5.0 + 1e-9
    assert free["max_lateral_deviation_m"] > 1.75 + 5.0
    # off the road the other two cars are still seen (context subscription around the ego)
    off = [r for r in rows_free if float(r["d_m"]) < -1.75 - 0.9]
    assert len(off) > 40
    assert min(int(r["perceived_count"]) for r in off) >= 1


def test_straight_ego_stays_in_its_lane_in_sumos_view(paper_scenario, tmp_path) -> None:
    sc = replace(load_scenario(paper_scenario), events=(), duration_s=10.0)
    summary, watch = _run(paper_scenario, "paper-pf-cs", tmp_path, scenario=sc)
    assert summary["max_lateral_deviation_m"] < 1e-6
    # SUMO sees the ego where we put it: lane 0, centred, heading east (90 deg).
    for lane_id, index, lat in watch.sumo_view:
        assert (lane_id, index) == ("road_0", 0)
        assert abs(lat) < 1e-3
    for _, _, yaw, _ in watch.sumo_pose:
        assert abs(yaw) < 1e-6


def test_sumo_sees_the_true_ego_speed(paper_scenario, tmp_path) -> None:
    # PF-SP brakes for the merged car; SUMO must report the ego's speed as we drive it.
    _, watch = _run(paper_scenario, "paper-pf-sp", tmp_path)
    # At step k the ego has already been placed for t_{k+1} (moveToXY + setPreviousSpeed,
    # effective at once), so SUMO's speed at step k is our speed of step k + 1.
    sumo_speed = np.array([p[3] for p in watch.sumo_pose[:-1]])
    ours = np.array(watch.our_speed[1:])
    assert np.min(ours) < 29.9  # it did brake
    assert np.max(np.abs(sumo_speed - ours)) < 0.02


def test_a_follower_reacts_to_the_ego(tmp_path, root) -> None:
    # The ego holds 20 m/s; SUMO's driver behind it (who keeps its lane) wants 30 m/s and
    # must slow down for it.
    routes = tmp_path / "follow.rou.xml"
    routes.write_text(
        """<routes>
  <route id="road" edges="road"/>
  <vehicle id="ego" type="ego" route="road" depart="0" departLane="0" departPos="80"
           departSpeed="20"/>
  <vehicle id="follower" type="scripted_car" route="road" depart="0" departLane="0"
           departPos="30" departSpeed="30" speedFactor="0.9"/>
</routes>
"""
    )
    sc_file = tmp_path / "follow.yaml"
    sc_file.write_text(
        f"""name: follow
network: {root / "networks/straight/straight.net.xml"}
additional: [{root / "routes/vtypes.add.xml"}]
routes: [{routes}]
duration_s: 40.0
"""
    )
    planner = tmp_path / "slow.yaml"
    planner.write_text(
        f"extends: {root / 'controllers/pf-cs.yaml'}\nplanner: {{cruise_speed_mps: 20.0}}\n"
    )
    summary, watch = _run(sc_file, str(planner), tmp_path / "out")
    ego, follower = np.array(watch.follower).T
    assert np.allclose(ego, 20.0, atol=0.5)
    assert follower[0] > 29.0
    assert abs(follower[-1] - 20.0) < 1.0  # it settled behind the ego at the ego's speed
    assert summary["collisions"] == 0


def test_user_sumocfg_with_ego(tmp_path, root) -> None:
    routes = tmp_path / "r.rou.xml"
    routes.write_text(
        """<routes>
  <vType id="car" length="4.5" width="1.8" sigma="0"/>
  <route id="r" edges="road"/>
  <vehicle id="a" type="car" route="r" depart="0" departLane="1" departPos="50"
           departSpeed="25"/>
  <vehicle id="me" type="car" route="r" depart="1" departLane="0" departPos="10"
           departSpeed="25"/>
</routes>
"""
    )
    cfg = tmp_path / "user.sumocfg"
    cfg.write_text(
        f"""<configuration>
  <input>
    <net-file value="{root / "networks/straight/straight.net.xml"}"/>
    <route-files value="{routes}"/>
  </input>
  <time><begin value="0"/><end value="60"/><step-length value="0.1"/></time>
</configuration>
"""
    )
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "oapp_sumo.cli.main",
            "run",
            str(cfg),
            "--ego",
            "me",
            "--planner",
            "pf-oapp",
            "--end",
            "10",
            "--out",
            str(tmp_path / "out"),
            "--quiet",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["end_reason"] == "end_time"
    # the configuration's 0.1 s step; control taken at departure (t = 1 s)
    assert 85 <= summary["steps"] <= 91
    assert summary["collisions"] == 0


@pytest.mark.parametrize("suffix", [".xml.gz", ".csv", ".parquet"])
def test_fcd_export_by_extension(paper_scenario, tmp_path, suffix) -> None:
    fcd = tmp_path / f"fcd{suffix}"
    sc = replace(load_scenario(paper_scenario), duration_s=3.0)
    _run(paper_scenario, "paper-pf-oapp", tmp_path / "out", scenario=sc, fcd_path=fcd)
    assert fcd.is_file() and fcd.stat().st_size > 0
    if suffix == ".xml.gz":
        with gzip.open(fcd, "rt") as fh:
            text = fh.read()
        assert 'id="ego"' in text and 'id="hidden"' in text
    elif suffix == ".csv":
        text = fcd.read_text()
        assert "ego" in text and "occluder" in text
    else:
        pq = pytest.importorskip("pyarrow.parquet")
        table = pq.read_table(fcd).to_pydict()
        ids = {v for k, col in table.items() if "id" in k for v in col}
        assert {"ego", "occluder", "hidden"} <= ids


def test_same_seed_same_results(paper_scenario, tmp_path) -> None:
    a, _ = _run(paper_scenario, "paper-pf-oapp", tmp_path / "a", seed=7)
    b, _ = _run(paper_scenario, "paper-pf-oapp", tmp_path / "b", seed=7)
    assert (tmp_path / "a" / "trace.csv").read_bytes() == (
        tmp_path / "b" / "trace.csv"
    ).read_bytes()
    a.pop("wall_time_s")
    b.pop("wall_time_s")
    assert a == b


def test_a_run_on_a_cached_road_model_is_the_same_run(paper_scenario, tmp_path, monkeypatch):
    """The road model read from the cache (OAPP_SUMO_CACHE) drives the ego as the built one:
    the same trace, byte for byte, with the cache off, cold and warm."""
    import os

    from oapp_sumo.sim.road_model import CACHE_ENV

    sc = replace(load_scenario(paper_scenario), duration_s=6.0)
    traces = []
    for name, cache in (("off", "off"), ("cold", str(tmp_path / "roads")), ("warm", None)):
        if cache is not None:
            monkeypatch.setenv(CACHE_ENV, cache)
        if name == "warm":  # the cold run's file, marked old: a read marks it used now
            (kept,) = (tmp_path / "roads").glob("*.road.pickle")
            inode = kept.stat().st_ino
            os.utime(kept, (1e9, 1e9))
        _run(paper_scenario, "paper-pf-oapp", tmp_path / name, scenario=sc)
        traces.append((tmp_path / name / "trace.csv").read_bytes())
    assert list((tmp_path / "roads").glob("*.road.pickle")) == [kept]
    assert kept.stat().st_ino == inode and kept.stat().st_mtime > 1e9  # read, not rebuilt
    assert traces[0] == traces[1] == traces[2]


def test_scripted_event_on_condition(paper_scenario, tmp_path) -> None:
    sc = load_scenario(paper_scenario)
    ev = Event(
        vehicle="hidden",
        action="lane_change",
        to_lane=1,
        when=EventTrigger(ahead_of_ego_below_m=80.0),
        lateral_speed_mps=2.0,
    )
    sc = replace(sc, events=(ev,), duration_s=12.0)
    summary, watch = _run(paper_scenario, "pf-oapp", tmp_path, scenario=sc)
    fired = summary["events_fired"]
    assert len(fired) == 1 and fired[0]["action"] == "lane_change"
    assert max(watch.lat) - min(watch.lat) == pytest.approx(3.5, abs=0.05)


@pytest.mark.parametrize("planner", ["pf-cs", "pf-sp", "pf-oapp"])
@pytest.mark.parametrize("scenario", ["paper-occlusion", "paper-occlusion-curved"])
def test_smoke_every_network_and_planner(root, tmp_path, scenario, planner) -> None:
    path = root / "scenarios" / f"{scenario}.yaml"
    summary, _ = _run(path, planner, tmp_path, end_s=8.0)
    assert summary["end_reason"] == "end_time"
    assert summary["steps"] == 160
    assert summary["collisions"] == 0
    assert summary["max_lateral_deviation_m"] < 1.0  # nothing happens before the cut-in


def test_networks_are_built_from_their_sources(root) -> None:
    proc = subprocess.run(
        [sys.executable, str(root / "networks" / "build.py"), "--check"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr


class OccluderSpeed(RunCallback):
    """The occluder's speed at every step (from the ego's context subscription)."""

    def __init__(self) -> None:
        self.speed: list[float] = []

    def on_step(self, r: StepRecord) -> None:
        if "occluder" in r.around.ids:
            self.speed.append(float(r.around.speed_mps[r.around.ids.index("occluder")]))

    def result(self) -> list[float]:
        return self.speed


def test_sumo_options_replace_ours_and_set_speed_raises_a_cars_speed(
    paper_scenario, tmp_path
) -> None:
    # "--threads" is one of the runner's own options: the user's value replaces it (SUMO
    # refuses an option given twice); set_speed makes 30 m/s the occluder's desired speed.
    base = load_scenario(paper_scenario)
    sc = replace(
        base,
        sumo_options=("--threads", "1"),
        events=(
            Event(
                vehicle="occluder",
                action="set_speed",
                when=EventTrigger(at_s=0.5),
                speed_mps=30.0,
            ),
        ),
    )
    summary, (speed,) = run_isolated(
        RunJob(sc, "paper-pf-oapp", tmp_path, end_s=8.0, callbacks=(OccluderSpeed,))
    )
    assert summary["end_reason"] == "end_time"
    assert summary["events_fired"][0]["action"] == "set_speed"
    assert speed[0] == pytest.approx(26.0, abs=0.01)
    assert speed[-1] > 28.0  # it speeds up towards 30 m/s
    import yaml

    args = yaml.safe_load((tmp_path / "config.yaml").read_text())["sumo_args"]
    assert args.count("--threads") == 1


class HiddenVelocity(RunCallback):
    """The hidden car's world velocity as the loop sees it (the road runs along +x)."""

    def __init__(self) -> None:
        self.v: list[tuple[float, float]] = []

    def on_step(self, r: StepRecord) -> None:
        if "hidden" in r.around.ids:
            i = r.around.ids.index("hidden")
            vx, vy = r.around.velocity_xy()
            self.v.append((float(vx[i]), float(vy[i])))

    def result(self) -> list[tuple[float, float]]:
        return self.v


def test_lateral_speed_is_counted_once(paper_scenario, tmp_path) -> None:
    # The hidden car changes lanes at 2.5 m/s (the scenario's event) while driving 27 m/s:
    # its lateral velocity must be -2.5 m/s, not about -5 (SUMO's angle already holds it).
    _, (v,) = run_isolated(
        RunJob(
            load_scenario(paper_scenario),
            "pf-oapp",
            tmp_path,
            end_s=14.0,
            callbacks=(HiddenVelocity,),
        )
    )
    vy = np.array([p[1] for p in v])
    vx = np.array([p[0] for p in v])
    assert -2.6 < vy.min() < -2.4
    moving = vy < -2.4
    assert np.all(np.abs(vx[moving] - 27.0) < 0.3)
