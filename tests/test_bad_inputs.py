"""The catalogue of bad inputs and faults: each is one line on stderr naming the file, the
key or option and the value, with exit status 2 (the user's input) or 1 (the planner's
fault, a full disk), and never a traceback (``docs/errors.md`` lists the error classes).

Each row of :data:`CASES` writes its files into a fresh folder, runs ``oapp-sumo`` as a user
does (a process of its own, two at a time) and checks the status and the words of the one
line.
"""

from __future__ import annotations

import csv
import itertools
import json
import shutil
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import pytest
from helpers import assert_user_error, run_cli

ROOT = Path(__file__).resolve().parents[1]
TESTS = Path(__file__).resolve().parent
NET = ROOT / "networks/straight/straight.net.xml"
VTYPES = ROOT / "routes/vtypes.add.xml"
ROUTES = ROOT / "routes/paper-occlusion.rou.xml"
STUDY = ROOT / "scenarios/density-study.yaml"

#: a valid scenario (the paper's, with absolute paths); rows append keys or edit it
BASE = f"network: {NET}\nadditional: [{VTYPES}]\nroutes: [{{routes}}]\n"
EGO_ROUTE = 'departLane="0" departPos="12.25"\n             departPosLat="center" departSpeed="30"'


def _routes(**replace: str) -> str:
    text = ROUTES.read_text(encoding="utf-8")
    for old, new in replace.items():
        assert old in text
        text = text.replace(old, new)
    return text


def scenario(body: str = "", routes: str | None = None) -> str:
    """A scenario file's text: the paper's inputs and ``body``."""
    return BASE.format(routes=routes or ROUTES) + body


PLANNER = f"extends: {ROOT / 'controllers/pf-oapp.yaml'}\n"


@dataclass(frozen=True)
class Case:
    """One bad input: files to write ({tmp} is the folder), the command line, the exit
    status and the words its one line must hold."""

    id: str
    args: tuple[str, ...]
    words: tuple[str, ...]
    files: dict[str, str | bytes] = field(default_factory=dict)
    status: int = 2


def case(id: str, args: str, words: str, status: int = 2, **files):
    """``args`` and ``words`` are split on ' | '; file names use '__' for '.'."""
    return Case(
        id,
        tuple(args.split(" | ")),
        tuple(w for w in words.split(" | ") if w),
        {k.replace("__", "."): v for k, v in files.items()},
        status,
    )


