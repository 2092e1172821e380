"""A user's own SUMO configuration: kept as it is, plus only what the ego needs."""

from __future__ import annotations

import csv
import itertools
import json
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import assert_user_error, run_cli

from oapp_sumo.config.scenario import (
    DEFAULT_OFF_ROAD_END_M,
    EgoConfig,
    load_scenario,
    scenario_from_sumocfg,
)
from oapp_sumo.sim.sumo_cli import sumo_arguments

ROOT = Path(__file__).resolve().parents[1]
ZOO = ROOT / "oapp_sumo" / "data" / "zoo"
PUBLIC = ROOT / "tests" / "data" / "public"
TWO_LANE = ZOO / "two-lane" / "two-lane.sumocfg"


_cli = run_cli


def _options(args: list[str]) -> set[str]:
    return {a for a in args if a.startswith("-")}


def test_sumocfg_keeps_its_own_traffic_settings(tmp_path: Path) -> None:
    sc = scenario_from_sumocfg(TWO_LANE, "ego", "pf-oapp")
    assert sc.step_length_s == 0.1  # the configuration's step, for the runner
    args = sumo_arguments(sc, sc.seed, tmp_path, None)
    opts = _options(args)
    for forced in ("--lateral-resolution", "--step-length", "--seed", "--time-to-teleport"):
        assert forced not in opts, args
    # what the ego needs
    i = args.index("--collision.action")
    assert args[i + 1] == "warn"
    assert args[args.index("--collision.mingap-factor") + 1] == "0"
    assert args[args.index("--collision.check-junctions") + 1] == "true"
    assert args[args.index("--device.ssm.explicit") + 1] == "ego"


def test_sumocfg_gets_a_seed_only_when_asked(tmp_path: Path) -> None:
    sc = scenario_from_sumocfg(TWO_LANE, "ego", "pf-oapp")
    args = sumo_arguments(sc, 7, tmp_path, None)
    assert args[args.index("--seed") + 1] == "7"


def test_sumocfg_values_are_read(tmp_path: Path) -> None:
    cfg = tmp_path / "c.sumocfg"
    cfg.write_text(
        '<configuration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">'
        '<time><step-length value=".2"/></time>'
        '<processing><lateral-resolution value="0.8"/></processing>'
        '<random_number><seed value="5"/></random_number></configuration>'
    )
    sc = scenario_from_sumocfg(cfg, "ego", "pf-oapp")
    assert (sc.step_length_s, sc.lateral_resolution_m, sc.seed) == (0.2, 0.8, 5)
    assert not {"--step-length", "--lateral-resolution", "--seed"} & _options(
        sumo_arguments(sc, sc.seed, tmp_path, None)
    )
    bare = tmp_path / "bare.sumocfg"
    bare.write_text("<configuration/>")
    sc = scenario_from_sumocfg(bare, "ego", "pf-oapp")
    assert (sc.step_length_s, sc.lateral_resolution_m) == (1.0, None)  # SUMO's defaults


@pytest.mark.sumo
def test_run_of_a_zoo_sumocfg_uses_its_step(tmp_path: Path) -> None:
    out = tmp_path / "out"
    proc = _cli("run", str(TWO_LANE), "--ego", "ego", "--end", "3", "--out", str(out), "--quiet")
    assert proc.returncode == 0, proc.stderr
    with (out / "trace.csv").open() as f:
        times = [float(row["time_s"]) for row in csv.DictReader(f)]
    assert len(times) > 10
    steps = {round(b - a, 9) for a, b in itertools.pairwise(times)}
    assert steps == {0.1}


def test_scenario_yaml_with_a_sumocfg(tmp_path: Path) -> None:
    from oapp_sumo.config.scenario import load_scenario

    plain = tmp_path / "plain.yaml"
    plain.write_text(f"sumocfg: {TWO_LANE}\n")
    sc = load_scenario(plain)
    assert (sc.step_length_s, sc.lateral_resolution_m) == (0.1, None)
    assert "--step-length" not in sumo_arguments(sc, sc.seed, tmp_path, None)
    asks = tmp_path / "asks.yaml"
    asks.write_text(f"sumocfg: {TWO_LANE}\nstep_length_s: 0.05\nlateral_resolution_m: 0.25\n")
    args = sumo_arguments(load_scenario(asks), 42, tmp_path, None)
    assert args[args.index("--step-length") + 1] == "0.05"
    assert args[args.index("--lateral-resolution") + 1] == "0.25"


