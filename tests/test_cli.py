"""The command line: bad input gives exit status 2 and one line, never a traceback."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from helpers import assert_user_error, run_cli

ROOT = Path(__file__).resolve().parents[1]
#: the working directory of runs with the planners of ``tests/reliability_planners.py``
TESTS = Path(__file__).resolve().parent


_cli = run_cli


def _scenario(tmp_path: Path, body: str) -> Path:
    path = tmp_path / "bad.yaml"
    path.write_text(
        f"network: {ROOT / 'networks/straight/straight.net.xml'}\n"
        f"additional: [{ROOT / 'routes/vtypes.add.xml'}]\n"
        f"routes: [{ROOT / 'routes/paper-occlusion.rou.xml'}]\n" + body
    )
    return path


def test_missing_file(tmp_path: Path) -> None:
    assert_user_error(_cli("run", str(tmp_path / "nope.yaml")), "nope.yaml", "not found")


def test_unknown_key(tmp_path: Path) -> None:
    p = _scenario(tmp_path, "step_lenght_s: 0.05\n")
    assert_user_error(_cli("run", str(p)), "bad.yaml", "step_lenght_s", "allowed keys")


def test_wrong_type(tmp_path: Path) -> None:
    p = _scenario(tmp_path, "duration_s: fast\n")
    assert_user_error(_cli("run", str(p)), "bad.yaml", "duration_s", "'fast'", "a number")


def test_negative_step_length(tmp_path: Path) -> None:
    p = _scenario(tmp_path, "step_length_s: -0.05\n")
    assert_user_error(_cli("run", str(p)), "bad.yaml", "step_length_s", "-0.05")


def test_nested_out_of_range(tmp_path: Path) -> None:
    p = _scenario(tmp_path, "sensor: {fov_deg: 400}\n")
    assert_user_error(_cli("run", str(p)), "bad.yaml", "sensor.fov_deg", "400")


def test_unknown_planner(tmp_path: Path) -> None:
    p = _scenario(tmp_path, "")
    assert_user_error(_cli("run", str(p), "--planner", "pf-magic"), "pf-magic", "pf-oapp")


def test_bad_planner_file(tmp_path: Path) -> None:
    planner = tmp_path / "p.yaml"
    planner.write_text(f"extends: {ROOT / 'controllers/pf-oapp.yaml'}\nfield: {{epsilon: 2}}\n")
    p = _scenario(tmp_path, "")
    assert_user_error(_cli("run", str(p), "--planner", str(planner)), "field.epsilon", "2")


def test_ego_absent_from_routes(tmp_path: Path) -> None:
    p = _scenario(tmp_path, "ego: {id: ghost}\nduration_s: 5\n")
    assert_user_error(_cli("run", str(p), "--out", str(tmp_path / "o")), "ghost", "ego.id")


def test_bad_fcd_extension(tmp_path: Path) -> None:
    p = _scenario(tmp_path, "")
    assert_user_error(_cli("run", str(p), "--fcd", str(tmp_path / "f.txt")), "--fcd", ".parquet")


def test_sumocfg_needs_ego(tmp_path: Path) -> None:
    cfg = tmp_path / "x.sumocfg"
    cfg.write_text("<configuration/>")
    assert_user_error(_cli("run", str(cfg)), "--ego")


def test_usage_error_is_exit_2() -> None:
    proc = _cli("run", "--no-such-option")
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr


@pytest.mark.sumo
def test_run_writes_outputs(tmp_path: Path) -> None:
    out = tmp_path / "out"
    proc = _cli(
        "run",
        str(ROOT / "scenarios/paper-occlusion.yaml"),
        "--planner",
        "pf-oapp",
        "--out",
        str(out),
        "--end",
        "4",
        "--seed",
        "3",
    )
    assert proc.returncode == 0, proc.stderr
    assert "pf-oapp" in proc.stdout
    for name in ("summary.json", "trace.csv", "config.yaml"):
        assert (out / name).is_file()
    assert "seed: 3" in (out / "config.yaml").read_text()


def test_lane_change_to_a_lane_the_road_lacks(tmp_path: Path) -> None:
    path = _scenario(
        tmp_path,
        "events:\n  - {vehicle: hidden, action: lane_change, when: {at_s: 0.5}, to_lane: 5}\n",
    )
    proc = _cli("run", str(path), "--end", "2", "--quiet", "--out", str(tmp_path / "o"))
    assert_user_error(proc, "events", "to_lane 5", "0..2")


@pytest.mark.parametrize(
    ("section", "key"),
    [("vehicle", "mass_kg"), ("controller", "steer_max_rad"), ("perception", "min_occluded_s")],
)
def test_bad_value_in_a_parameter_section_names_the_key(
    tmp_path: Path, section: str, key: str
) -> None:
    planner = tmp_path / "bad-planner.yaml"
    planner.write_text(
        f"extends: {ROOT / 'controllers/pf-oapp.yaml'}\n{section}: {{{key}: -1.0}}\n"
    )
    proc = _cli(
        "run", str(ROOT / "scenarios/paper-occlusion.yaml"), "--planner", str(planner), "--quiet"
    )
    assert_user_error(proc, str(planner), f"'{section}.{key}'", "-1")


def test_unknown_planner_in_the_scenario_file_names_file_and_key(tmp_path: Path) -> None:
    path = _scenario(tmp_path, "ego: {id: ego, planner: pf-bogus}\n")
    proc = _cli("run", str(path), "--quiet", "--out", str(tmp_path / "o"))
    assert_user_error(proc, str(path), "'ego.planner'", "pf-bogus")


def test_end_shorter_than_one_step(tmp_path: Path) -> None:
    proc = _cli(
        "run",
        str(ROOT / "scenarios/paper-occlusion.yaml"),
        "--end",
        "0.01",
        "--quiet",
        "--out",
        str(tmp_path / "o"),
    )
    assert_user_error(proc, "--end", "0.01", "step length")


def test_additional_files_with_a_sumocfg(tmp_path: Path) -> None:
    cfg = tmp_path / "x.sumocfg"
    cfg.write_text("<configuration/>\n")
    path = tmp_path / "s.yaml"
    path.write_text(f"sumocfg: {cfg}\nadditional: [{ROOT / 'routes/vtypes.add.xml'}]\n")
    proc = _cli("run", str(path), "--quiet", "--out", str(tmp_path / "o"))
    assert_user_error(proc, str(path), "additional")


# -- a scenario with randomness: SUMO's human drivers (sigma 0.5, spread speed factors) ---------
ZOO_TWO_LANE = ROOT / "oapp_sumo" / "data" / "zoo" / "two-lane" / "two-lane.sumocfg"


def _zoo_run(out: Path, seed: int) -> Path:
    """``oapp-sumo run`` of the two-lane zoo case for 12 s with a plain-XML FCD export."""
    fcd = out.with_suffix(".fcd.xml")
    proc = _cli(
        "run",
        str(ZOO_TWO_LANE),
        "--ego",
        "ego",
        "--planner",
        "pf-cs",
        "--seed",
        str(seed),
        "--end",
        "12",
        "--fcd",
        str(fcd),
        "--out",
        str(out),
        "--quiet",
    )
    assert proc.returncode == 0, proc.stderr
    return fcd


def _fcd_states(fcd: Path) -> list[tuple[str, tuple[tuple[str, str, str, str], ...]]]:
    """Per time step, every vehicle's (id, x, y, speed), from a valid FCD XML file."""
    import xml.etree.ElementTree as ET

    root = ET.parse(fcd).getroot()
    assert root.tag == "fcd-export"
    steps = root.findall("timestep")
    return [
        (
            ts.get("time", ""),
            tuple(
                (v.get("id", ""), v.get("x", ""), v.get("y", ""), v.get("speed", ""))
                for v in ts.findall("vehicle")
            ),
        )
        for ts in steps
    ]