RUN = "run | {tmp}/s.yaml | --quiet | --out | {tmp}/out"
# a table, one case per entry
# fmt: off
CASES = [
    # -- YAML itself ----------------------------------------------------------------------
    case("yaml-duplicate-key", RUN, "s.yaml | line 5 | 'duration_s' given twice",
         s__yaml=scenario("duration_s: 5\nduration_s: 6\n")),
    case("yaml-duplicate-nested-key", RUN, "s.yaml | 'range_m' given twice",
         s__yaml=scenario("sensor:\n  range_m: 100\n  range_m: 200\n")),
    case("yaml-deeply-nested-list", RUN, "s.yaml | nested more than 50 levels",
         s__yaml="a: " + "[" * 5000 + "]" * 5000 + "\n"),
    case("yaml-deeply-nested-map", RUN, "s.yaml | nested more than 50 levels",
         s__yaml="name: x\nsensor: " + "{a: " * 3000 + "1" + "}" * 3000 + "\n"),
    case("yaml-latin1", RUN, "s.yaml | not UTF-8 | 0xe9 | save the scenario as UTF-8",
         s__yaml="name: caf\xe9\n".encode("latin-1")),
    case("yaml-not-closed", RUN, "s.yaml | not valid YAML | line",
         s__yaml=scenario("sensor: {range_m: 100\n")),
    case("yaml-truncated-mid-key", RUN, "s.yaml | not valid YAML",
         s__yaml=scenario("ego: {id: 'eg")),
    case("yaml-top-level-list", RUN, "s.yaml | top level must be a mapping | list",
         s__yaml="- 1\n- 2\n"),
    case("yaml11-float-1.0e6", RUN, "s.yaml | 'duration_s' | '1.0e6' | write it as 1.0e+6",
         s__yaml=scenario("duration_s: 1.0e6\n")),
    case("yaml11-float-1e3-in-optional", RUN, "'events[0].speed_mps' | write it as 1.0e+3",
         s__yaml=scenario("events: [{vehicle: hidden, action: set_speed, speed_mps: 1e3, "
                          "when: {at_s: 1}}]\n")),
    # -- scenario values ------------------------------------------------------------------
    case("step-not-whole-ms", RUN, "s.yaml | 'step_length_s' | 0.1234567 | milliseconds",
         s__yaml=scenario("step_length_s: 0.1234567\n")),
    case("step-below-sumo-minimum", RUN, "s.yaml | 'step_length_s' | 0.0001 | milliseconds",
         s__yaml=scenario("step_length_s: 0.0001\n")),
    case("seed-above-sumo-range", RUN, "s.yaml | 'seed' | 99999999999 | 2147483647",
         s__yaml=scenario("seed: 99999999999\n")),
    case("cli-seed-above-sumo-range", RUN + " | --seed | 4294967296",
         "--seed | 4294967296 | 2147483647", s__yaml=scenario()),
    case("sensor-mount-1e300", RUN, "s.yaml | 'sensor.mount_x_m' | 1e+300 | [-20, 20]",
         s__yaml=scenario("sensor: {mount_x_m: 1.0e+300}\n")),
    case("sensor-mount-y-1e6", RUN, "s.yaml | 'sensor.mount_y_m' | [-20, 20]",
         s__yaml=scenario("sensor: {mount_y_m: -1.0e+6}\n")),
    case("sensor-range-1e9", RUN, "s.yaml | 'sensor.range_m' | 1000000000.0",
         s__yaml=scenario("sensor: {range_m: 1.0e+9}\n")),
    case("ego-off-road-end-negative", RUN,
         "s.yaml | 'ego.off_road_end_m' | -1 | [0, 1000]",
         s__yaml=scenario("ego: {off_road_end_m: -1}\n")),
    case("ego-off-road-end-string", RUN,
         "s.yaml | 'ego.off_road_end_m' | 'never' | float or null",
         s__yaml=scenario("ego: {off_road_end_m: never}\n")),
    case("event-speed-1e9", RUN, "s.yaml | 'events[0].speed_mps' | 1000000000.0 | 150",
         s__yaml=scenario("events: [{vehicle: hidden, action: set_speed, speed_mps: 1.0e+9, "
                          "when: {at_s: 1}}]\n")),
    case("event-offset-1e6", RUN, "s.yaml | 'events[0].lateral_offset_m' | 1000000.0 | 10",
         s__yaml=scenario("events: [{vehicle: hidden, action: lane_change, to_lane: 0, "
                          "lateral_offset_m: 1.0e+6, when: {at_s: 1}}]\n")),
    case("event-for-the-ego", RUN, "s.yaml | 'events' | 'ego' | is the ego",
         s__yaml=scenario("events: [{vehicle: ego, action: set_speed, speed_mps: 3, "
                          "when: {at_s: 1}}]\n")),
    case("event-for-the-ego-via---ego", RUN + " | --ego | hidden", "--ego hidden | is the ego",
         s__yaml=scenario("events: [{vehicle: hidden, action: set_speed, speed_mps: 3, "
                          "when: {at_s: 1}}]\n")),
    case("event-for-a-missing-vehicle", RUN, "'events[0].vehicle' | 'ghost' | ego, hidden",
         s__yaml=scenario("events: [{vehicle: ghost, action: set_speed, speed_mps: 3, "
                          "when: {at_s: 1}}]\n")),
    case("sumo-options---end", RUN, "s.yaml | 'sumo_options' | --end | duration_s",
         s__yaml=scenario("sumo_options: ['--end', '3']\n")),
    case("sumo-options---seed", RUN, "s.yaml | 'sumo_options' | --seed",
         s__yaml=scenario("sumo_options: ['--seed', '3']\n")),
    case("sumo-options---step-length=", RUN, "'sumo_options' | --step-length | step_length_s",
         s__yaml=scenario("sumo_options: ['--step-length=0.1']\n")),
    # -- route files ----------------------------------------------------------------------
    case("ego-departSpeed-nan", RUN, "r.rou.xml | 'ego' | departSpeed 'nan' | >= 0",
         s__yaml=scenario(routes="{tmp}/r.rou.xml"),
         r__rou__xml=_routes(**{'departSpeed="30"': 'departSpeed="nan"'})),
    case("ego-departSpeed-negative", RUN, "r.rou.xml | departSpeed '-3'",
         s__yaml=scenario(routes="{tmp}/r.rou.xml"),
         r__rou__xml=_routes(**{'departSpeed="30"': 'departSpeed="-3"'})),
    case("ego-departLane-the-edge-lacks", RUN, "SUMO | departLane | 'ego'",
         s__yaml=scenario(routes="{tmp}/r.rou.xml"),
         r__rou__xml=_routes(**{'departLane="0" departPos="12.25"':
                                'departLane="7" departPos="12.25"'})),
    # -- planners -------------------------------------------------------------------------
    case("planner-colon-only", RUN + " | --planner | :", "--planner | ':' | module:Class",
         s__yaml=scenario()),
    case("planner-no-class", RUN + " | --planner | reliability_planners:",
         "--planner | module:Class", s__yaml=scenario()),
    case("planner-missing-class", RUN + " | --planner | reliability_planners:Nope",
         "--planner | has no class 'Nope'", s__yaml=scenario()),
    case("planner-not-a-class", RUN + " | --planner | reliability_planners:NotAClass",
         "--planner | not a subclass", s__yaml=scenario()),
    case("planner-abstract", RUN + " | --planner | reliability_planners:Abstract",
         "--planner | is abstract | plan", s__yaml=scenario()),
    case("planner-needs-arguments", RUN + " | --planner | reliability_planners:NeedsArguments",
         "--planner | without arguments | gain", s__yaml=scenario()),
    case("planner-raises-when-built", RUN + " | --planner | reliability_planners:RaisesWhenBuilt",
         "--planner | RuntimeError | no licence", s__yaml=scenario()),
    case("planner-module-syntax-error", RUN + " | --planner | broken_{tid}:X",
         "--planner | SyntaxError | line 1", s__yaml=scenario(),
         broken__py="def oops(:\n"),
    case("planner-module-missing", RUN + " | --planner | no_such_module_xyz:X",
         "--planner | cannot import module 'no_such_module_xyz'", s__yaml=scenario()),
    case("planner-yaml-latin1", RUN + " | --planner | {tmp}/p.yaml",
         "p.yaml | not UTF-8", s__yaml=scenario(),
         p__yaml=(PLANNER + "planner: {name: caf\xe9}\n").encode("latin-1")),
    case("planner-yaml-duplicate-key", RUN + " | --planner | {tmp}/p.yaml",
         "p.yaml | 'field' given twice", s__yaml=scenario(),
         p__yaml=PLANNER + "field: {}\nfield: {}\n"),
    case("planner-yaml11-float", RUN + " | --planner | {tmp}/p.yaml",
         "p.yaml | 'field.epsilon' | write it as 1.0e+2", s__yaml=scenario(),
         p__yaml=PLANNER + "field: {epsilon: 1e2}\n"),
    case("planner-rear-floor-unknown", RUN + " | --planner | {tmp}/p.yaml",
         "p.yaml | 'phantoms.rear_floor' | 'sometimes' | 'full', 'hold', 'off'",
         s__yaml=scenario(), p__yaml=PLANNER + "phantoms: {rear_floor: sometimes}\n"),
    case("planner-rear-floor-unquoted-off", RUN + " | --planner | {tmp}/p.yaml",
         "p.yaml | 'phantoms.rear_floor' | False | write it quoted, 'off'",
         s__yaml=scenario(), p__yaml=PLANNER + "phantoms: {rear_floor: off}\n"),
    # -- a planner's fault mid-run: exit 1, the summary kept ----------------------------
    *(
        case(f"planner-{cls}", RUN + f" | --planner | reliability_planners:{cls} | --end | 4",
             words, status=1, s__yaml=scenario())
        for cls, words in (
            ("RaisesMidRun", "reliability_planners:RaisesMidRun | ZeroDivisionError | t = 2.5"),
            ("ReturnsText", "ReturnsText | returned str | 'turn left' | PlannerOutput"),
            ("ReturnsNone", "reliability_planners:ReturnsNone | returned NoneType | PlannerOutput"),
            ("ReturnsTextSpeed", "ReturnsTextSpeed | speed_ref_mps 'fast' | a number"),
            ("ReturnsNaNSpeed", "nan-speed | non-finite plan | braked in lane | t = 2.5"),
            ("ReturnsInfSpeed", "inf-speed | non-finite plan | planner_fallback"),
            ("ReturnsNaNPath", "nan-path | non-finite plan | braked in lane"),
        )
    ),
    # -- --out, --fcd, --end ------------------------------------------------------------
    case("run-out-is-a-file", "run | {tmp}/s.yaml | --out | {tmp}/f", "--out | f | exists",
         s__yaml=scenario(), f="x"),
    case("run-out-below-a-file", "run | {tmp}/s.yaml | --out | {tmp}/f/sub",
         "--out | f/sub | cannot create", s__yaml=scenario(), f="x"),
    case("run-out-under-proc", "run | {tmp}/s.yaml | --out | /proc/oapp-sumo-out",
         "--out | /proc/oapp-sumo-out | cannot create", s__yaml=scenario()),
    case("reproduce-out-is-a-file", "reproduce | --out | {tmp}/f", "--out | f | a file", f="x"),
    case("reproduce-out-under-proc", "reproduce | --out | /proc/oapp-sumo-out",
         "--out | /proc/oapp-sumo-out | cannot create"),
    case("reproduce-sensitivity-negative", "reproduce | --sweep | --sensitivity-variants | -1",
         "--sensitivity-variants | -1 | x>=0"),
    case("study-out-is-a-file", "study | {study} | --quick | --out | {tmp}/f",
         "--out | f | cannot be a study folder", f="x"),
    case("study-out-under-proc", "study | {study} | --quick | --out | /proc/oapp-sumo-out",
         "--out | /proc/oapp-sumo-out"),
    case("study-out-below-a-file", "study | {study} | --quick | --out | {tmp}/f/x",
         "--out | f/x | cannot be a study folder", f="x"),
    case("run-end-nan", RUN + " | --end | nan", "--end | nan", s__yaml=scenario()),
    case("run-timeout-zero", RUN + " | --timeout | 0", "--timeout", s__yaml=scenario()),
    # -- studies --------------------------------------------------------------------------
    case("study-latin1", "study | {tmp}/st.yaml", "st.yaml | not UTF-8",
         st__yaml="name: caf\xe9\n".encode("latin-1")),
    case("study-duplicate-key", "study | {tmp}/st.yaml", "st.yaml | 'seeds' given twice",
         st__yaml="name: x\nseeds: 1\nseeds: 2\n"),
    case("study-deeply-nested", "study | {tmp}/st.yaml", "st.yaml | nested more than 50",
         st__yaml="a: " + "[" * 3000 + "]" * 3000 + "\n"),
    case("study-step-not-whole-ms", "study | {tmp}/st.yaml",
         "st.yaml | 'step_length_s' | milliseconds",
         st__yaml=STUDY.read_text(encoding="utf-8").replace(
             "step_length_s: 0.05", "step_length_s: 0.0525")),
    case("study-report-damaged-csv", "study | --report | {tmp}/sf",
         "results.csv | damaged results table | wrong number of cells",
         **{"sf/results.csv": 'run_id,status\n"a,b\n'}),
    case("study-report-binary-csv", "study | --report | {tmp}/sf",
         "results.csv | damaged results table", **{"sf/results.csv": b"\xff\xfe\x00"}),
    case("study-report-damaged-row", "study | --report | {tmp}/sf",
         "k10-pf-oapp-s000.json | damaged row | delete it",
         **{"sf/results/k10-pf-oapp-s000.json": '{"run_id": '}),
    case("study-report-row-of-another-run", "study | --report | {tmp}/sf",
         "k10-pf-oapp-s000.json | damaged row",
         **{"sf/results/k10-pf-oapp-s000.json": '{"run_id": "k20-pf-cs-s001"}'}),
    case("study-dask-not-an-address",
         "study | {study} | --quick | --executor | dask | --scheduler | not an address",
         "--scheduler | 'not an address' | PROTOCOL://HOST:PORT"),
    case("study-dask-port-missing",
         "study | {study} | --quick | --executor | dask | --scheduler | tcp://10.0.0.5",
         "--scheduler | 'tcp://10.0.0.5'"),
    # -- --debug --------------------------------------------------------------------------
    case("debug-is-not-a-command-option", "run | --debug | {tmp}/s.yaml",
         "No such option '--debug'", s__yaml=scenario()),
]
# fmt: on


