"""Traffic-density studies (``oapp-sumo study``) with real headless libsumo.

One small study (2 densities × 3 planners × 2 seeds on a 500 m road, 10 s per run) is run
through the CLI in several ways: with 2 workers, with 1 worker, killed with SIGKILL and
resumed, and on a Dask LocalCluster over loopback. All of them must give the same rows
(apart from wall times) and the same aggregate.
"""

from __future__ import annotations

import csv
import gzip
import json
import os
import re
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import assert_user_error, local_cluster

from oapp_sumo.sim import sumo_files
from oapp_sumo.studies.density import aggregate, columns, specs, traffic

ROOT = Path(__file__).resolve().parents[1]
NETWORK = ROOT / "networks" / "straight" / "straight.net.xml"
RUN_IDS = {
    f"k{k}-{p}-s{i:03d}" for k in (10, 25) for p in ("pf-cs", "pf-sp", "pf-oapp") for i in (0, 1)
}

SMALL_STUDY = f"""\
name: small
seed: 11
road: {{network: {NETWORK}, length_m: 500.0}}
densities_veh_per_km_lane: [10, 25]
planners: [pf-cs, pf-sp, pf-oapp]
seeds: 2
warmup_s: 2.0
duration_s: 8.0
ego: {{start_pos_m: 60.0}}
lane_changes: {{rate_per_veh_h: 300.0}}
"""


