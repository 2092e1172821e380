"""Recording: ``trace.csv`` (:class:`TraceWriter`) and ``encounter.npz`` (the encounter).

Both files are read back by :mod:`oapp_sumo.config.run_folder`. The trace's rows are built
from each :class:`~oapp_sumo.sim.step.StepRecord` by column name (:data:`TRACE_FIELDS`).


:class:`EncounterRecorder` is a :class:`~oapp_sumo.sim.runner.RunCallback`; constructed with no
arguments, it can be passed as a factory: ``RunJob(callbacks=(EncounterRecorder,))``. Per
step it buffers raw arrays only (a few list appends): the ego box, the sensor point, the local
path and every vehicle around the ego with its box and perception label. The blind area is
computed when drawing (:mod:`oapp_sumo.core.blind_area`), not in the loop.

Frames: everything is in the world frame (SUMO's x/y in metres, headings in radians
counter-clockwise from +x). Boxes are rows ``[x_center_m, y_center_m, length_m, width_m,
heading_rad]``. The lane markings are sampled polylines of the road frame's lines
``d = const`` (see :class:`~oapp_sumo.core.frames.Centerline`).

File layout (all arrays; ``T`` steps, ``K`` vehicle rows in total, ``M`` path points):

=====================  ===========  ======================================================
key                    shape        meaning
=====================  ===========  ======================================================
``time_s``             (T,)         step time [s]
``ego_box``            (T, 5)       the ego's box
``sensor_xy``          (T, 2)       sensor point [m]
``path_xy``            (T, M, 2)    the ego's local path [m]
``veh_start``          (T + 1,)     rows ``veh_start[t]:veh_start[t+1]`` belong to step t
``veh_id``             (K,)         index into ``ids``
``veh_box``            (K, 5)       box of each vehicle row
``veh_label``          (K,)         :class:`~oapp_sumo.core.perception.Label` value (int8)
``ids``                (V,)         vehicle ids (str)
``marking_xy``         (L, S, 2)    lane markings (edges and dividers), right to left [m]
``marking_d_m``        (L,)         their lateral offsets in the road frame [m]
``lane_center_d_m``    (N,)         lane centres in the road frame [m]
``centerline_xy``      (P, 2)       the road frame's reference line (lane 0's centre) [m]
``sensor_range_m``     ()           sensor range [m]
=====================  ===========  ======================================================
"""

from __future__ import annotations

import contextlib
import csv
import io
import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

import numpy as np

from oapp_sumo.config.run_folder import ENCOUNTER_FILE, TRACE_COLUMNS
from oapp_sumo.sim.callbacks import RunCallback
from oapp_sumo.sim.step import StepRecord

if TYPE_CHECKING:
    from oapp_sumo.sim.runner import Run

__all__ = ["TRACE_FIELDS", "EncounterRecorder", "PlannerFallbacks", "TraceWriter"]

#: column of ``trace.csv`` -> its value at a step (the order is :data:`TRACE_COLUMNS`)
TRACE_FIELDS: dict[str, Callable[[StepRecord], float | int]] = {
    "time_s": lambda r: round(r.time_s, 6),
    "x_m": lambda r: r.ego.x_m,
    "y_m": lambda r: r.ego.y_m,
    "yaw_deg": lambda r: math.degrees(r.ego.yaw_rad),
    "sideslip_deg": lambda r: math.degrees(r.ego.sideslip_rad),
    "yaw_rate_dps": lambda r: math.degrees(r.ego.yaw_rate_rps),
    "steer_deg": lambda r: math.degrees(r.steer_rad),
    "speed_mps": lambda r: r.ego.vx_mps,
    "speed_ref_mps": lambda r: r.plan.speed_ref_mps,
    "accel_mps2": lambda r: r.accel_mps2,
    "fx": lambda r: r.plan.diagnostics.fx,
    "fy": lambda r: r.plan.diagnostics.fy,
    "alpha1": lambda r: r.plan.diagnostics.alpha1,
    "alpha2": lambda r: r.plan.diagnostics.alpha2,
    "occluded_count": lambda r: r.perception.occluded_count,
    "emerged_count": lambda r: r.perception.emerged_count,
    "lane_index": lambda r: r.lane_index,
    "s_m": lambda r: r.s_m,
    "d_m": lambda r: r.d_m,
    "yaw_rel_deg": lambda r: math.degrees(r.yaw_rel_rad),
    "force_attractive_x": lambda r: r.plan.diagnostics.force_attractive_x,
    "force_edge_y": lambda r: r.plan.diagnostics.force_edge_y,
    "force_divider_y": lambda r: r.plan.diagnostics.force_divider_y,
    "force_obstacles_x": lambda r: r.plan.diagnostics.force_obstacles_x,
    "force_obstacles_y": lambda r: r.plan.diagnostics.force_obstacles_y,
    "accel_des_mps2": lambda r: r.plan.diagnostics.accel_des_mps2,
    "local_minimum": lambda r: int(r.plan.diagnostics.local_minimum),
    "rss_violation": lambda r: int(r.rss_violation),
    "perceived_count": lambda r: r.perceived_count,
    "cross_track_m": lambda r: r.cross_track_m,
    "planner_fallback": lambda r: int(r.planner_fallback),
}
if tuple(TRACE_FIELDS) != TRACE_COLUMNS:  # pragma: no cover - caught by the tests at import
    raise ImportError("TRACE_FIELDS and run_folder.TRACE_COLUMNS name different columns")