def _materialise(c: Case, tmp: Path) -> list[str]:
    tid = c.id.replace("-", "_").replace(".", "_")
    subst = {"{tmp}": str(tmp), "{study}": str(STUDY), "{tid}": tid}

    def fill(text: str) -> str:
        for k, v in subst.items():
            text = text.replace(k, v)
        return text

    for name, content in c.files.items():
        name = fill(name).replace("broken.py", f"broken_{tid}.py")
        path = tmp / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(fill(content), encoding="utf-8")
    return [fill(a) for a in c.args]


#: cases run at a time (each its own ``oapp-sumo`` process; the machine may be shared)
PARALLEL = 2


def _run_case(c: Case, folder: Path) -> subprocess.CompletedProcess[str]:
    folder.mkdir(parents=True)
    args = _materialise(c, folder)
    # module:Class planners come from tests/reliability_planners.py or the case's folder
    shutil.copy(TESTS / "reliability_planners.py", folder)
    return run_cli(*args, cwd=folder)


@pytest.fixture(scope="module")
def outcomes(
    request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
) -> dict[str, subprocess.CompletedProcess[str]]:
    """Every selected case run as a user runs it, each in a process of its own (a case that
    wrongly reaches SUMO then fails alone instead of taking the test session with it),
    :data:`PARALLEL` at a time."""
    from concurrent.futures import ThreadPoolExecutor

    wanted = [
        item.callspec.params["c"]
        for item in request.session.items
        if item.module is request.module
        and hasattr(item, "callspec")
        and "c" in item.callspec.params
    ]
    root = tmp_path_factory.mktemp("bad-inputs")
    with ThreadPoolExecutor(PARALLEL) as pool:
        futures = {c.id: pool.submit(_run_case, c, root / c.id) for c in wanted}
        return {k: f.result() for k, f in futures.items()}


