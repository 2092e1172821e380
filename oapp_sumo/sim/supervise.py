"""A run in a child process (``oapp-sumo run``): if SUMO dies, the run's files survive.

SUMO can crash outright (a segfault inside libsumo, or SUMO calling ``exit``), which takes
the whole process with it. :func:`run_supervised` therefore carries out a
:class:`~oapp_sumo.sim.runner.RunJob` in a fresh process that writes into the run folder as
usual (the trace streams there), while this process waits for it:

- the run ends normally: its summary comes back; a user error, an interruption or an error
  of the run comes back as the same exception here (:class:`RunFailedError` for an error);
- SIGTERM / SIGINT sent to this process are passed on to the child (both as SIGTERM: the
  child runs SUMO, which may take SIGINT for itself), whose run finishes its files with
  ``end_reason: interrupted`` (:mod:`oapp_sumo.sim.interrupt`); then
  :class:`~oapp_sumo.sim.interrupt.RunInterrupted` is raised here for the signal this
  process got (also when the run had ended before the signal reached it: its files then say
  how it ended, and the command still reports the signal; a run that failed, a user error,
  the planner's fault or an error, reports its failure instead);
- the child dies (killed by a signal, or exits without a result): the trace is cut back to its
  last complete row and a ``summary.json`` is written here with ``end_reason: sumo_crashed``,
  the steps and simulated time the trace holds, and ``crash`` saying how the process ended;
  then :class:`SumoCrashedError` is raised;
- ``--timeout``: the run stops itself at the timeout (``end_reason: timeout``); a child that
  cannot (stuck inside one step) is killed :data:`TIMEOUT_GRACE_S` later and its summary is
  written here with ``end_reason: timeout``.
"""

from __future__ import annotations

import json
import signal
import time
from pathlib import Path
from typing import Any

from oapp_sumo.config.loader import UserError
from oapp_sumo.config.run_folder import SUMMARY_FILE, TRACE_FILE
from oapp_sumo.sim.faults import PlannerError
from oapp_sumo.sim.interrupt import RunInterrupted, interrupt_handlers, signals_held
from oapp_sumo.sim.jobs import RunJob

__all__ = ["TIMEOUT_GRACE_S", "RunFailedError", "SumoCrashedError", "run_supervised"]

#: [s] how long after its ``--timeout`` a run that does not stop itself is killed
TIMEOUT_GRACE_S = 10.0
#: [s] how long after SIGTERM/SIGINT was passed on a run that does not end is killed
INTERRUPT_GRACE_S = 30.0


class SumoCrashedError(Exception):
    """The run's process died (SUMO crashed); ``summary`` is what was written for it."""

    def __init__(self, summary: dict[str, Any]) -> None:
        super().__init__(summary["crash"])
        self.summary = summary


class RunFailedError(Exception):
    """The run raised an error (not a user error); one line, with the child's traceback."""

    def __init__(self, message: str, traceback: str | None = None) -> None:
        super().__init__(message)
        self.traceback = traceback


def _child(job: RunJob) -> tuple[str, Any]:
    """In the child: run ``job``; how it ended as ``(status, payload)`` (picklable)."""
    import traceback

    from oapp_sumo.sim.runner import run_job  # the simulation: imported by the child only

    restore = interrupt_handlers()  # a signal before the run starts counts as an interruption
    try:
        summary, _ = run_job(job)
        return "ok", summary
    except UserError as exc:
        return "user_error", str(exc)
    except PlannerError as exc:  # the planner's failure: its summary is written
        return "planner_error", str(exc)
    except RunInterrupted as exc:
        return "interrupted", exc.signum
    except KeyboardInterrupt:
        return "interrupted", int(signal.SIGINT)
    except Exception as exc:
        return "error", (f"{type(exc).__name__}: {exc}", traceback.format_exc())
    finally:
        restore()


def complete_trace_rows(trace: Path) -> list[str]:
    """Cut ``trace`` back to its header and complete rows; returns its lines (a crash can
    leave half a row)."""
    if not trace.is_file():
        return []
    data = trace.read_bytes()
    end = data.rfind(b"\n") + 1
    if end < len(data):
        with open(trace, "r+b") as f:
            f.truncate(end)
        data = data[:end]
    return data.decode("utf-8", errors="replace").splitlines()


def _summary_after_death(
    job: RunJob, planner: str, seed: int, end_reason: str, how: str, wall_s: float
) -> dict[str, Any]:
    """The summary of a run whose process died, from what its folder holds."""
    lines = complete_trace_rows(job.out_dir / TRACE_FILE)
    rows = lines[1:]
    sim_time = None
    if rows:
        header = lines[0].split(",")
        last = dict(zip(header, rows[-1].split(","), strict=False))
        sim_time = round(float(last["time_s"]) + job.scenario.step_length_s, 9)
    return {
        "planner": planner,
        "scenario": job.scenario.name,
        "seed": seed,
        "sumo_version": None,
        "steps": len(rows),
        "sim_time_s": sim_time,
        "wall_time_s": round(wall_s, 3),
        "collisions": None,
        "end_reason": end_reason,
        "crash": how,
    }


def run_supervised(job: RunJob, planner_name: str) -> dict[str, Any]:
    """Carry out ``job`` in a child process (see the module); returns its summary.

    ``planner_name`` names the planner in a summary written here.
    """
    from oapp_sumo.exec.pool import run_foreground

    limit = None if job.timeout_s is None else job.timeout_s + TIMEOUT_GRACE_S
    t0 = time.perf_counter()
    res = run_foreground(
        _child, job, kill_after_s=limit, grace_s=INTERRUPT_GRACE_S, send_as=signal.SIGTERM
    )
    forwarded: tuple[int, ...] = res.arg
    summary_file = job.out_dir / SUMMARY_FILE
    if res.ok:
        status, payload = res.value
        if status == "ok" and forwarded:  # the signal came as the run's process was ending:
            raise RunInterrupted(forwarded[0])  # its files stay as the run wrote them
        if status == "ok":
            return payload
        if status == "user_error":
            raise UserError(payload)
        if status == "planner_error":
            raise PlannerError(payload)
        if status == "interrupted":
            raise RunInterrupted(forwarded[0] if forwarded else payload)
        raise RunFailedError(*payload)
    if summary_file.is_file():  # died after the run was written (e.g. at SUMO's teardown)
        try:
            summary = json.loads(summary_file.read_text(encoding="utf-8"))
        except ValueError:
            summary = None
        if isinstance(summary, dict) and "end_reason" in summary:
            if forwarded:  # killed by the passed-on signal as it was ending
                raise RunInterrupted(forwarded[0])
            return summary
    seed = job.scenario.seed if job.seed is None else job.seed
    wall = time.perf_counter() - t0
    if forwarded:  # passed on a signal, and the run died or did not end in time
        reason = "interrupted"
    elif res.error and res.error.startswith("timed out"):
        reason = "timeout"
    else:
        reason = "sumo_crashed"
    with signals_held():  # not cut short by a second signal (the trace is cut back too)
        summary = _summary_after_death(job, planner_name, seed, reason, res.error or "?", wall)
        summary_file.write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    if reason == "interrupted":
        raise RunInterrupted(forwarded[0])
    if reason == "timeout":
        return summary
    raise SumoCrashedError(summary)
