"""The ``oapp-sumo`` command line: the one place where the pieces are wired together.

Built on click (a well-kept CLI library: typed options, help, and usage errors that already
exit with status 2). Every user error, ours or click's, is one line on stderr and exit 2.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any

import click

from oapp_sumo.cli.options import out_option, quiet_option, workers_option
from oapp_sumo.config.loader import UserError
from oapp_sumo.core import kernels
from oapp_sumo.sim.faults import PlannerError
from oapp_sumo.sim.interrupt import RunInterrupted, interrupt_handlers


def _default_out(kind: str, name: str) -> Path:
    stamp = time.strftime("%Y%m%d-%H%M%S")
    base = Path("runs") / f"{kind}-{name}-{stamp}"
    out, i = base, 1
    while out.exists():
        i += 1
        out = base.with_name(f"{base.name}-{i}")
    return out


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="oapp-sumo")
@click.option(
    "--debug", is_flag=True, help="On an error, show Python's traceback (for a bug report)."
)
def cli(debug: bool) -> None:
    """Occlusion-aware potential-field path planning (PF-OAPP) co-simulated with SUMO."""


@cli.command()
@click.argument("scenario", type=click.Path(path_type=Path))
@click.option(
    "--planner",
    "planner_spec",
    default=None,
    help="pf-cs, pf-sp, pf-oapp, pf-oapp-anticipate, a parameter-set YAML, or module:Class "
    "(default: the scenario's ego.planner).",
)
@click.option(
    "--ego", "ego_id", default=None, help="Vehicle to control (required with a SUMO configuration)."
)
@out_option()
@click.option("--seed", type=int, default=None, help="Random seed (default: the scenario's).")
@click.option("--end", "end_s", type=float, default=None, help="Simulated seconds to run.")
@click.option(
    "--fcd",
    "fcd_path",
    type=click.Path(path_type=Path),
    default=None,
    help="SUMO FCD output of every vehicle: .xml, .xml.gz, .csv or .parquet.",
)
@click.option("--gui", is_flag=True, help="Watch the run in sumo-gui (needs a display).")
@click.option(
    "--delay",
    "delay_ms",
    type=click.IntRange(min=0),
    default=100,
    show_default=True,
    help="With --gui: sumo-gui's delay between steps [ms].",
)
@click.option(
    "--screenshot",
    "screenshot_dir",
    type=click.Path(file_okay=False, path_type=Path),
    default=None,
    help="With --gui: save sumo-gui's view as PNG files (t0012.50.png) into this folder.",
)
@click.option(
    "--screenshot-every",
    "screenshot_every_s",
    type=click.FloatRange(min=0, min_open=True),
    default=1.0,
    show_default=True,
    help="With --screenshot: simulated seconds between screenshots.",
)
@click.option(
    "--timeout",
    "timeout_s",
    type=click.FloatRange(min=0, min_open=True),
    default=None,
    help="Wall seconds after which the run ends (end_reason 'timeout', exit status 1).",
)
@quiet_option
def run(
    scenario: Path,
    planner_spec: str | None,
    ego_id: str | None,
    out_dir: Path | None,
    seed: int | None,
    end_s: float | None,
    fcd_path: Path | None,
    gui: bool,
    delay_ms: int,
    screenshot_dir: Path | None,
    screenshot_every_s: float,
    timeout_s: float | None,
    quiet: bool,
) -> None:
    """Run SCENARIO: a scenario YAML, a shipped scenario's name, or a SUMO configuration
    (.sumocfg, .cfg, any XML with root <configuration>) with --ego ID."""
    from oapp_sumo.config.parameter_sets import resolve_planner
    from oapp_sumo.config.scenario import (
        find_scenario,
        load_scenario,
        scenario_from_sumocfg,
        scenario_kind,
    )
    from oapp_sumo.sim.jobs import RunJob
    from oapp_sumo.sim.outputs import (
        check_fcd_target,
        check_new_out,
        check_out_usable,
        fcd_problem,
        staged_path,
        staged_run_folder,
    )
    from oapp_sumo.sim.supervise import RunFailedError, SumoCrashedError, run_supervised

    if screenshot_dir is not None and not gui:
        raise UserError("--screenshot needs --gui (sumo-gui takes the screenshots)")
    if gui:  # no display: one line before anything is loaded
        from oapp_sumo.sim.sumo_adapter import display_problem

        problem = display_problem()
        if problem is not None:
            raise UserError(f"--gui needs a display ({problem})")
    from oapp_sumo.sim.sumo_files import check_demand

    scenario = find_scenario(scenario)
    if scenario_kind(scenario) == "sumocfg":
        if ego_id is None:
            raise UserError(
                f"{scenario}: a SUMO configuration needs --ego ID (the vehicle to control)"
            )
        sc = scenario_from_sumocfg(scenario, ego_id, planner_spec or "pf-oapp")
    else:
        sc = load_scenario(scenario)
        if ego_id is not None:
            from dataclasses import replace

            try:
                sc = replace(sc, ego=replace(sc.ego, id=ego_id))
            except ValueError as exc:
                raise UserError(f"{scenario}: --ego {ego_id}: {exc}") from None
    spec = planner_spec or sc.ego.planner
    try:
        planners = resolve_planner(spec, base_dir=scenario.parent)
    except UserError as exc:
        if planner_spec is not None:
            raise
        # the spec came from the scenario file: name the file and its key
        raise UserError(f"{scenario}: key 'ego.planner': {exc}") from None
    check_demand(sc)  # the ego's departure and the events' vehicles, before SUMO starts
    out = out_dir or _default_out(sc.name, planners.name)
    check_new_out(out)  # a run never overwrites another's files
    check_out_usable(out)
    if fcd_path is not None:
        check_fcd_target(fcd_path, out)
    callbacks = []
    if gui:
        from oapp_sumo.sim.gui import GuiView

        callbacks.append(GuiView(sc.sensor.range_m, screenshot_dir, screenshot_every_s))
    # SIGTERM/SIGINT while no run's process is there to pass them to (before it starts,
    # after it ends) unwind here too, so that the run folder is moved into place
    restore_handlers = interrupt_handlers()
    try:
        # written into a temporary sibling, moved into place when the run ends
        with staged_run_folder(out) as stage:
            fcd = staged_path(fcd_path, out, stage)
            if gui:  # sumo-gui is a process of its own already
                from oapp_sumo.sim.runner import Simulation

                summary = Simulation(
                    sc,
                    planners,
                    stage,
                    seed=seed,
                    end_s=end_s,
                    fcd_path=fcd,
                    callbacks=callbacks,
                    progress=not quiet,
                    backend="traci",
                    gui_delay_ms=delay_ms,
                    timeout_s=timeout_s,
                ).run()
            else:  # in a child process: a SUMO crash costs the run, not its files
                job = RunJob(
                    sc,
                    spec,
                    stage,
                    seed=seed,
                    end_s=end_s,
                    fcd_path=fcd,
                    base_dir=scenario.parent,
                    timeout_s=timeout_s,
                    progress=not quiet,
                )
                summary = run_supervised(job, planners.name)
    except (UserError, PlannerError):
        # a run that got going (the ego never departed, the planner failed) keeps its files
        # and still reports how it ended
        written = out / "summary.json"
        if not quiet and written.is_file():
            click.echo(summary_line(json.loads(written.read_text(encoding="utf-8")), out))
        raise
    except SumoCrashedError as exc:
        if not quiet:
            click.echo(summary_line(exc.summary, out))
        raise click.ClickException(
            f"SUMO crashed, the run's process ended ({exc}); the summary and the trace so far "
            f"are in {out}"
        ) from None
    except RunFailedError as exc:
        if exc.traceback and click.get_current_context().find_root().params.get("debug"):
            click.echo(exc.traceback, err=True)  # the child's, for --debug
        raise click.ClickException(f"the run failed: {exc}") from None
    finally:
        restore_handlers()
    if not quiet:
        click.echo(summary_line(summary, out))
    for warning in run_warnings(summary, sc):
        click.echo(f"oapp-sumo: warning: {warning}", err=True)
    if summary["end_reason"] == "timeout":
        raise click.ClickException(f"the run timed out after {timeout_s:g} s (--timeout)")
    if summary.get("trace_error"):
        raise click.ClickException(
            f"{summary['trace_error']}: the trace keeps its first {summary['trace_rows']} "
            f"rows; summary.json is complete -> {out}"
        )
    if fcd_path is not None and (problem := fcd_problem(fcd_path)) is not None:
        raise click.ClickException(f"--fcd: {fcd_path}: {problem}; summary.json is complete")
    if summary.get("planner_fallback_steps"):
        raise PlannerError(
            f"planner {summary.get('planner')!r} ({planners.source}) returned a non-finite plan at "
            f"{summary['planner_fallback_steps']} steps (first at "
            f"t = {summary['planner_fallback_first_s']:.2f} s); the ego braked in lane there "
            f"(trace.csv column planner_fallback) -> {out}"
        )


def run_warnings(summary: dict[str, Any], sc: Any) -> list[str]:
    """One-line warnings about a finished run: delayed departures, events that did nothing,
    the network's lane jumps where the ego left the road."""
    out = []
    jumps = summary.get("lane_jumps_before_leaving_road") or []
    for jump in jumps[:1]:
        more = f" (and {len(jumps) - 1} more there)" if len(jumps) > 1 else ""
        b = jump["before_m"]
        where = f"{b:.0f} m after" if b >= 0.5 else f"{max(-b, 0.0):.0f} m before"
        out.append(
            f"scenario '{sc.name}': the ego left the road {where} "
            f"the network's lanes {jump['from_lane']!r} -> {jump['to_lane']!r}{more}, "
            f"connected {jump['sideways_m']:.1f} m sideways within {jump['length_m']:.1f} m: "
            "SUMO's drivers jump like that, a car cannot (lanes connected across a lane drop "
            "or addition without being aligned?)"
        )
    if summary.get("delayed_departures"):
        out.append(
            f"scenario '{sc.name}': SUMO delayed {summary['delayed_departures']} departures "
            f"(their place was taken: overlapping departures?), the first of vehicle "
            f"{summary['delayed_departure_first']!r}, the longest by "
            f"{summary['delayed_departure_max_s']:.2f} s"
        )
    for fired in summary.get("events_fired") or []:
        if "skipped" in fired:
            out.append(
                f"scenario '{sc.name}': the event of vehicle {fired['vehicle']!r} at "
                f"t = {fired['time_s']:.2f} s was skipped: the vehicle was {fired['skipped']}"
            )
    return out