@pytest.mark.sumo
def test_plain_xml_fcd_export_and_seeded_determinism(tmp_path: Path) -> None:
    a_fcd = _zoo_run(tmp_path / "a", 1)
    b_fcd = _zoo_run(tmp_path / "b", 1)
    c_fcd = _zoo_run(tmp_path / "c", 2)
    # --fcd out.xml: a valid FCD XML file with every step and the ego and human cars in it
    a = _fcd_states(a_fcd)
    assert len(a) >= 100
    times = [float(t) for t, _ in a]
    assert times == sorted(times) and times[-1] >= 11.0
    ids = {vid for _, vehicles in a for vid, *_ in vehicles}
    assert "ego" in ids and any(i.startswith("car.") for i in ids)
    for _, vehicles in a:
        for _, x, y, speed in vehicles:
            assert float(speed) >= 0.0 and float(x) == float(x) and float(y) == float(y)
    # same seed: identical traces; another seed: the random human drivers differ
    assert (tmp_path / "a" / "trace.csv").read_bytes() == (
        tmp_path / "b" / "trace.csv"
    ).read_bytes()
    assert a == _fcd_states(b_fcd)
    assert a != _fcd_states(c_fcd)
    assert (tmp_path / "a" / "trace.csv").read_bytes() != (
        tmp_path / "c" / "trace.csv"
    ).read_bytes()


