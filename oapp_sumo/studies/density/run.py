"""Running a study: one run in this process (:func:`execute_run`) and the whole study
(:func:`run_study`): every run not yet in the folder, each in a fresh process
(:mod:`oapp_sumo.exec`; libsumo runs one simulation per process, and a SUMO crash then costs
only that run), locally ``--workers`` at a time or one task per run on a Dask cluster, each
row written the moment its run ends.

``--resume`` skips every run with a row in ``results/`` (``--retry-failed`` re-runs those
with status ``error``). A run that was cut off leaves no row and runs again from scratch, so
an interrupted and resumed study has exactly the rows of an uninterrupted one.
"""

from __future__ import annotations

import contextlib
import json
import re
import shutil
import tempfile
import time
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np

from oapp_sumo.config.loader import (
    UserError,
)
from oapp_sumo.exec import dask as exec_dask
from oapp_sumo.exec.pool import Progress, TaskResult, default_workers, forks_now, run_tasks
from oapp_sumo.sim import sumo_adapter
from oapp_sumo.sim.callbacks import RunCallback
from oapp_sumo.sim.emergence import ahead_of_ego
from oapp_sumo.sim.outputs import fcd_problem
from oapp_sumo.sim.sumo_files import read_road, read_vtype
from oapp_sumo.sim.timing import StepTimer
from oapp_sumo.studies.density.columns import EVENTS_KEY, SUMMARY_KEYS_IN_KEY, error_row, key_row
from oapp_sumo.studies.density.metrics import StudyMetrics
from oapp_sumo.studies.density.schema import Study
from oapp_sumo.studies.density.specs import RunSpec, expand_runs
from oapp_sumo.studies.density.store import prepare_folder, study_lock
from oapp_sumo.studies.density.traffic import (
    EGO_ID,
    EgoEntry,
    ForcedLaneChanges,
    lane_change_options,
    plan_traffic,
    write_routes,
)

DASK_CONNECT_TIMEOUT = "10s"
"""How long to try to reach the Dask scheduler."""
DASK_WORKER_WAIT_S = 10.0
"""[s] How long to wait for the scheduler's first worker before giving up."""
DASK_ADDRESS = re.compile(r"^((tcp|tls|ws|wss|ucx)://)?(\[[0-9a-fA-F:]+\]|[\w.-]+):\d{1,5}$")
"""A scheduler address: ``[PROTOCOL://]HOST:PORT`` (an IPv6 host in brackets)."""