def _cell(value: float | int) -> str:
    return repr(round(value, 9)) if isinstance(value, float) else str(value)


class TraceWriter(RunCallback):
    """Streams ``trace.csv``: the rows go out at least every ``flush_every_s`` of simulated
    time (by the rows' ``time_s``) or every ``flush_every`` rows, each chunk in one write of
    whole lines, so a killed run keeps complete rows up to about a second before it died.

    If the file cannot be written (a full disk), the trace is cut back to its last whole
    chunk, no more rows are written, and the run goes on: ``summary.json`` then says so
    (``trace_error``, ``trace_rows``) and the CLI exits with status 1."""

    def __init__(self, path: Path, flush_every: int = 200, flush_every_s: float = 1.0) -> None:
        self._path = path
        self._file: IO[bytes] = path.open("wb", buffering=0)
        self._good_bytes = 0
        self._chunk = io.StringIO()
        self._csv = csv.writer(self._chunk)
        self._csv.writerow(TRACE_COLUMNS)
        self._rows = 0
        #: rows in the file (whole chunks written)
        self.rows_written = -1  # the header is not a row
        self._pending_rows = 1
        self._flush_every = flush_every
        self._flush_every_s = flush_every_s
        self._flushed_time_s: float | None = None
        self._getters = tuple(TRACE_FIELDS.values())
        #: why the trace could not be written (None: it was)
        self.error: str | None = None
        self.flush()

    def on_step(self, record: StepRecord) -> None:
        if self.error is not None:
            return
        self._csv.writerow([_cell(get(record)) for get in self._getters])
        self._rows += 1
        self._pending_rows += 1
        if self._flushed_time_s is None:
            self._flushed_time_s = record.time_s
        if (
            self._rows >= self._flush_every
            or record.time_s - self._flushed_time_s >= self._flush_every_s - 1e-9
        ):
            self._flushed_time_s = record.time_s
            self.flush()

    def flush(self) -> None:
        chunk = self._chunk.getvalue().encode("utf-8")
        self._chunk.seek(0)
        self._chunk.truncate()
        self._rows = 0
        if not chunk or self.error is not None:
            return
        try:
            view = memoryview(chunk)
            while view:
                n = self._file.write(view)
                view = view[n or 0 :]
        except OSError as exc:
            self._fail(exc)
            return
        self._good_bytes += len(chunk)
        self.rows_written += self._pending_rows
        self._pending_rows = 0

    def _fail(self, exc: OSError) -> None:
        """Keep the whole chunks written so far; write nothing more."""
        self.error = f"{self._path.name}: {exc.strerror or exc}"
        with contextlib.suppress(OSError):
            os.ftruncate(self._file.fileno(), self._good_bytes)
        with contextlib.suppress(OSError):
            self._file.close()

    def on_end(self, summary: dict[str, Any]) -> None:
        if not self._file.closed:
            self.flush()
            with contextlib.suppress(OSError):
                self._file.close()
        if self.error is not None:
            summary["trace_error"] = self.error
            summary["trace_rows"] = max(self.rows_written, 0)


MARKING_SPACING_M = 5.0
"""Spacing [m] of the samples of a lane marking polyline."""