def test_run_refuses_an_out_folder_that_holds_something(tmp_path: Path) -> None:
    out = tmp_path / "o"
    out.mkdir()
    (out / "summary.json").write_text('{"end_reason": "end_time"}\n')
    p = _scenario(tmp_path, "duration_s: 5\n")
    proc = _cli("run", str(p), "--ego", "ghost", "--out", str(out))
    assert_user_error(proc, "--out", str(out), "exists")
    assert (out / "summary.json").read_text() == '{"end_reason": "end_time"}\n'
    assert sorted(q.name for q in tmp_path.iterdir()) == ["bad.yaml", "o"]


@pytest.mark.parametrize("name", ["trace.csv", "ssm.xml", "summary.json", "config.yaml"])
def test_fcd_must_not_name_one_of_the_runs_own_outputs(tmp_path: Path, name: str) -> None:
    p = _scenario(tmp_path, "duration_s: 1\n")
    out = tmp_path / "o"
    proc = _cli("run", str(p), "--out", str(out), "--fcd", str(out / name))
    assert_user_error(proc, "--fcd", name)
    assert not out.exists()


@pytest.mark.sumo
def test_a_run_fills_a_temporary_sibling_and_moves_it_into_place(tmp_path: Path) -> None:
    # a failed run still leaves its own complete folder (how it ended) and nothing beside it
    p = _scenario(tmp_path, "ego: {id: ghost}\nduration_s: 2\n")
    failed = tmp_path / "failed"
    assert_user_error(_cli("run", str(p), "--out", str(failed)), "ghost")
    assert '"ego_never_departed"' in (failed / "summary.json").read_text()
    # --fcd inside --out follows the move; config.yaml names the final folder
    out = tmp_path / "ok"
    proc = _cli(
        "run",
        str(ROOT / "scenarios/paper-occlusion.yaml"),
        "--out",
        str(out),
        "--end",
        "1",
        "--fcd",
        str(out / "fcd.xml"),
        "--quiet",
    )
    assert proc.returncode == 0, proc.stderr
    assert (out / "fcd.xml").stat().st_size > 0 and (out / "ssm.xml").is_file()
    config = (out / "config.yaml").read_text()
    assert str(out / "ssm.xml") in config and str(out / "fcd.xml") in config
    assert ".tmp-" not in config
    assert sorted(q.name for q in tmp_path.iterdir()) == ["bad.yaml", "failed", "ok"]


# -- reliability: killed, interrupted and timed-out runs --------------------------------------


#: a run long enough (1358 steps of at least 10 ms each: over 15 s of wall time) that a
#: signal sent once its first rows are out always finds it still running. Without the slow
#: planner it lasted about 2.7 s, and once in CI the signal came after the run had ended.
_LONG_RUN = (
    sys.executable,
    "-m",
    "oapp_sumo.cli.main",
    "run",
    str(TESTS.parent / "oapp_sumo" / "data" / "zoo" / "two-lane" / "two-lane.sumocfg"),
    "--ego",
    "ego",
    "--end",
    "120",
    "--planner",
    "reliability_planners:Slow",
)


def _start_run(out: Path, *extra: str) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [*_LONG_RUN, "--out", str(out), "--quiet", *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=TESTS,
    )


def _staged(out: Path, proc: subprocess.Popen[str]) -> Path:
    """The folder a running ``run --out OUT`` writes into: ``.OUT.tmp-<pid>`` beside OUT."""
    return out.parent / f".{out.name}.tmp-{proc.pid}"


def _wait_for_trace_rows(proc: subprocess.Popen[str], trace: Path) -> None:
    """Until the trace holds a data row (the header and one line more)."""
    deadline = time.monotonic() + 120.0
    while time.monotonic() < deadline and proc.poll() is None:
        if trace.is_file() and trace.read_bytes().count(b"\n") >= 2:
            return
        time.sleep(0.005)
    proc.kill()
    raise AssertionError(f"no trace rows before the run ended: {proc.communicate()}")


def _complete_rows(trace: Path) -> list[dict[str, str]]:
    """The trace's rows, each checked complete (every column a number, the file ends a line)."""
    from oapp_sumo.config.run_folder import TRACE_COLUMNS

    text = trace.read_text(encoding="utf-8")
    assert text.endswith("\n"), text[-200:]
    rows = list(csv.reader(text.splitlines()))
    assert tuple(rows[0]) == TRACE_COLUMNS
    for row in rows[1:]:
        assert len(row) == len(TRACE_COLUMNS), row
        [float(v) for v in row]
    return [dict(zip(rows[0], row, strict=True)) for row in rows[1:]]