def execute_run(
    spec: RunSpec,
    extra_callbacks: Sequence[RunCallback] = (),
    step_timer: StepTimer | None = None,
) -> dict[str, Any]:
    """Carry out one run in this process (call it in a fresh process) and return its row.

    ``extra_callbacks`` are added to the run's own (e.g. a timer of a benchmark);
    ``step_timer`` times the phases of every controlled step (benchmarks).
    """
    from oapp_sumo.config.parameter_sets import resolve_planner
    from oapp_sumo.config.scenario import EgoConfig, Scenario
    from oapp_sumo.sim.runner import Simulation

    study = spec.study
    out = spec.out_dir
    row = key_row(spec)
    try:
        if out.exists():
            shutil.rmtree(out)
        out.mkdir(parents=True)
        road = read_road(spec.network, study.road.edges, study.road.length_m)
        tv = spec.vtype_files[-1]
        car = read_vtype(tv, study.traffic.car_type, "traffic.car_type")
        truck = (
            read_vtype(tv, study.traffic.truck_type, "traffic.truck_type")
            if study.traffic.truck_share > 0
            else car
        )
        ego = read_vtype(spec.vtype_files[0], study.ego.vtype, "ego.vtype")
        plan = plan_traffic(
            road,
            spec.density_veh_per_km_lane,
            study.traffic,
            car,
            truck,
            ego,
            ego_lane=study.ego.lane,
            ego_start_pos_m=study.ego.start_pos_m,
            end_s=study.end_s,
            rng=np.random.default_rng(spec.seed_of("traffic")),
        )
        routes = write_routes(
            plan,
            road,
            out,
            comment=f"oapp-sumo study {study.name}, run {spec.run_id}, "
            f"traffic seed {spec.seed_of('traffic')}",
        )
        scenario = Scenario(
            name=study.name,
            network=str(spec.network),
            routes=(str(routes),),
            additional=tuple(str(p) for p in spec.vtype_files),
            step_length_s=study.step_length_s,
            duration_s=study.end_s,
            seed=spec.seed_of("sumo"),
            ego=EgoConfig(id=EGO_ID, planner=spec.planner),
            sensor=study.sensor,
            lateral_resolution_m=study.lateral_resolution_m,
            sumo_options=lane_change_options(study.lateral_resolution_m),
        )
        metrics = StudyMetrics(study.metrics, study.step_length_s, road.length_m, road.lane_count)
        changes = ForcedLaneChanges(
            study.lane_changes, spec.seed_of("lane-changes"), study.step_length_s
        )
        fcd = None if study.outputs.fcd == "none" else out / f"fcd.{study.outputs.fcd}"
        summary = Simulation(
            scenario,
            resolve_planner(spec.planner),
            out,
            fcd_path=fcd,
            callbacks=[metrics, *extra_callbacks],
            actors=[EgoEntry(study.warmup_s, study.ego.vtype), changes],
            progress=False,
            step_timer=step_timer,
        ).run()
    except Exception as exc:
        return error_row(spec, f"{type(exc).__name__}: {exc}")
    if fcd is not None and (problem := fcd_problem(fcd)) is not None:
        return error_row(spec, f"{fcd.name}: {problem}")
    if summary.get("trace_error"):
        return error_row(spec, str(summary["trace_error"]))
    (out / "lane_changes.json").write_text(
        json.dumps(
            {"events": changes.events, "cut_ins_unavailable": changes.cut_ins_unavailable},
            indent=1,
        )
        + "\n",
        encoding="utf-8",
    )
    for keep, names in (
        (study.outputs.trace, ["trace.csv"]),
        (study.outputs.ssm, ["ssm.xml"]),
        (study.outputs.routes, [routes.name]),
    ):
        if not keep:
            for name in names:
                (out / name).unlink(missing_ok=True)
    values = metrics.values()
    row.update(values)
    emergences = len(summary.get("emergence_times_s") or [])
    events = summary.get("emergence_events") or []
    reacts = [e["time_to_react_s"] for e in events if e["time_to_react_s"] is not None]
    row.update(
        vehicles_initial=plan.initial_count,
        vehicles_inflow=plan.inflow_count,
        trucks=plan.truck_count,
        ego_lane=plan.ego_lane,
        emergence_events=emergences,
        emergence_per_veh_km=emergences / values["distance_km"]
        if values["distance_km"] > 0
        else None,
        emergences_rss_unsafe=sum(bool(e["rss_violation"]) for e in events),
        emergences_rss_unsafe_ahead=sum(
            bool(e["rss_violation"]) and ahead_of_ego(e) for e in events
        ),
        min_time_to_react_s=min(reacts) if reacts else None,
        forced_lane_changes=len(changes.events),
        cut_ins=sum(e["kind"] == "cut_in" for e in changes.events),
        cut_ins_unavailable=changes.cut_ins_unavailable,
    )
    for key, value in summary.items():
        if key in SUMMARY_KEYS_IN_KEY or key == "emergence_events":  # the count stays
            continue
        row[key] = json.dumps(value) if isinstance(value, list | dict) else value
    row[EVENTS_KEY] = [{"run_id": spec.run_id, **e} for e in events]  # to events.csv
    return row


def execute_remote(
    spec: RunSpec, inputs: Mapping[str, bytes]
) -> tuple[dict[str, Any], dict[str, bytes]]:
    """A run on a Dask worker (in a fresh process): inputs and outputs travel as bytes.

    ``inputs`` holds the network and vType files by name (no shared file system); the run goes
    to a temporary folder and its kept files come back for the client to write into the study
    folder.
    """
    with tempfile.TemporaryDirectory(prefix="oapp-sumo-run-") as tmp:
        root = Path(tmp)
        names = {}
        for name, data in inputs.items():
            p = root / "inputs" / name
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_bytes(data)
            names[name] = p
        local = replace(
            spec,
            out_dir=root / "runs" / spec.run_id,
            network=names[spec.network.name],
            vtype_files=tuple(names[p.name] for p in spec.vtype_files),
        )
        row = execute_run(local)
        files = {}
        if local.out_dir.is_dir():
            for p in sorted(local.out_dir.rglob("*")):
                if p.is_file():
                    files[p.relative_to(local.out_dir).as_posix()] = p.read_bytes()
    return row, files


@dataclass
class StudyOutcome:
    """What :func:`run_study` did."""

    out_dir: Path
    total: int
    skipped: int
    ok: int
    failed: int
    wall_s: float
    rows: list[dict[str, Any]]