@pytest.mark.parametrize("c", CASES, ids=[c.id for c in CASES])
def test_bad_input_is_one_line(
    c: Case, outcomes: dict[str, subprocess.CompletedProcess[str]]
) -> None:
    proc = outcomes[c.id]
    if c.status == 2:
        assert_user_error(proc, *c.words)
    else:
        assert proc.returncode == c.status, proc.stdout + proc.stderr
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
        for w in c.words:
            assert w in lines[0], lines[0]


def test_the_catalogue_has_at_least_60_cases() -> None:
    assert len(CASES) >= 60
    assert len({c.id for c in CASES}) == len(CASES)


# -- what a planner's fault keeps ----------------------------------------------------------
def test_a_planner_that_raises_mid_run_keeps_the_summary(tmp_path: Path) -> None:
    shutil.copy(TESTS / "reliability_planners.py", tmp_path)
    out = tmp_path / "out"
    proc = run_cli(
        "run", str(ROOT / "scenarios/paper-occlusion.yaml"), "--planner",
        "reliability_planners:RaisesMidRun", "--end", "4", "--quiet", "--out", str(out),
        cwd=tmp_path,
    )  # fmt: skip
    assert proc.returncode == 1, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["end_reason"].startswith("planner_error: planner ")
    assert "reliability_planners:RaisesMidRun" in summary["end_reason"]
    assert summary["steps"] == 50  # the steps before it raised are recorded
    rows = (out / "trace.csv").read_text().splitlines()
    assert len(rows) == 1 + 50