class EncounterRecorder(RunCallback):
    """Buffers what an animated top-down view needs and writes ``encounter.npz`` at the end.

    :meth:`result` returns the path of the file written (a str, picklable), or None.
    """

    def __init__(self, file_name: str = ENCOUNTER_FILE) -> None:
        self.file_name = file_name
        self._out_dir: Path | None = None
        self._written: Path | None = None
        self._time_s: list[float] = []
        self._ego_box: list[np.ndarray] = []
        self._sensor_xy: list[np.ndarray] = []
        self._path_xy: list[np.ndarray] = []
        self._veh_count: list[int] = []
        self._veh_ids: list[tuple[str, ...]] = []
        self._veh_box: list[np.ndarray] = []
        self._veh_label: list[np.ndarray] = []
        self._static: dict[str, np.ndarray] = {}

    def on_start(self, run: Run) -> None:
        """Keep the output folder and sample the lane markings of the road frame."""
        self._out_dir = Path(run.out_dir)
        self._static = {"sensor_range_m": np.float64(run.scenario.sensor.range_m)}
        line, road = run.centerline, run.road
        if line is None or road is None:
            return
        marks_d = np.asarray(road.marking_y_m(include_edges=True), float)
        n = max(2, int(np.ceil(line.length_m / MARKING_SPACING_M)) + 1)
        s = np.linspace(0.0, line.length_m, n)
        x, y, _ = line.to_world(s[None, :], marks_d[:, None])
        self._static.update(
            marking_xy=np.stack([x, y], axis=-1),
            marking_d_m=marks_d,
            lane_center_d_m=np.asarray(road.lane_centers_y_m, float),
            centerline_xy=np.asarray(line.points_xy, float),
        )

    def on_step(self, record: StepRecord) -> None:
        """Buffer one step (references to arrays the loop does not reuse; no copies)."""
        self._time_s.append(record.time_s)
        self._ego_box.append(record.ego_box)
        self._sensor_xy.append(record.sensor_xy)
        self._path_xy.append(record.path_xy)
        around = record.around
        self._veh_count.append(len(around))
        if len(around):
            self._veh_ids.append(around.ids)
            self._veh_box.append(around.boxes())
            self._veh_label.append(record.perception.labels)

    def on_end(self, summary: dict[str, Any]) -> None:
        """Write ``encounter.npz`` into the run's folder (nothing if the ego never started)."""
        if self._out_dir is None or not self._time_s:
            return
        ids: dict[str, int] = {}
        veh_id = [ids.setdefault(v, len(ids)) for step in self._veh_ids for v in step]
        starts = np.zeros(len(self._veh_count) + 1, np.int64)
        np.cumsum(self._veh_count, out=starts[1:])
        paths = self._path_xy
        m = max(p.shape[0] for p in paths)
        path_xy = np.full((len(paths), m, 2), np.nan)
        for k, p in enumerate(paths):
            path_xy[k, : p.shape[0]] = p
        path = self._out_dir / self.file_name
        np.savez_compressed(
            path,
            time_s=np.asarray(self._time_s, float),
            ego_box=np.asarray(self._ego_box, float).reshape(-1, 5),
            sensor_xy=np.asarray(self._sensor_xy, float).reshape(-1, 2),
            path_xy=path_xy,
            veh_start=starts,
            veh_id=np.asarray(veh_id, np.int32),
            veh_box=np.concatenate(self._veh_box) if self._veh_box else np.zeros((0, 5)),
            veh_label=(
                np.concatenate(self._veh_label).astype(np.int8)
                if self._veh_label
                else np.zeros(0, np.int8)
            ),
            ids=np.asarray(list(ids), dtype=str),
            **self._static,
        )
        self._written = path

    def result(self) -> str | None:
        """Path of the file written, for :func:`~oapp_sumo.sim.runner.run_isolated`."""
        return None if self._written is None else str(self._written)


class PlannerFallbacks(RunCallback):
    """Counts the steps the in-lane fallback drove, for ``summary.json``:
    ``planner_fallback_steps`` and ``planner_fallback_first_s`` (None: never)."""

    def __init__(self) -> None:
        self.steps = 0
        self.first_s: float | None = None

    def on_step(self, record: StepRecord) -> None:
        if record.planner_fallback:
            self.steps += 1
            if self.first_s is None:
                self.first_s = record.time_s

    def on_end(self, summary: dict[str, Any]) -> None:
        summary["planner_fallback_steps"] = self.steps
        summary["planner_fallback_first_s"] = self.first_s
