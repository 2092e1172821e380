"""``oapp-sumo study``: run a traffic-density study, resume it, or redraw its report."""

from __future__ import annotations

from pathlib import Path

import click

from oapp_sumo.cli.options import out_option, quiet_option, workers_option
from oapp_sumo.config.loader import UserError


@click.command("study")
@click.argument("study_file", required=False, type=click.Path(path_type=Path))
@click.option("--quick", is_flag=True, help="Run the study file's small 'quick' variant.")
@out_option("Study folder (default: runs/<study name>).", metavar="DIR")
@workers_option("Runs at a time on this machine (default: the number of cores).")
@click.option(
    "--executor",
    type=click.Choice(["local", "dask"]),
    default="local",
    show_default=True,
    help="Local process pool, or a Dask distributed cluster (needs --scheduler).",
)
@click.option("--scheduler", default=None, help="Dask scheduler address, e.g. tcp://host:8786.")
@click.option("--resume", is_flag=True, help="Continue the study in --out: skip finished runs.")
@click.option("--retry-failed", is_flag=True, help="With --resume: run failed runs again.")
@click.option(
    "--report",
    "report_dir",
    type=click.Path(path_type=Path),
    default=None,
    metavar="DIR",
    help="Only redraw summary.md, aggregate.csv and plots/ of the study folder DIR.",
)
@quiet_option
def study_cmd(
    study_file: Path | None,
    quick: bool,
    out_dir: Path | None,
    workers: int | None,
    executor: str,
    scheduler: str | None,
    resume: bool,
    retry_failed: bool,
    report_dir: Path | None,
    quiet: bool,
) -> None:
    """Run the traffic-density study STUDY_FILE (densities × planners × seeds).

    Runs go in parallel and are written as they finish; --resume continues an interrupted
    study, --report DIR redraws summary.md and the plots from DIR/results.csv. The file
    format is in docs/study-format.md.
    """
    from oapp_sumo.studies.density import aggregate
    from oapp_sumo.studies.density.run import run_study
    from oapp_sumo.studies.density.schema import load_study
    from oapp_sumo.studies.density.store import ResultStore, read_table

    if report_dir is not None:
        if study_file is not None:
            raise UserError("--report: give either a study file or --report DIR, not both")
        table = report_dir / "results.csv"
        if not table.is_file():
            rows_dir = report_dir / "results"
            if not rows_dir.is_dir():
                raise UserError(f"--report: {report_dir} has no results.csv (not a study folder)")
            ResultStore(report_dir).consolidate()
        rows = read_table(table)
        if not rows:
            raise UserError(f"--report: {table} has no rows")
        aggregate.write_report(report_dir, rows, rows[0].get("study") or report_dir.name)
        if not quiet:
            click.echo(f"report of {len(rows)} runs -> {report_dir}")
        return
    if study_file is None:
        raise UserError("study: give a study file, or --report DIR")
    if executor == "dask" and not scheduler:
        raise UserError("--executor dask needs --scheduler ADDRESS (e.g. tcp://host:8786)")
    if scheduler and executor != "dask":
        raise UserError("--scheduler: only with --executor dask")
    if workers is not None and executor == "dask":
        raise UserError("--workers: only with --executor local (Dask workers set their threads)")
    if retry_failed and not resume:
        raise UserError("--retry-failed: only with --resume")
    st = load_study(study_file, quick=quick)
    out = out_dir or Path("runs") / st.name
    outcome = run_study(
        st,
        out,
        workers=workers,
        executor=executor,  # type: ignore[arg-type]
        scheduler=scheduler,
        resume=resume,
        retry_failed=retry_failed,
        progress=not quiet,
    )
    rows = read_table(out / "results.csv")
    if rows:
        aggregate.write_report(out, rows, st.name)
    if not quiet:
        click.echo(
            f"study {st.name}: {outcome.total} runs ({outcome.skipped} already done, "
            f"{outcome.ok} ok, {outcome.failed} failed now) in {outcome.wall_s:.1f} s -> {out}"
        )
        if outcome.failed:
            click.echo(
                f"{outcome.failed} runs failed; their errors are in {out / 'results.csv'} "
                "(column error) and summary.md",
                err=True,
            )