def test_a_nan_plan_brakes_in_lane_and_is_flagged_in_the_trace(tmp_path: Path) -> None:
    shutil.copy(TESTS / "reliability_planners.py", tmp_path)
    out = tmp_path / "out"
    proc = run_cli(
        "run", str(ROOT / "scenarios/paper-occlusion.yaml"), "--planner",
        "reliability_planners:ReturnsNaNSpeed", "--end", "5", "--quiet", "--out", str(out),
        cwd=tmp_path,
    )  # fmt: skip
    assert proc.returncode == 1, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["end_reason"] == "end_time"
    assert summary["planner_fallback_steps"] == 100 - 50
    assert summary["planner_fallback_first_s"] == pytest.approx(2.5)
    with (out / "trace.csv").open() as f:
        rows = list(csv.DictReader(f))
    flagged = [r for r in rows if r["planner_fallback"] == "1"]
    assert len(flagged) == 50 and flagged[0]["time_s"] == "2.5"
    speeds = [float(r["speed_mps"]) for r in flagged]
    assert all(b < a for a, b in itertools.pairwise(speeds))  # it brakes
    assert speeds[0] - speeds[-1] > 5.0  # firmly: 4 m/s^2 over 2.5 s is 10 m/s
    assert {r["lane_index"] for r in flagged} == {"0"}  # in its lane
    assert max(abs(float(r["d_m"])) for r in flagged) < 0.3