def run_study(
    study: Study,
    out_dir: Path,
    *,
    workers: int | None = None,
    executor: Literal["local", "dask"] = "local",
    scheduler: str | None = None,
    resume: bool = False,
    retry_failed: bool = False,
    progress: bool = True,
) -> StudyOutcome:
    """Run every run of ``study`` not yet in ``out_dir`` and write the results as they come."""
    t0 = time.perf_counter()
    with study_lock(out_dir):  # one study at a time in a folder
        client = _dask_client(scheduler) if executor == "dask" else None
        try:
            store = prepare_folder(study, out_dir, resume)
            runs = expand_runs(study, out_dir)
            order = [r.run_id for r in runs]
            done = store.rows()
            stale = set(done) - set(order)
            if stale:
                raise UserError(
                    f"--resume: {out_dir} has rows of runs not in the study: {sorted(stale)[0]}"
                )
            pending = [
                r
                for r in runs
                if r.run_id not in done or (retry_failed and done[r.run_id].get("status") != "ok")
            ]
            counts = {"ok": 0, "failed": 0}
            progress_bar = (
                Progress(desc=study.name, initial=len(runs) - len(pending), ok=_row_ok)
                if progress
                else None
            )
            try:
                if pending:
                    results = _results(pending, workers, client, progress_bar)
                    with contextlib.closing(results):
                        for row, files in results:
                            if files is not None:
                                store.write_run_files(row["run_id"], files)
                            store.write_row(row)
                            counts["ok" if row.get("status") == "ok" else "failed"] += 1
                            store.consolidate(order, force=False)
            finally:
                rows = store.consolidate(order, force=True)
        finally:
            if client is not None:
                client.close()
        return StudyOutcome(
            out_dir=out_dir,
            total=len(runs),
            skipped=len(runs) - len(pending),
            ok=counts["ok"],
            failed=counts["failed"],
            wall_s=time.perf_counter() - t0,
            rows=rows,
        )


#: the environment of a run process: one thread for the BLAS (runs go in parallel); a run
#: forked from the study gets the limit from :func:`one_blas_thread` instead
RUN_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}


def one_blas_thread() -> contextlib.AbstractContextManager[Any]:
    """While it lasts, one BLAS thread in this process and in the runs forked from it
    (:data:`RUN_ENV` says so to a new interpreter; a fork's BLAS read it when numpy was
    loaded here, so threadpoolctl sets it here and the forks inherit it)."""
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=1)


def _results(
    pending: Sequence[RunSpec], workers: int | None, client: Any, progress: Progress | None
) -> Iterator[tuple[dict[str, Any], dict[str, bytes] | None]]:
    """(row, run files or None) per run as the runs end: locally, or on the Dask cluster."""
    timeout = pending[0].study.run_timeout_s
    if client is None:
        if forks_now():
            sumo_adapter.preload()  # once here, not in every run forked from here
        with one_blas_thread():
            local = run_tasks(
                execute_run,
                pending,
                workers=workers or default_workers(),
                timeout_s=timeout,
                env=RUN_ENV,
                progress=progress,
            )
            for res in local:
                yield _row_of(res, res.value), None
        return
    names = [pending[0].network, *pending[0].vtype_files]
    if len({p.name for p in names}) != len(names):
        raise UserError("--executor dask: the network and vType files need distinct file names")
    inputs = {p.name: p.read_bytes() for p in names}
    remote = exec_dask.run_tasks(
        execute_remote,
        pending,
        client=client,
        timeout_s=timeout,
        env=RUN_ENV,
        shared=inputs,
        progress=progress,
    )
    for res in remote:
        row, files = res.value if res.ok else (None, None)
        yield _row_of(res, row), files


def _row_of(res: TaskResult, row: dict[str, Any] | None) -> dict[str, Any]:
    """The row of a finished task: the run's own, or an error row if its process failed."""
    if not res.ok or row is None:
        row = error_row(res.arg, res.error or "no result")
    if res.wall_s > 0:
        row["run_wall_time_s"] = round(res.wall_s, 3)
    return row


def _row_ok(res: TaskResult) -> bool:
    if not res.ok:
        return False
    row = res.value[0] if isinstance(res.value, tuple) else res.value
    return row.get("status") == "ok"


def _dask_client(scheduler: str | None) -> Any:
    """A client of the Dask scheduler at ``scheduler`` (UserError if it cannot be reached)."""
    try:
        import dask.distributed  # noqa: F401
    except ImportError:
        raise UserError(
            "--executor dask: dask.distributed is not installed; pip install 'oapp-sumo[dask]'"
        ) from None
    if not scheduler:
        raise UserError("--executor dask needs --scheduler ADDRESS (e.g. tcp://host:8786)")
    if not DASK_ADDRESS.match(scheduler):
        raise UserError(
            f"--scheduler: value {scheduler!r} is not allowed; expected a Dask scheduler "
            "address PROTOCOL://HOST:PORT (tcp, tls, ws, wss, ucx) or HOST:PORT, e.g. "
            "tcp://10.0.0.5:8786"
        )
    try:
        client = exec_dask.connect(scheduler, timeout=DASK_CONNECT_TIMEOUT)
    except (OSError, TimeoutError, ValueError) as exc:
        raise UserError(
            f"--scheduler: cannot reach the Dask scheduler at {scheduler!r}: {exc}"
        ) from None
    try:
        client.wait_for_workers(1, timeout=DASK_WORKER_WAIT_S)
    except (OSError, TimeoutError) as exc:
        client.close()
        raise UserError(
            f"--scheduler: the Dask scheduler at {scheduler!r} has no workers (waited "
            f"{DASK_WORKER_WAIT_S:g} s: {exc}); start some with 'dask worker {scheduler}'"
        ) from None
    return client
