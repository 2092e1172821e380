"""The process pool (oapp_sumo.exec) with real child processes: results, failures, crashes,
timeouts, cancellation, and the Dask twin."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path
from typing import Any

import pytest
from helpers import local_cluster

from oapp_sumo.exec import pool


def square(x: int) -> int:
    return x * x


def sleep_then(arg: tuple[float, int]) -> int:
    time.sleep(arg[0])
    return arg[1]


def fail_on(x: int) -> int:
    if x == 2:
        raise ValueError(f"bad value {x}")
    return x


def segfault_on(x: int) -> int:
    if x == 1:
        os.kill(os.getpid(), signal.SIGSEGV)
    return x


def sigint_ignored(_: int) -> bool:
    return signal.getsignal(signal.SIGINT) == signal.SIG_IGN


def probe(_: int) -> tuple[int, bool, str | None, str]:
    """The child's pid, whether it has the parent's imports (colorsys: imported by the
    parent script only), the environment variable the parent passed and its stdin."""
    stdin = os.path.realpath("/proc/self/fd/0")
    return os.getpid(), "colorsys" in sys.modules, os.environ.get("OAPP_PROBE"), stdin


def c_printf(_: int) -> int:
    """Writes through the C library's stdout (buffered when it is not a terminal), as
    SUMO does."""
    import ctypes

    ctypes.CDLL(None).printf(b"C-OUTPUT\n")
    return 0


def pid_and_shared(x: int, shared: dict[str, int]) -> tuple[int, int]:
    return os.getpid(), x + shared["add"]


def say_then_exit(code: int) -> None:
    """Writes a line through Python and one through the C library, then exits with ``code``."""
    import ctypes

    print("PY-OUTPUT")
    ctypes.CDLL(None).printf(b"C-OUTPUT\n")
    sys.exit(code)


def _alive(pid: int) -> bool:
    try:
        import psutil
    except ImportError:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return False
        return Path(f"/proc/{pid}").exists()
    try:
        return psutil.Process(pid).status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


def test_results_come_back_with_their_index_each_from_a_fresh_process() -> None:
    results = list(pool.run_tasks(pid_and_shared, range(5), workers=2, shared={"add": 10}))
    assert sorted(r.index for r in results) == list(range(5))
    by_index = {r.index: r for r in results}
    assert [by_index[i].value[1] for i in range(5)] == [10, 11, 12, 13, 14]
    pids = {r.value[0] for r in results}
    assert len(pids) == 5 and os.getpid() not in pids
    assert all(r.ok and r.error is None and r.wall_s > 0 for r in results)


def test_results_are_yielded_as_they_finish() -> None:
    args = [(1.5, 0), (0.0, 1)]
    order = [r.value for r in pool.run_tasks(sleep_then, args, workers=2)]
    assert order == [1, 0]


def test_an_exception_is_one_line_with_the_traceback_kept() -> None:
    results = {r.index: r for r in pool.run_tasks(fail_on, range(4), workers=2)}
    assert [results[i].value for i in (0, 1, 3)] == [0, 1, 3]
    bad = results[2]
    assert not bad.ok and bad.error == "ValueError: bad value 2"
    assert "Traceback" in bad.traceback and "fail_on" in bad.traceback


def test_a_segfault_is_reported_as_a_crash_and_the_others_finish() -> None:
    results = {r.index: r for r in pool.run_tasks(segfault_on, range(3), workers=3)}
    assert results[1].error == "crashed: signal 11 (SIGSEGV)"
    assert results[0].value == 0 and results[2].value == 2


def test_a_task_past_its_timeout_is_killed() -> None:
    t0 = time.perf_counter()
    results = {
        r.index: r
        for r in pool.run_tasks(sleep_then, [(60.0, 0), (0.0, 1)], workers=2, timeout_s=1.5)
    }
    assert time.perf_counter() - t0 < 30
    assert results[0].error == "timed out after 1.5 s"
    assert results[1].value == 1


def test_run_one_returns_the_value_or_raises() -> None:
    assert pool.run_one(square, 7) == 49
    with pytest.raises(pool.TaskError, match="bad value 2") as info:
        pool.run_one(fail_on, 2)
    assert "ValueError" in info.value.result.traceback


def test_a_background_task_runs_while_the_caller_goes_on() -> None:
    slow = pool.start_in_background(sleep_then, (5.0, 7))
    quick = list(pool.run_tasks(square, [3]))  # the pool runs beside it
    assert quick[0].value == 9 and not slow.done()
    res = slow.result()
    assert res.value == 7 and slow.done() and slow.result() is res
    assert pool.start_in_background(fail_on, 2).result().error == "ValueError: bad value 2"
    late = pool.start_in_background(sleep_then, (60.0, 0), timeout_s=1.0)
    assert late.result().error == "timed out after 1 s"
    left = pool.start_in_background(sleep_then, (60.0, 0))
    assert left.kill().error == "crashed: signal 9 (SIGKILL)"


def test_leaving_the_loop_kills_every_child() -> None:
    results = pool.run_tasks(sleep_then, [(0.0, 0), (60.0, 1), (60.0, 2)], workers=3)
    assert next(results).value == 0
    children = _children(os.getpid(), 2)
    assert len(children) == 2, children
    results.close()  # a break out of the loop does this
    assert not [pid for pid in children if _alive(pid)]


def _parent_script(tmp_path: Path, body: str) -> Path:
    """A script that imports the pool and this module's tasks, then runs ``body``."""
    script = tmp_path / "parent.py"
    path = [str(Path(__file__).parent), *sys.path]
    head = f"import sys\nsys.path[:0] = {path!r}\n"
    head += "from oapp_sumo.exec import pool\nfrom test_exec import sleep_then\n"
    script.write_text(head + textwrap.dedent(body))
    return script