def _count(value: Any) -> str:
    return "-" if value is None else str(value)


def summary_line(summary: dict[str, Any], out: Path) -> str:
    """The one line a run ends with: how it ended, when, and the main numbers."""

    def num(key: str, unit: str) -> str:
        value = summary.get(key)
        return "-" if value is None else f"{value:.2f} {unit}"

    return (
        f"{summary.get('planner', '?')}: {summary.get('end_reason', '?')} at "
        f"{num('sim_time_s', 's')} simulated, {summary.get('steps', 0)} steps in "
        f"{num('wall_time_s', 's')}; collisions {_count(summary.get('collisions', 0))}, "
        f"max lateral deviation {num('max_lateral_deviation_m', 'm')}, "
        f"min speed {num('min_speed_mps', 'm/s')} -> {out}"
    )


@cli.command()
@out_option()
@click.option(
    "--sweep",
    is_flag=True,
    help="Also rerun the scenario over the training and held-out variants (sweep.csv).",
)
@click.option(
    "--calibrate",
    is_flag=True,
    help="Instead: fit the paper set's free parameters on the training variants and write "
    "calibration.md, sensitivity.csv and sensitivity.png (docs/reproduction.md).",
)
@click.option(
    "--sensitivity-variants",
    type=click.IntRange(min=0),
    default=None,
    help="With --sweep: held-out variants of the sensitivity study (sensitivity.png; "
    "default 6, 0: none).",
)
@workers_option("Parallel runs, one process each (default: the number of cores).")
@quiet_option
def reproduce(
    out_dir: Path | None,
    sweep: bool,
    calibrate: bool,
    sensitivity_variants: int | None,
    workers: int | None,
    quiet: bool,
) -> None:
    """Reproduce the paper: PF-CS, PF-SP and PF-OAPP, figures and report.md."""
    from oapp_sumo.sim.outputs import check_out_usable
    from oapp_sumo.studies.paper.reproduce import reproduce as run_reproduction

    out = out_dir or _default_out("reproduce", "paper")
    check_out_usable(out)
    if calibrate:
        from oapp_sumo.exec.pool import default_workers
        from oapp_sumo.studies.paper.calibrate import calibrate as run_calibration

        cal = run_calibration(out, workers=workers or default_workers(), progress=not quiet)
        if not quiet:
            chosen = ", ".join(f"{k} {v:g}" for k, v in cal.chosen.items())
            click.echo(f"chosen: {chosen} -> {out / 'calibration.md'}")
        return
    from oapp_sumo.studies.paper.reproduce import N_SENSITIVITY

    n_sens = N_SENSITIVITY if sensitivity_variants is None else sensitivity_variants
    done = run_reproduction(
        out, sweep=sweep, workers=workers, progress=not quiet, sensitivity_variants=n_sens
    )
    if not quiet:
        click.echo(f"claims: {done.passed}/{done.claims} PASS -> {done.report}")