def test_debug_shows_the_traceback(tmp_path: Path) -> None:
    (tmp_path / "s.yaml").write_text(scenario("duration_s: 5\nduration_s: 6\n"))
    proc = run_cli("--debug", "run", str(tmp_path / "s.yaml"), "--quiet")
    assert proc.returncode != 0
    assert "Traceback" in proc.stderr and "UserError" in proc.stderr
    proc = run_cli("run", str(tmp_path / "s.yaml"), "--quiet")
    assert_user_error(proc, "given twice")


def test_sumo_start_error_gives_sumos_whole_message(tmp_path: Path) -> None:
    (tmp_path / "s.yaml").write_text(scenario("sumo_options: ['--no-such-opt', '3']\n"))
    proc = run_cli("run", str(tmp_path / "s.yaml"), "--quiet", "--out", str(tmp_path / "o"))
    assert_user_error(
        proc,
        "SUMO did not start",
        "No option with the name 'no-such-opt' exists",  # SUMO's reason, not just its last line
        "Could not parse commandline options",
    )


def test_overlapping_departures_are_warned_in_one_line(tmp_path: Path) -> None:
    # the hidden car moved onto the occluder's place: SUMO holds it back until it is free
    (tmp_path / "r.rou.xml").write_text(
        _routes(**{'departLane="2"\n             departPos="117.25"':
                   'departLane="1"\n             departPos="82.25"'})
    )  # fmt: skip
    routes = str(tmp_path / "r.rou.xml")
    (tmp_path / "s.yaml").write_text(scenario("duration_s: 4\n", routes=routes))
    out = tmp_path / "o"
    proc = run_cli("run", str(tmp_path / "s.yaml"), "--quiet", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "warning" in lines[0] and "delayed 1 departures" in lines[0] and "'hidden'" in lines[0]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["delayed_departures"] == 1
    assert summary["delayed_departure_first"] == "hidden"
    assert summary["delayed_departure_max_s"] > 0.5


# -- a full disk: RLIMIT_FSIZE makes every file of the run process stop at a size ------------
def _limited(limit_bytes: int):
    def set_limit() -> None:
        import resource

        resource.setrlimit(resource.RLIMIT_FSIZE, (limit_bytes, limit_bytes))

    return set_limit


def _run_limited(limit_bytes: int, *args: str) -> subprocess.CompletedProcess[str]:
    """``oapp-sumo ARGS`` in a process whose files cannot grow beyond ``limit_bytes``: a
    write beyond fails (EFBIG) as on a full disk (Python ignores SIGXFSZ)."""
    return subprocess.run(
        [sys.executable, "-m", "oapp_sumo.cli.main", *args],
        capture_output=True,
        text=True,
        timeout=300,
        preexec_fn=_limited(limit_bytes),
    )


def test_a_trace_that_cannot_be_written_still_leaves_the_summary(tmp_path: Path) -> None:
    out = tmp_path / "o"
    paper = str(ROOT / "scenarios/paper-occlusion.yaml")
    proc = _run_limited(40_000, "run", paper, "--quiet", "--out", str(out))  # trace: ~68 kB
    assert proc.returncode == 1, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "trace.csv" in lines[0] and "summary.json is complete" in lines[0]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["end_reason"] == "end_time" and summary["steps"] == 500  # the run went on
    assert summary["trace_error"].startswith("trace.csv: File too large")
    rows = (out / "trace.csv").read_text().splitlines()
    assert len(rows) == 1 + summary["trace_rows"] and 0 < summary["trace_rows"] < 500
    assert all(len(r.split(",")) == len(rows[0].split(",")) for r in rows)  # whole rows only


def test_an_fcd_sumo_could_not_finish_fails_the_run(tmp_path: Path) -> None:
    out = tmp_path / "o"
    paper = str(ROOT / "scenarios/paper-occlusion.yaml")
    fcd = tmp_path / "fcd.xml"  # ~100 kB for 10 s; the trace ~27 kB fits
    proc = _run_limited(60_000, "run", paper, "--end", "10", "--quiet", "--out", str(out),
                        "--fcd", str(fcd))  # fmt: skip
    assert proc.returncode == 1, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "--fcd" in lines[0] and "incomplete" in lines[0], proc.stderr
    assert json.loads((out / "summary.json").read_text())["end_reason"] == "end_time"


# -- studies: --resume checks what the files hold, and a damaged folder is one line ---------
TINY_STUDY = """name: tiny
road: {{network: {net}, length_m: 600.0}}
densities_veh_per_km_lane: [10]
planners: [{planner}]
seeds: 1
warmup_s: 1.0
duration_s: 1.0
"""


def test_resume_refuses_inputs_edited_at_the_same_path_and_damaged_state(
    tmp_path: Path,
) -> None:
    net = tmp_path / "road.net.xml"
    shutil.copy(NET, net)
    planner = tmp_path / "mine.yaml"
    planner.write_text(PLANNER)
    study = tmp_path / "s.yaml"
    study.write_text(TINY_STUDY.format(net=net, planner=planner))
    out = tmp_path / "out"

    def study_cli(*extra: str) -> subprocess.CompletedProcess[str]:
        return run_cli("study", str(study), "--out", str(out), "--quiet", "--workers", "1", *extra)

    first = study_cli()
    assert first.returncode == 0, first.stderr
    assert study_cli("--resume").returncode == 0  # nothing changed: nothing to do
    planner.write_text(PLANNER + "field: {epsilon: 0.5}\n")  # the same path, another planner
    assert_user_error(study_cli("--resume"), "--resume", "other inputs", "mine.yaml", "changed")
    planner.write_text(PLANNER)
    net.write_text(net.read_text() + "<!-- edited -->\n")
    assert_user_error(study_cli("--resume"), "--resume", "other inputs", "network", "road.net.xml")
    shutil.copy(NET, net)
    assert study_cli("--resume").returncode == 0
    row = out / "results" / "k10-mine-s000.json"
    row.write_text(row.read_text()[:20])  # damaged
    assert_user_error(study_cli("--resume"), "k10-mine-s000.json", "damaged row", "delete it")
    row.unlink()
    (out / "study.yaml").write_text("name: [unclosed\n")
    assert_user_error(study_cli("--resume"), "study.yaml", "is damaged")


def test_a_dask_scheduler_without_workers_is_refused(tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(
        n_workers=0, processes=False, protocol="tcp", host="127.0.0.1", dashboard_address=None
    )
    try:
        proc = run_cli("study", str(STUDY), "--quick", "--out", str(tmp_path / "o"),
                       "--executor", "dask", "--scheduler", cluster.scheduler_address)  # fmt: skip
    finally:
        cluster.close()
    assert_user_error(proc, "--scheduler", "has no workers", "dask worker")