def _run_parent(script: Path, fork: str, **kw: Any) -> subprocess.CompletedProcess[str]:
    """Run a parent script with ``OAPP_SUMO_FORK=fork``, its output captured; without
    PYTHONUNBUFFERED, so that the C library buffers its stdout as SUMO's would be."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    return subprocess.run(
        [sys.executable, str(script)],
        env={**env, pool.FORK_ENV: fork},
        capture_output=True,
        text=True,
        timeout=120,
        **kw,
    )


def _sigint_default() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.mark.parametrize("fork", ["1", "0"])
def test_ctrl_c_and_sigterm_kill_every_child(tmp_path: Path, fork: str) -> None:
    """A parent process with two 60 s tasks is interrupted; no child outlives it."""
    script = _parent_script(
        tmp_path,
        """
        try:
            for _ in pool.run_tasks(sleep_then, [(60.0, 0), (60.0, 1)], workers=2):
                pass
        except KeyboardInterrupt:
            print("interrupted", flush=True)
            sys.exit(130)
        """,
    )
    for sig in (signal.SIGINT, signal.SIGTERM):
        proc = subprocess.Popen(
            [sys.executable, str(script)],
            env={**os.environ, pool.FORK_ENV: fork},
            stdout=subprocess.PIPE,
            text=True,
            # as a terminal's foreground job: a shell starts background jobs with SIGINT
            # ignored, which Python (and so the pool) then keeps ignoring, rightly
            preexec_fn=_sigint_default,
        )
        children = _children(proc.pid, 2)
        assert len(children) == 2, children
        os.kill(proc.pid, sig)
        out, _ = proc.communicate(timeout=30)
        assert proc.returncode == 130 and "interrupted" in out
        time.sleep(0.2)
        assert not [pid for pid in children if _alive(pid)]


@pytest.mark.parametrize("fork", ["1", "0"])
def test_the_pool_forks_or_starts_new_interpreters_alike(tmp_path: Path, fork: str) -> None:
    """A single-threaded parent's pool children are forks of it (they keep its imports;
    ``shared`` is not pickled), new interpreters with ``OAPP_SUMO_FORK=0`` or once
    ``no_fork_from_here`` was called; either way the same values, errors, crashes, timeouts,
    environment, stdin and output (the C library's buffer included)."""
    script = _parent_script(
        tmp_path,
        """
        import colorsys, os, threading
        from test_exec import fail_on, pid_and_shared, probe, say_then_exit, segfault_on

        def line(results):
            return " ".join(str(r.value if r.ok else r.error) for r in results)

        print("FORKS", pool.forks_now())
        res = list(pool.run_tasks(probe, [0, 1], workers=2, env={"OAPP_PROBE": "x"}))
        pids = {r.value[0] for r in res}
        print("FRESH", len(pids) == 2 and os.getpid() not in pids)
        print("PROBE", *sorted({r.value[1:] for r in res}))
        res = pool.run_tasks(pid_and_shared, range(3), workers=2, shared={"add": 10})
        print("SHARED", sorted(r.value[1] for r in res))
        print("ERROR", line(sorted(pool.run_tasks(fail_on, [1, 2]), key=lambda r: r.index)))
        print("CRASH", line(pool.run_tasks(segfault_on, [1])))
        print("TIMEOUT", line(pool.run_tasks(sleep_then, [(60.0, 0)], timeout_s=1.0)))
        import contextlib, faulthandler, io
        faulthandler.enable()
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            (out,) = pool.run_tasks(say_then_exit, [4])  # the child writes into its log
        print("OUTPUT", out.error.partition(":")[0], sorted(out.traceback.splitlines()))
        print("THREADS", threading.active_count())
        import signal
        from test_exec import sigint_ignored
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # as a shell's background job has it
        print("IGNORED", pool.run_one(sigint_ignored, 0))
        signal.signal(signal.SIGINT, signal.default_int_handler)
        pool.no_fork_from_here("test")
        print("AFTER", pool.forks_now(), pool.run_one(probe, 0)[1])
        """,
    )
    proc = _run_parent(script, fork)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines() == [
        f"FORKS {fork == '1'}",
        "FRESH True",
        f"PROBE ({fork == '1'}, 'x', '/dev/null')",
        "SHARED [10, 11, 12]",
        "ERROR 1 ValueError: bad value 2",
        "CRASH crashed: signal 11 (SIGSEGV)",
        "TIMEOUT timed out after 1 s",
        "OUTPUT exited with status 4 ['C-OUTPUT', 'PY-OUTPUT']",
        "THREADS 1",
        "IGNORED True",
        "AFTER False False",
    ], proc.stdout + proc.stderr


@pytest.mark.parametrize("fork", ["1", "0"])
def test_run_foreground_forks_or_starts_a_new_interpreter_alike(tmp_path: Path, fork: str) -> None:
    """``oapp-sumo run``'s child: forked from a single-threaded parent on Linux (it keeps
    the parent's imports), a new interpreter with ``OAPP_SUMO_FORK=0``; either way the same
    value, one-line error, crash, timeout, environment and restored signal handlers."""
    script = _parent_script(
        tmp_path,
        """
        import colorsys, os, signal
        from test_exec import c_printf, fail_on, probe, segfault_on
        res = pool.run_foreground(probe, 0, env={"OAPP_PROBE": "x"})
        print("VALUE", res.value[0] != os.getpid(), *res.value[1:])
        print("ERROR", pool.run_foreground(fail_on, 2).error)
        print("CRASH", pool.run_foreground(segfault_on, 1).error)
        print("TIMEOUT", pool.run_foreground(sleep_then, (60.0, 0), kill_after_s=1.0).error)
        print("HANDLER", signal.getsignal(signal.SIGINT) is signal.default_int_handler)
        print("C", pool.run_foreground(c_printf, 0).value)
        """,
    )
    proc = _run_parent(script, fork, preexec_fn=_sigint_default)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert "C-OUTPUT" in lines, proc.stdout  # the C library's buffer is written out
    lines.remove("C-OUTPUT")
    assert lines == [
        f"VALUE True {fork == '1'} x /dev/null",
        "ERROR ValueError: bad value 2",
        "CRASH crashed: signal 11 (SIGSEGV)",
        "TIMEOUT timed out after 1 s",
        "HANDLER True",
        "C 0",
    ], proc.stdout + proc.stderr


@pytest.mark.parametrize("fork", ["1", "0"])
def test_run_foreground_passes_sigterm_on_to_its_child(tmp_path: Path, fork: str) -> None:
    script = _parent_script(
        tmp_path,
        """
        print("STARTED", flush=True)
        res = pool.run_foreground(sleep_then, (60.0, 0), grace_s=10.0)
        print("RESULT", res.error, res.arg, flush=True)
        """,
    )
    proc = subprocess.Popen(
        [sys.executable, str(script)],
        env={**os.environ, pool.FORK_ENV: fork},
        stdout=subprocess.PIPE,
        stdin=subprocess.PIPE,  # the child's stdin is /dev/null all the same
        text=True,
    )
    assert proc.stdout is not None and proc.stdout.readline().strip() == "STARTED"
    time.sleep(1.5)  # the child sleeps
    t0 = time.perf_counter()
    proc.send_signal(signal.SIGTERM)
    out, _ = proc.communicate(timeout=30)
    assert time.perf_counter() - t0 < 8.0  # ended by the signal, not by the grace kill
    assert out.strip() == "RESULT crashed: signal 15 (SIGTERM) (15,)", out


@pytest.mark.parametrize("fork", ["1", "0"])
def test_children_end_when_their_parent_is_killed(tmp_path: Path, fork: str) -> None:
    script = _parent_script(tmp_path, "list(pool.run_tasks(sleep_then, [(60.0, 0)], workers=1))\n")
    proc = subprocess.Popen([sys.executable, str(script)], env={**os.environ, pool.FORK_ENV: fork})
    children = _children(proc.pid, 1)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and any(_alive(p) for p in children):
        time.sleep(0.1)
    assert not [pid for pid in children if _alive(pid)]


def _children(pid: int, n: int) -> list[int]:
    """The pids of ``pid``'s first ``n`` children, once they run."""
    deadline = time.monotonic() + 30
    found: list[int] = []
    parent_cmd = Path(f"/proc/{pid}/cmdline").read_bytes()
    while time.monotonic() < deadline and len(found) < n:
        time.sleep(0.1)
        found = []
        for entry in Path("/proc").iterdir():
            if entry.name.isdigit():
                try:
                    stat = (entry / "stat").read_text()
                    cmd = (entry / "cmdline").read_bytes()
                except OSError:
                    continue
                ppid = int(stat.rpartition(")")[2].split()[1])
                if ppid == pid and (b"child_main" in cmd or cmd == parent_cmd):  # or a fork
                    found.append(int(entry.name))
    time.sleep(0.5)  # let them start their tasks
    return found


def test_default_workers_is_the_cores_available() -> None:
    assert pool.default_workers() == len(os.sched_getaffinity(0))


@pytest.mark.parametrize("processes", [False, True])
def test_dask_twin_on_a_local_cluster(processes: bool) -> None:
    distributed = pytest.importorskip("dask.distributed")
    from oapp_sumo.exec import dask as exec_dask

    with (
        local_cluster(distributed, processes=processes) as cluster,
        distributed.Client(cluster, set_as_default=False) as client,
    ):
        results = {
            r.index: r
            for r in exec_dask.run_tasks(pid_and_shared, range(4), client=client, shared={"add": 1})
        }
        assert [results[i].value[1] for i in range(4)] == [1, 2, 3, 4]
        assert len({r.value[0] for r in results.values()}) == 4
        assert results[2].arg == 2
        bad = {r.index: r for r in exec_dask.run_tasks(segfault_on, range(2), client=client)}
        assert bad[1].error == "crashed: signal 11 (SIGSEGV)" and bad[0].value == 0
        by_address = list(exec_dask.run_tasks(square, [3], client=cluster.scheduler_address))
        assert by_address[0].value == 9