from oapp_sumo.cli.study import study_cmd  # noqa: E402  (its own module; registered here)

cli.add_command(study_cmd)


def _debug(argv: list[str] | None) -> bool:
    """``--debug`` given before the command (the group's option)."""
    args = sys.argv[1:] if argv is None else argv
    for a in args:
        if a == "--debug":
            return True
        if not a.startswith("-"):
            return False
    return False


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def main(argv: list[str] | None = None) -> None:
    """Console entry point: one line on stderr for every error, no traceback (``--debug``
    shows it). Exit status 2: bad input (ours or click's); 1: the planner failed, a file
    could not be written (a full disk), or an internal error; 130/143: interrupted."""
    debug = _debug(argv)
    try:
        problem = kernels.env_error()
        if problem is not None:
            raise UserError(problem)
        cli.main(args=argv, prog_name="oapp-sumo", standalone_mode=False)
    except UserError as exc:
        if debug:
            raise
        click.echo(f"oapp-sumo: error: {_one_line(exc)}", err=True)
        sys.exit(2)
    except PlannerError as exc:  # the planner's failure, not the user's input
        if debug:
            raise
        click.echo(f"oapp-sumo: error: {_one_line(exc)}", err=True)
        sys.exit(exc.exit_status)
    except click.exceptions.Abort:
        click.echo("oapp-sumo: aborted", err=True)
        sys.exit(130)
    except click.ClickException as exc:
        click.echo(f"oapp-sumo: error: {exc.format_message()}", err=True)
        sys.exit(exc.exit_code)
    except KeyboardInterrupt:
        click.echo("oapp-sumo: interrupted", err=True)
        sys.exit(130)
    except RunInterrupted as exc:  # SIGTERM or SIGINT during a run: its files are written
        click.echo(f"oapp-sumo: interrupted ({exc})", err=True)
        sys.exit(exc.exit_status)
    except OSError as exc:  # a file could not be written or read: a full disk, a lost folder
        if debug:
            raise
        where = f"{exc.filename}: " if exc.filename else ""
        click.echo(
            f"oapp-sumo: error: {where}{_one_line(exc.strerror or exc)} "
            f"({type(exc).__name__}; --debug shows the traceback)",
            err=True,
        )
        sys.exit(1)
    except Exception as exc:  # a bug of ours or of a library: one line, --debug for more
        if debug:
            raise
        click.echo(
            f"oapp-sumo: internal error: {type(exc).__name__}: {_one_line(exc)} "
            "(rerun with --debug for the traceback, and report it)",
            err=True,
        )
        sys.exit(1)


if __name__ == "__main__":
    main()