CONFIGS = sorted(
    [*ZOO.glob("*/*.sumocfg"), *PUBLIC.glob("*/*.sumocfg")], key=lambda p: p.parent.name
)

_DELTA_T = """
import sys
from pathlib import Path
from oapp_sumo.config.scenario import (
    DEFAULT_OFF_ROAD_END_M,
    EgoConfig,
    load_scenario,
    scenario_from_sumocfg,
)
from oapp_sumo.sim.sumo_adapter import SumoAdapter
from oapp_sumo.sim.sumo_cli import sumo_arguments
sc = scenario_from_sumocfg(Path(sys.argv[1]), "ego", "pf-oapp")
with SumoAdapter() as sumo:
    sumo.start(sumo_arguments(sc, sc.seed, Path(sys.argv[2]), None))
    print(sc.step_length_s, sumo.step_length_s())
"""


@pytest.mark.sumo
@pytest.mark.parametrize("cfg", CONFIGS, ids=lambda p: p.parent.name)
def test_step_length_read_from_the_config_is_sumos(cfg: Path, tmp_path: Path) -> None:
    proc = subprocess.run(
        [sys.executable, "-c", _DELTA_T, str(cfg), str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    ours, sumos = map(float, proc.stdout.split())
    assert ours == sumos


def _user_error(proc: subprocess.CompletedProcess[str], *words: str) -> str:
    assert proc.returncode == 2, proc.stdout + proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    for w in words:
        assert w in lines[0], lines[0]
    return lines[0]


@pytest.mark.parametrize(
    ("name", "text"),
    [
        ("a.cfg", "<configuration/>"),
        ("b.xml", '<?xml version="1.0"?>\n<!-- c -->\n<sumoConfiguration/>'),
        ("c", "<configuration><input/></configuration>"),
        ("d.sumocfg", '<configuration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"/>'),
    ],
)
def test_any_sumo_configuration_is_recognised_by_content(
    tmp_path: Path, name: str, text: str
) -> None:
    path = tmp_path / name
    path.write_text(text)
    _user_error(_cli("run", str(path)), name, "--ego")  # a SUMO configuration needs --ego


def test_a_scenario_yaml_is_recognised_by_content(tmp_path: Path) -> None:
    path = tmp_path / "scenario.txt"
    path.write_text("step_lenght_s: 0.1\n")
    _user_error(_cli("run", str(path)), "scenario.txt", "unknown key 'step_lenght_s'")


@pytest.mark.parametrize(
    ("name", "text"),
    [
        ("routes.sumocfg", "<routes/>"),
        ("notes.txt", "just some words\n"),
        ("broken.cfg", "<configuration><input></configuration>"),
        ("empty.cfg", ""),
        ("bin.dat", "\x00\x01\x02"),
    ],
)
def test_anything_else_is_one_line_naming_file_and_allowed(
    tmp_path: Path, name: str, text: str
) -> None:
    path = tmp_path / name
    path.write_text(text)
    _user_error(_cli("run", str(path), "--ego", "x"), name, "SUMO configuration", "scenario")


@pytest.mark.sumo
def test_relative_outputs_are_relative_to_the_working_directory(tmp_path: Path) -> None:
    # the configuration lives elsewhere (SUMO would resolve against its folder)
    proc = _cli(
        "run",
        str(TWO_LANE),
        "--ego",
        "ego",
        "--end",
        "2",
        "--out",
        "out",
        "--fcd",
        "fcd.xml",
        "--quiet",
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr
    for name in ("summary.json", "trace.csv", "ssm.xml"):
        assert (tmp_path / "out" / name).is_file(), name
    assert (tmp_path / "fcd.xml").stat().st_size > 0
    assert not (TWO_LANE.parent / "out").exists()
    assert not (TWO_LANE.parent / "fcd.xml").exists()


def _chatty_config(tmp_path: Path) -> Path:
    z = TWO_LANE.parent
    cfg = tmp_path / "chatty.sumocfg"
    cfg.write_text(
        f"""<configuration>
  <input>
    <net-file value="{z / "two-lane.net.xml"}"/><route-files value="{z / "two-lane.rou.xml"}"/>
  </input>
  <time><step-length value="0.1"/></time>
  <report>
    <verbose value="true"/><print-options value="true"/>
    <duration-log.statistics value="true"/><step-log.period value="1"/>
  </report>
</configuration>
"""
    )
    return cfg


@pytest.mark.sumo
def test_quiet_stays_quiet_when_the_config_is_verbose(tmp_path: Path) -> None:
    cfg = _chatty_config(tmp_path)
    proc = _cli(
        "run", str(cfg), "--ego", "ego", "--end", "2", "--out", "out", "--quiet", cwd=tmp_path
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == ""


def test_summary_line_names_the_end_and_copes_with_a_run_without_steps() -> None:
    from oapp_sumo.cli.main import summary_line

    summary = {
        "planner": "pf-oapp",
        "steps": 0,
        "sim_time_s": 3.5,
        "wall_time_s": 0.1,
        "collisions": 0,
        "max_lateral_deviation_m": 0.0,
        "min_speed_mps": None,
        "end_reason": "ego_never_departed",
    }
    line = summary_line(summary, Path("out"))
    assert "\n" not in line
    assert "ego_never_departed" in line and "3.50 s" in line and "out" in line


@pytest.mark.sumo
def test_a_run_ends_with_one_summary_line(tmp_path: Path) -> None:
    proc = _cli("run", str(TWO_LANE), "--ego", "ego", "--end", "2", "--out", str(tmp_path / "o"))
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert len(lines) == 1, proc.stdout
    assert "end_time" in lines[0] and "2.00 s" in lines[0] and "collisions 0" in lines[0]


@pytest.mark.sumo
def test_summary_line_also_when_the_ego_never_departed(tmp_path: Path) -> None:
    out = tmp_path / "o"
    proc = _cli("run", str(TWO_LANE), "--ego", "nobody", "--end", "1", "--out", str(out))
    assert proc.returncode == 2
    assert "never departed" in proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert len(lines) == 1, proc.stdout
    reason = json.loads((out / "summary.json").read_text())["end_reason"]
    assert reason in lines[0] and "1.00 s" in lines[0]


@pytest.mark.parametrize("value", ["../../x", "''", "-dash", "a b"])
def test_scenario_name_is_checked_like_a_study_name(tmp_path: Path, value: str) -> None:
    import yaml

    root = Path(__file__).resolve().parents[1]
    path = tmp_path / "named.yaml"
    path.write_text(
        f"name: {value}\n"
        f"network: {root / 'networks/straight/straight.net.xml'}\n"
        f"routes: [{root / 'routes/paper-occlusion.rou.xml'}]\n"
    )
    proc = run_cli("run", str(path), "--end", "1", cwd=tmp_path)
    shown = repr(yaml.safe_load(value))
    assert_user_error(proc, "named.yaml", "'name'", shown, "letters, digits")
    assert not (tmp_path / "runs").exists() and not list(tmp_path.parent.glob("x-*"))


def test_a_sumocfg_with_an_odd_file_name_gets_an_allowed_scenario_name(tmp_path: Path) -> None:
    cfg = tmp_path / "-my run.sumocfg"
    cfg.write_text("<configuration/>")
    assert scenario_from_sumocfg(cfg, "ego", "pf-oapp").name == "my_run"


@pytest.mark.parametrize(
    ("text", "expected"),
    [("", DEFAULT_OFF_ROAD_END_M), ("off_road_end_m: null", None), ("off_road_end_m: 30", 30.0)],
)
def test_ego_off_road_end_is_read(tmp_path: Path, text: str, expected: float | None) -> None:
    path = tmp_path / "s.yaml"
    path.write_text(
        f"network: {ROOT / 'networks/straight/straight.net.xml'}\n"
        f"routes: [{ROOT / 'routes/paper-occlusion.rou.xml'}]\n"
        f"ego: {{{text}}}\n"
    )
    assert load_scenario(path).ego.off_road_end_m == expected


def test_the_road_departure_end_defaults_to_today_and_the_paper_scenario_has_none() -> None:
    assert EgoConfig().off_road_end_m == DEFAULT_OFF_ROAD_END_M == 0.9
    assert scenario_from_sumocfg(TWO_LANE, "ego", "pf-oapp").ego.off_road_end_m == 0.9
    paper = load_scenario(ROOT / "scenarios/paper-occlusion.yaml")
    assert paper.ego.off_road_end_m is None  # as in the paper: its cars drove on off the road
    with pytest.raises(ValueError, match=r"off_road_end_m must be in \[0, 1000\]"):
        EgoConfig(off_road_end_m=1001.0)


def _left_drop_run(tmp_path: Path, depart_lane: int) -> subprocess.CompletedProcess[str]:
    """A hand-drawn network whose two kept lanes of four jump 6.4 m sideways in the junction
    at a 6 degree bend (``tests/data/road_nets/build.py``'s left_drop, bent); the ego alone,
    at 30 m/s in SUMO lane ``depart_lane``."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "road_nets_build", Path(__file__).parent / "data" / "road_nets" / "build.py"
    )
    assert spec is not None and spec.loader is not None
    build = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(build)
    nodes = build._nodes(("a", 0, 0), ("b", 600, 0), ("c", 1200, 60))
    edges = (
        '<edge id="A" from="a" to="b" numLanes="4" width="3.2"/>'
        '<edge id="B" from="b" to="c" numLanes="2" width="3.2"/>'
    )
    kept = "".join(f'<connection from="A" to="B" fromLane="{k}" toLane="{k}"/>' for k in (0, 1))
    build.build("left-drop", nodes, edges, kept, tmp_path)
    (tmp_path / "r.rou.xml").write_text(
        '<routes><vType id="car" vClass="passenger" length="4.5"/><vehicle id="ego" '
        f'type="car" depart="0" departLane="{depart_lane}" departSpeed="30">'
        '<route edges="A B"/></vehicle></routes>'
    )
    cfg = tmp_path / "s.sumocfg"
    cfg.write_text(
        '<configuration><input><net-file value="left-drop.net.xml"/><route-files '
        'value="r.rou.xml"/></input><time><step-length value="0.1"/></time></configuration>'
    )
    out = tmp_path / f"run{depart_lane}"
    return run_cli("run", str(cfg), "--ego", "ego", "--end", "60", "--out", str(out), "--quiet")


@pytest.mark.sumo
def test_leaving_the_road_at_a_lane_jump_of_the_network_says_so(tmp_path: Path) -> None:
    proc = _left_drop_run(tmp_path, 0)
    summary = json.loads((tmp_path / "run0" / "summary.json").read_text())
    assert summary["end_reason"] == "left_road", summary["end_reason"]
    jumps = summary["lane_jumps_before_leaving_road"]
    assert {(j["from_lane"], j["to_lane"]) for j in jumps} == {("A_0", "B_0"), ("A_1", "B_1")}
    assert all(j["sideways_m"] > 6.0 and 0.0 < j["before_m"] < 20.0 for j in jumps), jumps
    (line,) = proc.stderr.strip().splitlines()
    assert line.startswith("oapp-sumo: warning: scenario 's': the ego left the road "), line
    assert "(and 1 more there), connected 6.4 m sideways" in line, line
    # from the other kept lane it stays on the road: nothing said
    proc = _left_drop_run(tmp_path, 1)
    summary = json.loads((tmp_path / "run1" / "summary.json").read_text())
    assert summary["end_reason"] == "end_of_route"
    assert summary["lane_jumps_before_leaving_road"] == []
    assert proc.stderr == ""