@pytest.mark.sumo
def test_sigkill_keeps_the_trace_simulated_up_to_a_second_before(tmp_path: Path) -> None:
    out = tmp_path / "run"
    proc = _start_run(out)
    live = _staged(out, proc)  # a killed run cannot move its folder into place
    _wait_for_trace_rows(proc, live / "trace.csv")
    proc.send_signal(signal.SIGKILL)
    proc.communicate(timeout=60)
    assert proc.returncode == -signal.SIGKILL
    out = live
    rows = _complete_rows(out / "trace.csv")
    assert rows
    # the first rows came out after at most about a second of simulated time (not 200 rows)
    assert float(rows[-1]["time_s"]) - float(rows[0]["time_s"]) < 3.0, len(rows)
    assert not (out / "summary.json").exists()


@pytest.mark.sumo
@pytest.mark.parametrize(("signum", "status"), [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_sigterm_and_sigint_finish_the_files_as_interrupted(
    tmp_path: Path, signum: int, status: int
) -> None:
    out = tmp_path / "run"
    proc = _start_run(out)
    _wait_for_trace_rows(proc, _staged(out, proc) / "trace.csv")
    proc.send_signal(signum)
    _, stderr = proc.communicate(timeout=60)
    written = out / "summary.json"
    summary = json.loads(written.read_text()) if written.is_file() else {}
    how = f"{stderr!r}; the summary: {summary.get('end_reason')} at {summary.get('sim_time_s')}"
    assert proc.returncode == status, how
    assert summary, f"no summary.json; the folder: {sorted(p.name for p in out.parent.iterdir())}"
    assert "Traceback" not in stderr, stderr
    assert summary["end_reason"] == "interrupted"
    rows = _complete_rows(out / "trace.csv")
    assert len(rows) == summary["steps"] > 0
    assert summary["sim_time_s"] < 120.0


_LATE_SIGNAL = """
import os, signal, sys, time, types
from pathlib import Path
from oapp_sumo.exec import pool
from oapp_sumo.sim import supervise
from oapp_sumo.sim.interrupt import RunInterrupted

def finished_then_signalled(job):
    # the run has ended and written its files; SIGTERM reaches the command before it exits
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGTERM})
    os.kill(os.getppid(), signal.SIGTERM)
    time.sleep(0.5)  # the command passes it on to this process, which is finishing
    return "ok", {"end_reason": "end_of_route"}

assert pool.forks_now()  # the child is a fork: it runs the function set here
supervise._child = finished_then_signalled
job = types.SimpleNamespace(timeout_s=None, out_dir=Path(sys.argv[1]))
try:
    print("RETURNED", supervise.run_supervised(job, "pf-oapp")["end_reason"])
except RunInterrupted as exc:
    print("INTERRUPTED", exc.signum)
"""


def test_a_signal_after_the_run_ended_still_ends_the_command_as_interrupted(
    tmp_path: Path,
) -> None:
    """SIGTERM that comes while the finished run's process exits: the files stay as the run
    wrote them, and the command still reports the signal (exit 143, not 0)."""
    script = tmp_path / "late.py"
    script.write_text(_LATE_SIGNAL)
    proc = subprocess.run(
        [sys.executable, str(script), str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=60,
        env={**os.environ, "OAPP_SUMO_FORK": "1"},
    )
    assert proc.stdout.strip() == "INTERRUPTED 15", proc.stdout + proc.stderr


_SIGNAL_OUTSIDE_THE_CHILD = """
import os, signal, sys
from pathlib import Path
from oapp_sumo.cli.main import main
from oapp_sumo.sim import supervise

def written_then_signalled(job, planner_name):
    (job.out_dir / "trace.csv").write_text("time_s\\n0.0\\n")
    os.kill(os.getpid(), signal.SIGTERM)  # between the run's process and the folder's move
    return {"end_reason": "end_time"}

supervise.run_supervised = written_then_signalled
main(["run", "paper-occlusion", "--out", sys.argv[1], "--quiet"])
"""


_SIGNAL_WHILE_THE_FOLDER_MOVES = """
from oapp_sumo.sim import outputs

name_final_folder = outputs._name_final_folder

def signalled_while_naming(stage, out):
    os.kill(os.getpid(), signal.SIGTERM)  # as the finished run's folder is being moved
    name_final_folder(stage, out)

outputs._name_final_folder = signalled_while_naming
supervise.run_supervised = lambda job, planner_name: {"end_reason": "end_time"}
"""


@pytest.mark.parametrize("moment", ["after the run", "while the folder moves"])
def test_sigterm_to_the_command_outside_the_runs_process_keeps_the_folder(
    tmp_path: Path, moment: str
) -> None:
    """A SIGTERM the command gets while no run's process is there to pass it to (before it
    starts, after it ends, while the folder is moved into place) ends it as interrupted,
    with the run folder moved into place."""
    script = tmp_path / "outside.py"
    code = _SIGNAL_OUTSIDE_THE_CHILD
    if moment == "while the folder moves":
        head, call = code.rsplit("main(", 1)
        code = head + _SIGNAL_WHILE_THE_FOLDER_MOVES + "main(" + call
        code = code.replace('(job.out_dir / "trace.csv")', '(Path(sys.argv[1]).parent / "x")')
    script.write_text(code)
    out = tmp_path / "run"
    proc = subprocess.run(
        [sys.executable, str(script), str(out)], capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 143, proc.stderr
    assert proc.stderr.strip() == "oapp-sumo: interrupted (SIGTERM)", proc.stderr
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []
    if moment == "after the run":
        assert (out / "trace.csv").read_text() == "time_s\n0.0\n"
    else:  # the folder as the run left it (nothing in it here), in place
        assert out.is_dir()


def _planner_run(tmp_path: Path, planner: str, *extra: str) -> subprocess.CompletedProcess[str]:
    return run_cli(
        "run",
        "paper-occlusion",
        "--planner",
        f"reliability_planners:{planner}",
        "--out",
        str(tmp_path / "run"),
        "--quiet",
        *extra,
        cwd=TESTS,
    )


@pytest.mark.sumo
def test_a_planner_raising_system_exit_0_is_an_error(tmp_path: Path) -> None:
    proc = _planner_run(tmp_path, "ExitsZero")
    assert proc.returncode not in (0, 2), proc.stderr
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["end_reason"].startswith("error: "), summary["end_reason"]
    assert "SystemExit(0)" in summary["end_reason"]
    assert len(_complete_rows(tmp_path / "run" / "trace.csv")) == summary["steps"] > 0


@pytest.mark.sumo
def test_a_planner_raising_keyboard_interrupt_is_interrupted(tmp_path: Path) -> None:
    proc = _planner_run(tmp_path, "Interrupts")
    assert proc.returncode == 130, proc.stderr
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["end_reason"] == "interrupted"
    assert summary["sim_time_s"] < 25.0


@pytest.mark.sumo
def test_timeout_ends_a_slow_run_with_a_summary(tmp_path: Path) -> None:
    started = time.monotonic()
    proc = _planner_run(tmp_path, "Sleeps", "--timeout", "1.5")
    assert proc.returncode == 1, proc.stderr
    assert "timed out" in proc.stderr and "Traceback" not in proc.stderr, proc.stderr
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["end_reason"] == "timeout"
    assert 1.5 <= summary["wall_time_s"] < 5.0
    assert 0 < summary["steps"] == len(_complete_rows(tmp_path / "run" / "trace.csv"))
    assert time.monotonic() - started < 60.0


def test_timeout_must_be_positive(tmp_path: Path) -> None:
    proc = _cli("run", "paper-occlusion", "--timeout", "0", "--out", str(tmp_path / "o"))
    assert_user_error(proc, "--timeout")


def _signal_self() -> None:
    os.kill(os.getpid(), signal.SIGTERM)
    time.sleep(0.05)  # the handler runs in this (the main) thread


def test_signals_held_notes_a_signal_and_raises_it_at_the_end() -> None:
    from oapp_sumo.sim.interrupt import RunInterrupted, interrupt_handlers, signals_held

    restore = interrupt_handlers()
    try:
        finished = []
        with pytest.raises(RunInterrupted) as got, signals_held():
            _signal_self()
            with signals_held():  # nested: the outer block decides
                _signal_self()  # a second signal: ignored, as while finishing
            finished.append(True)
        assert finished == [True] and got.value.signum == signal.SIGTERM
    finally:
        restore()
    restore = interrupt_handlers()
    try:  # an exception leaving the block goes on; the noted signal does not replace it
        with pytest.raises(ZeroDivisionError), signals_held():
            _signal_self()
            raise ZeroDivisionError
        with signals_held():  # and the next block starts with nothing noted
            pass
    finally:
        restore()