def blas_threads(_: int) -> list[int]:
    """The thread counts of the BLAS libraries loaded in this process."""
    from threadpoolctl import threadpool_info

    return sorted({i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"})


def test_runs_forked_from_a_study_have_one_blas_thread(tmp_path: Path) -> None:
    """RUN_ENV's OPENBLAS_NUM_THREADS=1 would come too late for a fork (its BLAS read the
    variables when numpy was loaded in the study's process): the study limits its own."""
    script = tmp_path / "parent.py"
    script.write_text(
        f"import sys\nsys.path[:0] = {[str(Path(__file__).parent), *sys.path]!r}\n"
        "import numpy\n"
        "from oapp_sumo.exec import pool\n"
        "from oapp_sumo.studies.density.run import RUN_ENV, one_blas_thread\n"
        "from test_study import blas_threads\n"
        "with one_blas_thread():\n"
        "    print(pool.forks_now(), pool.run_one(blas_threads, 0, env=RUN_ENV))\n"
    )
    env = {k: v for k, v in os.environ.items() if not k.endswith("_NUM_THREADS")}
    proc = subprocess.run(
        [sys.executable, str(script)], env=env, capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split(maxsplit=1) == ["True", "[1]\n"], proc.stdout


def _cli(*args: str, **kw) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "oapp_sumo.cli.main", "study", *args],
        capture_output=True,
        text=True,
        timeout=600,
        **kw,
    )


def _rows(folder: Path) -> dict[str, dict[str, str]]:
    with (folder / "results.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    ids = [r["run_id"] for r in rows]
    assert len(ids) == len(set(ids)), "duplicated rows"
    return {r["run_id"]: r for r in rows}


def _without_wall_times(rows: dict[str, dict[str, str]]) -> dict[str, dict[str, str]]:
    return {
        k: {c: v for c, v in r.items() if c not in columns.WALL_TIME_COLUMNS}
        for k, r in rows.items()
    }


@pytest.fixture(scope="module")
def study_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("study") / "small.yaml"
    path.write_text(SMALL_STUDY)
    return path


@pytest.fixture(scope="module")
def two_workers(study_file: Path, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("two") / "out"
    proc = _cli(str(study_file), "--out", str(out), "--workers", "2")
    assert proc.returncode == 0, proc.stderr
    assert "12 runs" in proc.stdout and "12 ok" in proc.stdout, proc.stdout
    return out


# -- end to end -------------------------------------------------------------------------------
@pytest.mark.sumo
def test_small_study_end_to_end_through_the_cli(two_workers: Path) -> None:
    rows = _rows(two_workers)
    assert set(rows) == RUN_IDS
    with (two_workers / "results.csv").open() as f:
        header = next(csv.reader(f))
    assert header == list(columns.COLUMNS)
    for r in rows.values():
        assert r["status"] == "ok", r["error"]
        assert float(r["density_realised_veh_per_km_lane"]) > 0
        assert float(r["measured_s"]) > 0
        assert int(r["steps"]) > 0
    # The three planners of a (density, seed) meet the same traffic.
    for k in (10, 25):
        for i in (0, 1):
            seeds = {
                rows[f"k{k}-{p}-s{i:03d}"]["traffic_seed"] for p in ("pf-cs", "pf-sp", "pf-oapp")
            }
            assert len(seeds) == 1
    import pyarrow.parquet as pq

    table = pq.read_table(two_workers / "results.parquet")
    assert table.num_rows == 12
    assert table.column_names == list(columns.COLUMNS)
    summary = (two_workers / "summary.md").read_text()
    for p in ("pf-cs", "pf-sp", "pf-oapp"):
        assert p in summary
    for m in aggregate.METRICS:
        png = two_workers / "plots" / f"{m.column}.png"
        assert png.is_file() and png.read_bytes()[:4] == b"\x89PNG"
    assert (two_workers / "aggregate.csv").is_file()
    assert len(list((two_workers / "results").glob("*.json"))) == 12
    # One events.csv row per emergence event, with its run id; the row's counts agree.
    with (two_workers / "events.csv").open(newline="") as f:
        reader = csv.DictReader(f)
        assert reader.fieldnames == list(columns.EVENT_COLUMNS)
        events = list(reader)
    for rid, r in rows.items():
        mine = [e for e in events if e["run_id"] == rid]
        assert len(mine) == int(r["emergence_events"])
        unsafe = sum(e["rss_violation"] == "true" for e in mine)
        assert int(r["emergences_rss_unsafe"]) == unsafe
        ahead = sum(e["rss_violation"] == "true" and float(e["lon_offset_m"]) >= 0 for e in mine)
        assert int(r["emergences_rss_unsafe_ahead"]) == ahead
        reacts = [float(e["time_to_react_s"]) for e in mine if e["time_to_react_s"]]
        assert (float(r["min_time_to_react_s"]) if r["min_time_to_react_s"] else None) == (
            min(reacts) if reacts else None
        )
    assert events, "no emergence in the small study"
    for rid in RUN_IDS:
        assert (two_workers / "runs" / rid / "summary.json").is_file()
        assert (two_workers / "runs" / rid / "traffic.rou.xml").is_file()


def test_every_result_column_is_documented() -> None:
    doc = (ROOT / "docs" / "study-format.md").read_text()
    missing = [c for c in columns.COLUMNS if f"`{c}`" not in doc]
    assert not missing


# -- determinism ------------------------------------------------------------------------------
@pytest.mark.sumo
def test_one_worker_gives_the_same_results_as_two(
    study_file: Path, two_workers: Path, tmp_path: Path
) -> None:
    out = tmp_path / "one"
    proc = _cli(str(study_file), "--out", str(out), "--workers", "1", "--quiet")
    assert proc.returncode == 0, proc.stderr
    assert _without_wall_times(_rows(out)) == _without_wall_times(_rows(two_workers))
    assert (out / "aggregate.csv").read_text() == (two_workers / "aggregate.csv").read_text()


@pytest.mark.sumo
def test_sigkill_then_resume_gives_the_same_results(
    study_file: Path, two_workers: Path, tmp_path: Path
) -> None:
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "oapp_sumo.cli.main", "study", str(study_file), "--out", str(out)]
    proc = subprocess.Popen(
        [*cmd, "--workers", "2", "--quiet"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    )
    rows_dir = out / "results"
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and proc.poll() is None:
        if rows_dir.is_dir() and len(list(rows_dir.glob("*.json"))) >= 3:
            break
        time.sleep(0.05)
    assert proc.poll() is None, "the study ended before it could be killed"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    done_before = len(list(rows_dir.glob("*.json")))
    assert 3 <= done_before < 12
    resumed = _cli(str(study_file), "--out", str(out), "--resume", "--workers", "2")
    assert resumed.returncode == 0, resumed.stderr
    match = re.search(r"\((\d+) already done, (\d+) ok", resumed.stdout)
    assert match, resumed.stdout
    assert int(match.group(1)) >= done_before
    assert int(match.group(1)) + int(match.group(2)) == 12
    rows = _rows(out)
    assert set(rows) == RUN_IDS
    assert _without_wall_times(rows) == _without_wall_times(_rows(two_workers))
    assert (out / "aggregate.csv").read_text() == (two_workers / "aggregate.csv").read_text()
    # Nothing left over from the killed study.
    assert not list(out.rglob("*.tmp"))
    assert not list((out / "runs").glob(".*.row.json"))


@pytest.mark.sumo
def test_dask_local_cluster_gives_the_same_results(
    study_file: Path, two_workers: Path, tmp_path: Path
) -> None:
    distributed = pytest.importorskip("dask.distributed")
    out = tmp_path / "dask"
    with local_cluster(distributed, processes=False) as cluster:
        address = cluster.scheduler_address
        assert address.startswith("tcp://127.0.0.1:")
        proc = _cli(
            str(study_file),
            "--out",
            str(out),
            "--executor",
            "dask",
            "--scheduler",
            address,
            "--quiet",
        )
    assert proc.returncode == 0, proc.stderr
    assert _without_wall_times(_rows(out)) == _without_wall_times(_rows(two_workers))
    assert (out / "aggregate.csv").read_text() == (two_workers / "aggregate.csv").read_text()
    for rid in RUN_IDS:  # the run files came back from the workers
        assert (out / "runs" / rid / "summary.json").is_file()


@pytest.mark.sumo
def test_report_is_redrawn_from_results_csv_alone(two_workers: Path, tmp_path: Path) -> None:
    folder = tmp_path / "report"
    folder.mkdir()
    (folder / "results.csv").write_bytes((two_workers / "results.csv").read_bytes())
    proc = _cli("--report", str(folder))
    assert proc.returncode == 0, proc.stderr
    assert "drawing process failed" not in proc.stderr, proc.stderr
    assert (folder / "aggregate.csv").read_text() == (two_workers / "aggregate.csv").read_text()
    assert (folder / "summary.md").read_text() == (two_workers / "summary.md").read_text()
    assert (folder / "safety.md").read_text() == (two_workers / "safety.md").read_text()
    # a plot per metric and the histogram of the minimum TTC (safety.md)
    assert len(list((folder / "plots").glob("*.png"))) == len(aggregate.METRICS) + 1
    assert (folder / "plots" / "min_ttc_hist.png").is_file()
    # half the plots were drawn in a fork of the command; in one process, the same pixels
    alone = tmp_path / "alone"
    alone.mkdir()
    (alone / "results.csv").write_bytes((two_workers / "results.csv").read_bytes())
    proc = _cli("--report", str(alone), env={**os.environ, "OAPP_SUMO_FORK": "0"})
    assert proc.returncode == 0, proc.stderr
    for png in (folder / "plots").glob("*.png"):
        assert png.read_bytes() == (alone / "plots" / png.name).read_bytes(), png.name


@pytest.mark.sumo
def test_a_folder_with_results_needs_resume_and_the_same_study(
    study_file: Path, two_workers: Path, tmp_path: Path
) -> None:
    proc = _cli(str(study_file), "--out", str(two_workers))
    assert_user_error(proc, "already holds a study", "--resume")
    other = tmp_path / "other.yaml"
    other.write_text(SMALL_STUDY.replace("seeds: 2", "seeds: 3"))
    proc = _cli(str(other), "--out", str(two_workers), "--resume")
    assert_user_error(proc, "different study", "seeds")


# -- failures, forced lane changes ------------------------------------------------------------
FAILING_PLANNER = """\
from oapp_sumo.planning.planner import Planner


class Failing(Planner):
    name = "failing"

    def plan(self, inp):
        raise RuntimeError("planner failed on purpose")
"""


@pytest.mark.sumo
def test_a_failed_run_is_recorded_and_the_study_goes_on(tmp_path: Path) -> None:
    (tmp_path / "failing_planner.py").write_text(FAILING_PLANNER)
    path = tmp_path / "fail.yaml"
    path.write_text(
        SMALL_STUDY.replace("[10, 25]", "[10]")
        .replace("[pf-cs, pf-sp, pf-oapp]", "[pf-cs, 'failing_planner:Failing']")
        .replace("seeds: 2", "seeds: 1")
    )
    env = {**os.environ, "PYTHONPATH": str(tmp_path)}
    proc = _cli(str(path), "--out", str(tmp_path / "out"), "--quiet", env=env)
    assert proc.returncode == 0, proc.stderr
    rows = _rows(tmp_path / "out")
    assert rows["k10-pf-cs-s000"]["status"] == "ok"
    failed = rows["k10-Failing-s000"]
    assert failed["status"] == "error"
    assert "planner failed on purpose" in failed["error"]
    assert "planner failed on purpose" in (tmp_path / "out" / "summary.md").read_text()


FIXED_PLANNER = """\
from oapp_sumo.planning.planner import PFPlanner


class Failing(PFPlanner):
    pass
"""


@pytest.mark.sumo
def test_resume_retry_failed_reruns_only_the_failed_run(tmp_path: Path) -> None:
    module = tmp_path / "failing_planner.py"
    module.write_text(FAILING_PLANNER)
    path = tmp_path / "retry.yaml"
    path.write_text(
        SMALL_STUDY.replace("[10, 25]", "[10]")
        .replace("[pf-cs, pf-sp, pf-oapp]", "[pf-cs, 'failing_planner:Failing']")
        .replace("seeds: 2", "seeds: 1")
    )
    env = {**os.environ, "PYTHONPATH": str(tmp_path), "PYTHONDONTWRITEBYTECODE": "1"}
    out = tmp_path / "out"
    proc = _cli(str(path), "--out", str(out), "--quiet", env=env)
    assert proc.returncode == 0, proc.stderr
    first = _rows(out)
    assert first["k10-Failing-s000"]["status"] == "error"
    assert first["k10-pf-cs-s000"]["status"] == "ok"
    module.write_text(FIXED_PLANNER)  # the user fixes the planner
    # --resume alone keeps the failed row: nothing is rerun
    proc = _cli(str(path), "--out", str(out), "--resume", "--quiet", env=env)
    assert proc.returncode == 0, proc.stderr
    assert _rows(out) == first
    # --resume --retry-failed reruns the failed run, and only it
    proc = _cli(str(path), "--out", str(out), "--resume", "--retry-failed", "--quiet", env=env)
    assert proc.returncode == 0, proc.stderr
    again = _rows(out)
    assert set(again) == set(first)
    assert again["k10-Failing-s000"]["status"] == "ok", again["k10-Failing-s000"]["error"]
    assert int(again["k10-Failing-s000"]["steps"]) > 0
    assert again["k10-pf-cs-s000"] == first["k10-pf-cs-s000"]  # wall times included: not rerun
    assert "planner failed on purpose" not in (out / "summary.md").read_text()


@pytest.mark.sumo
@pytest.mark.parametrize("lateral_resolution", ["null", "0.25"], ids=["default", "sublane"])
def test_forced_two_lane_changes_are_continuous_and_include_cut_ins(
    tmp_path: Path, lateral_resolution: str
) -> None:
    path = tmp_path / "lc.yaml"
    path.write_text(
        f"""\
name: lanechanges
seed: 3
road: {{network: {NETWORK}, length_m: 800.0}}
densities_veh_per_km_lane: [15, 30]
planners: [pf-oapp]
seeds: 2
warmup_s: 4.0
duration_s: 12.0
lateral_resolution_m: {lateral_resolution}
lane_changes: {{rate_per_veh_h: 1000.0, cut_in_share: 0.7}}
outputs: {{fcd: xml.gz, trace: true}}
"""
    )
    out = tmp_path / "out"
    proc = _cli(str(path), "--out", str(out), "--quiet")
    assert proc.returncode == 0, proc.stderr
    kinds = []
    checked = 0
    for rid, row in _rows(out).items():
        assert row["status"] == "ok", row["error"]
        run = out / "runs" / rid
        events = json.loads((run / "lane_changes.json").read_text())["events"]
        assert int(row["forced_lane_changes"]) == len(events)
        if not events:
            continue
        with gzip.open(run / "fcd.xml.gz") as f:
            fcd = ET.parse(f).getroot()
        with (run / "trace.csv").open() as f:
            ego_lane = {
                round(float(r["time_s"]), 2): int(r["lane_index"]) for r in csv.DictReader(f)
            }
        for ev in events:
            kinds.append(ev["kind"])
            assert abs(ev["to_lane"] - ev["from_lane"]) == 2
            if ev["kind"] == "cut_in":
                assert ev["to_lane"] == ego_lane[round(ev["time_s"], 2)]
                assert ev["ahead_of_ego_m"] > 0
            t, y = [], []
            for step in fcd.iter("timestep"):
                for v in step.iter("vehicle"):
                    if v.get("id") == ev["vehicle"]:
                        t.append(float(step.get("time")))
                        y.append(float(v.get("y")))
            t, y = np.array(t), np.array(y)
            during = (t >= ev["time_s"]) & (t <= ev["time_s"] + 6.0)
            if during.sum() < 2:  # the run ended right after the event
                continue
            # Continuous: at most lateral speed x step length per step (FCD has 4 decimals).
            assert np.abs(np.diff(y[during])).max() <= ev["lateral_speed_mps"] * 0.05 + 2e-3
            checked += 1
            # Two lanes (3.5 m each) to the target lane's centre, if the run went on.
            if t[-1] >= ev["time_s"] + 5.0:
                assert y[during][-1] == pytest.approx(3.5 * ev["to_lane"], abs=0.05)
    assert checked >= 3
    assert "cut_in" in kinds
    assert "lane_change" in kinds
    # The option decides SUMO's lane-change model (SUMO's own command line, config.yaml).
    sumo_args = yaml.safe_load((run / "config.yaml").read_text())["sumo_args"]
    if lateral_resolution == "null":
        assert "--lateral-resolution" not in sumo_args
        assert sumo_args[sumo_args.index("--lanechange.duration") + 1] == "3.5"
    else:
        assert sumo_args[sumo_args.index("--lateral-resolution") + 1] == "0.25"
        assert "--lanechange.duration" not in sumo_args


# -- bad study files --------------------------------------------------------------------------
BAD = [
    ("densities_veh_per_km_lane: [10, 25]", "densities_veh_per_km_lane: []", "at least one"),
    ("[pf-cs, pf-sp, pf-oapp]", "[pf-cs, pf-fast]", "planners[1]"),
    ("rate_per_veh_h: 300.0", "rate_per_veh_h: -1.0", "lane_changes.rate_per_veh_h"),
    ("seeds: 2", "seeds: 0", "seeds"),
    ("seeds: 2", "seeds: 2\nseeds_per_cell: 3", "unknown key 'seeds_per_cell'"),
    ("[10, 25]", "[10, 10]", "repeat"),
    ("[10, 25]", "[10, -5]", "densities_veh_per_km_lane"),
    ("[10, 25]", "[10, '25']", "densities_veh_per_km_lane[1]"),
    ("length_m: 500.0", "length_m: 300.0", "road.length_m"),
    ("length_m: 500.0", "length_m: 9000.0", "road.length_m"),
    ("straight.net.xml", "nowhere.net.xml", "road.network"),
    ("{start_pos_m: 60.0}", "{start_pos_m: 60.0, lane: 3}", "ego.lane"),
    ("seeds: 2", "seeds: 2\ntraffic: {truck_share: 1.5}", "traffic.truck_share"),
    (
        "rate_per_veh_h: 300.0",
        "rate_per_veh_h: 3.0, lateral_speed_mps: {mean: 20.0, min: 1.0, max: 30.0}",
        "lane_changes.lateral_speed_mps",
    ),
    ("seeds: 2", "seeds: 2\noutputs: {fcd: csv}", "outputs.fcd"),
    ("seeds: 2", "seeds: 2\nlateral_resolution_m: 0", "lateral_resolution_m"),
    ("name: small", "name: 'a b'", "name"),
]


@pytest.mark.parametrize(("old", "new", "word"), BAD, ids=[b[2] for b in BAD])
def test_bad_study_files_are_rejected_with_one_line(
    tmp_path: Path, old: str, new: str, word: str
) -> None:
    assert old in SMALL_STUDY
    path = tmp_path / "bad.yaml"
    path.write_text(SMALL_STUDY.replace(old, new, 1))
    assert_user_error(_cli(str(path), "--out", str(tmp_path / "out")), "bad.yaml", word)
    assert not (tmp_path / "out").exists()


def test_sl2015_vtypes_need_the_sublane_model(tmp_path: Path) -> None:
    """SUMO runs SL2015 without the sublane model but it misbehaves: the default refuses it."""
    from oapp_sumo.studies.density.schema import load_study

    vtypes = tmp_path / "sl.add.xml"
    vtypes.write_text(
        traffic.TRAFFIC_VTYPES.read_text().replace(
            'id="traffic_car"', 'id="traffic_car" laneChangeModel="SL2015"'
        )
    )
    path = tmp_path / "sl.yaml"
    path.write_text(SMALL_STUDY + f"traffic: {{vtypes: {vtypes}}}\n")
    assert_user_error(
        _cli(str(path), "--out", str(tmp_path / "out")), "sl.yaml", "traffic.car_type", "SL2015"
    )
    path.write_text(SMALL_STUDY + f"traffic: {{vtypes: {vtypes}}}\nlateral_resolution_m: 0.25\n")
    assert load_study(path).lateral_resolution_m == 0.25


@pytest.mark.parametrize(
    ("args", "word"),
    [
        (["--quick"], "no 'quick' section"),
        (["--executor", "dask"], "--scheduler"),
        (["--scheduler", "tcp://127.0.0.1:1"], "--executor dask"),
        (["--retry-failed"], "--resume"),
    ],
)
def test_bad_command_lines_are_rejected_with_one_line(
    study_file: Path, tmp_path: Path, args: list[str], word: str
) -> None:
    assert_user_error(_cli(str(study_file), "--out", str(tmp_path / "o"), *args), word)


def test_missing_study_file_and_report_folder(tmp_path: Path) -> None:
    assert_user_error(_cli(str(tmp_path / "nope.yaml")), "nope.yaml", "not found")
    assert_user_error(_cli("--report", str(tmp_path)), "no results.csv")
    assert_user_error(_cli(), "give a study file")


# -- pieces without SUMO ----------------------------------------------------------------------
def test_run_seeds_come_from_the_run_key_not_from_python_hash() -> None:
    assert specs.derive_seed(0, "traffic", 10.0, 0) == specs.derive_seed(0, "traffic", 10, 0)
    assert specs.derive_seed(0, "traffic", 10.0, 0) == 1_999_244_345
    seeds = {
        specs.derive_seed(s, t, k, i)
        for s in (0, 1)
        for t in ("traffic", "sumo")
        for k in (10.0, 20.0)
        for i in (0, 1)
    }
    assert len(seeds) == 16
    assert all(0 <= s < 2**31 for s in seeds)


def test_traffic_plan_is_seeded_and_at_the_target_density() -> None:
    road = sumo_files.read_road(NETWORK, length_m=1000.0)
    cfg = traffic.TrafficConfig()
    car = sumo_files.read_vtype(traffic.TRAFFIC_VTYPES, "traffic_car", "k")
    truck = sumo_files.read_vtype(traffic.TRAFFIC_VTYPES, "traffic_truck", "k")
    ego = sumo_files.read_vtype(traffic.EGO_VTYPES, "ego", "k")

    def plan(seed: int) -> str:
        p = traffic.plan_traffic(
            road,
            20.0,
            cfg,
            car,
            truck,
            ego,
            ego_lane=1,
            ego_start_pos_m=100.0,
            end_s=30.0,
            rng=np.random.default_rng(seed),
        )
        # 20 per lane and km, less the grid car that gave its place to the slot car (and any
        # that would stick out at the road's ends).
        assert 20 * 3 - 4 <= p.initial_count <= 20 * 3 - 1
        assert p.ego_lane == 1
        slot = [v for v in p.vehicles if v.id == traffic.SLOT_ID]
        assert len(slot) == 1 and slot[0].lane == 1 and slot[0].depart_pos_m == 100.0
        assert all(v.lane in cfg.truck_lanes for v in p.vehicles if v.vtype == truck.id)
        departs = [v.depart_s for v in p.vehicles]
        assert departs == sorted(departs)
        return traffic.plan_routes_xml(p, road)

    assert plan(1) == plan(1)
    assert plan(1) != plan(2)
    ET.fromstring(plan(1).split("\n", 1)[1])  # well-formed XML


def test_statistics_known_values() -> None:
    e = aggregate.wilson(0, 10)
    assert (e.mean, e.low) == (0.0, 0.0)
    assert e.high == pytest.approx(0.2775, abs=1e-4)
    e = aggregate.wilson(5, 10)
    assert (e.low, e.high) == (pytest.approx(0.2366, abs=1e-4), pytest.approx(0.7634, abs=1e-4))
    e = aggregate.mean_ci([1.0, 2.0, 3.0, None])
    assert e.n == 3 and e.mean == 2.0
    assert e.high - e.mean == pytest.approx(4.302653 / 3**0.5, rel=1e-6)
    e = aggregate.ratio_ci([2.0, 4.0], [1.0, 2.0])
    assert e.mean == 2.0 and e.low == e.high == 2.0
    assert np.isnan(aggregate.mean_ci([4.0]).low)


def test_clean_partial_removes_temporary_files_of_every_folder(tmp_path: Path) -> None:
    from oapp_sumo.studies.density.store import ResultStore

    store = ResultStore(tmp_path)
    left = [
        tmp_path / ".results.parquet.x1.tmp",  # killed while consolidating
        tmp_path / ".events.csv.x2.tmp",
        tmp_path / "results" / ".k10-pf-sp-s000.json.x3.tmp",
        tmp_path / "events" / ".k10-pf-sp-s000.json.x4.tmp",
    ]
    for p in left:
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text("partial")
    store.clean_partial()
    assert not [p for p in left if p.exists()]


def test_rows_carry_their_events_to_events_csv(tmp_path: Path) -> None:
    from oapp_sumo.studies.density.store import ResultStore

    store = ResultStore(tmp_path)
    event = {"run_id": "k10-pf-sp-s000", "vehicle": "v1", "time_s": 3.5, "rss_violation": True}
    store.write_row({"run_id": "k10-pf-sp-s000", "status": "ok", columns.EVENTS_KEY: [event]})
    store.write_row({"run_id": "k10-pf-sp-s001", "status": "ok"})
    rows = store.consolidate(["k10-pf-sp-s000", "k10-pf-sp-s001"])
    assert all(columns.EVENTS_KEY not in r for r in rows)
    with (tmp_path / "events.csv").open(newline="") as f:
        events = list(csv.DictReader(f))
    assert [(e["run_id"], e["vehicle"], e["time_s"], e["rss_violation"]) for e in events] == [
        ("k10-pf-sp-s000", "v1", "3.5", "true")
    ]
    assert "emergence_event_rows" not in (tmp_path / "results.csv").read_text()


def test_study_files_get_the_mode_the_umask_gives(tmp_path: Path) -> None:
    import os
    import stat

    from oapp_sumo.config.files import atomic_write_bytes

    old = os.umask(0o022)
    try:
        atomic_write_bytes(tmp_path / "a.json", b"{}")
        (tmp_path / "plain.json").write_bytes(b"{}")
    finally:
        os.umask(old)
    mode = stat.S_IMODE((tmp_path / "a.json").stat().st_mode)
    assert mode == stat.S_IMODE((tmp_path / "plain.json").stat().st_mode) == 0o644


def test_a_second_study_into_a_folder_in_use_is_refused(tmp_path: Path) -> None:
    import fcntl

    path = tmp_path / "one.yaml"
    path.write_text(
        SMALL_STUDY.replace("[10, 25]", "[10]")
        .replace("[pf-cs, pf-sp, pf-oapp]", "[pf-cs]")
        .replace("seeds: 2", "seeds: 1")
        .replace("duration_s: 8.0", "duration_s: 1.0")
    )
    out = tmp_path / "out"
    out.mkdir()
    with (out / ".lock").open("a") as held:  # a study running in another process holds it
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
        proc = _cli(str(path), "--out", str(out), "--quiet")
        assert_user_error(proc, str(out), "in use")
        assert not (out / "results").exists()
    proc = _cli(str(path), "--out", str(out), "--quiet")  # released: the study runs
    assert proc.returncode == 0, proc.stderr


def test_runs_have_a_default_timeout_and_null_switches_it_off(tmp_path: Path) -> None:
    from oapp_sumo.studies.density.schema import load_study

    path = tmp_path / "small.yaml"
    path.write_text(SMALL_STUDY)
    assert load_study(path).run_timeout_s == 1800.0
    path.write_text(SMALL_STUDY + "run_timeout_s: null\n")
    assert load_study(path).run_timeout_s is None
