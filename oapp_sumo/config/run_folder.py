"""A run folder: what a run writes, and the one reader of it.

Every run (``oapp-sumo run``, ``reproduce``, a study) writes into its folder:

==================  =========================================================================
file                content
==================  =========================================================================
``summary.json``    the run's summary (metrics, end reason, events)
``trace.csv``       one row per controlled step, columns :data:`TRACE_COLUMNS`
``config.yaml``     the resolved scenario, seed, planner parameters and SUMO arguments
``encounter.npz``   optional: what a top-down view needs (:class:`Encounter`)
``ssm.xml``         SUMO's SSM device output for the ego
==================  =========================================================================

:func:`read_run_folder` reads one into a :class:`RunFolder`; :meth:`RunFolder.planner_params`
rebuilds the planner's parameter sections through the same strict loader as the YAML files.
The encounter arrays are in the world frame (SUMO's x/y [m], headings [rad] counter-clockwise
from +x, boxes ``[x_center_m, y_center_m, length_m, width_m, heading_rad]``).
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

SUMMARY_FILE = "summary.json"
TRACE_FILE = "trace.csv"
CONFIG_FILE = "config.yaml"
ENCOUNTER_FILE = "encounter.npz"

#: columns of ``trace.csv`` (world frame unless named; the road frame is ``s_m``/``d_m``)
TRACE_COLUMNS = (
    "time_s",
    "x_m",
    "y_m",
    "yaw_deg",
    "sideslip_deg",
    "yaw_rate_dps",
    "steer_deg",
    "speed_mps",
    "speed_ref_mps",
    "accel_mps2",
    "fx",
    "fy",
    "alpha1",
    "alpha2",
    "occluded_count",
    "emerged_count",
    "lane_index",
    "s_m",
    "d_m",
    "yaw_rel_deg",
    "force_attractive_x",
    "force_edge_y",
    "force_divider_y",
    "force_obstacles_x",
    "force_obstacles_y",
    "accel_des_mps2",
    "local_minimum",
    "rss_violation",
    "perceived_count",
    "cross_track_m",
    "planner_fallback",
)


@dataclass(frozen=True)
class Encounter:
    """The contents of ``encounter.npz`` (``T`` steps, ``K`` vehicle rows, ``M`` path points).

    ``time_s`` (T,) [s]; ``ego_box`` (T, 5); ``sensor_xy`` (T, 2) [m]; ``path_xy`` (T, M, 2)
    [m]; rows ``veh_start[t]:veh_start[t+1]`` of ``veh_id`` (index into ``ids``),
    ``veh_box`` (K, 5) and ``veh_label`` (K,) (a perception label value) belong to step t;
    ``marking_xy`` (L, S, 2) lane markings right to left and ``marking_d_m`` (L,) their road-
    frame offsets [m]; ``lane_center_d_m`` (N,) [m]; ``centerline_xy`` (P, 2) the road frame's
    reference line [m]; ``sensor_range_m`` [m].
    """

    time_s: np.ndarray
    ego_box: np.ndarray
    sensor_xy: np.ndarray
    path_xy: np.ndarray
    veh_start: np.ndarray
    veh_id: np.ndarray
    veh_box: np.ndarray
    veh_label: np.ndarray
    ids: tuple[str, ...]
    marking_xy: np.ndarray
    marking_d_m: np.ndarray
    lane_center_d_m: np.ndarray
    centerline_xy: np.ndarray
    sensor_range_m: float

    def __len__(self) -> int:
        return int(self.time_s.shape[0])

    def vehicles(self, step: int) -> tuple[tuple[str, ...], np.ndarray, np.ndarray]:
        """Ids, boxes ``(n, 5)`` and labels ``(n,)`` of the vehicles around the ego at a step."""
        a, b = int(self.veh_start[step]), int(self.veh_start[step + 1])
        return (
            tuple(self.ids[i] for i in self.veh_id[a:b]),
            self.veh_box[a:b],
            self.veh_label[a:b],
        )

    def step_at(self, time_s: float) -> int:
        """Index of the step nearest to ``time_s`` [s]."""
        return int(np.argmin(np.abs(self.time_s - time_s)))


def load_encounter(path: Path) -> Encounter:
    """Read an ``encounter.npz`` (written by :class:`oapp_sumo.sim.recording.EncounterRecorder`)."""
    with np.load(Path(path), allow_pickle=False) as z:
        empty = np.zeros((0, 0, 2))
        return Encounter(
            time_s=z["time_s"],
            ego_box=z["ego_box"],
            sensor_xy=z["sensor_xy"],
            path_xy=z["path_xy"],
            veh_start=z["veh_start"],
            veh_id=z["veh_id"],
            veh_box=z["veh_box"],
            veh_label=z["veh_label"],
            ids=tuple(str(v) for v in z["ids"]),
            marking_xy=z.get("marking_xy", empty),
            marking_d_m=z.get("marking_d_m", np.zeros(0)),
            lane_center_d_m=z.get("lane_center_d_m", np.zeros(0)),
            centerline_xy=z.get("centerline_xy", np.zeros((0, 2))),
            sensor_range_m=float(z["sensor_range_m"]),
        )


def read_trace(path: Path) -> dict[str, np.ndarray]:
    """``trace.csv`` as float columns (name -> (T,) array)."""
    with Path(path).open(newline="", encoding="utf-8") as f:
        rows = [row for row in csv.reader(f) if row]
    head, body = rows[0], rows[1:]
    data = np.array(body, dtype=float) if body else np.zeros((0, len(head)))
    return {name: data[:, i] for i, name in enumerate(head)}


@dataclass(frozen=True)
class RunFolder:
    """One run folder, read: summary, trace columns, configuration, encounter (or None)."""

    name: str
    folder: Path
    summary: dict[str, Any]
    trace: dict[str, np.ndarray]
    config: dict[str, Any] = field(default_factory=dict)
    encounter: Encounter | None = None

    @property
    def time_s(self) -> np.ndarray:
        """[s] the trace's step times."""
        return self.trace["time_s"]

    @property
    def emergence_s(self) -> float | None:
        """[s] first emergence from the blind area, None if there was none."""
        times = self.summary.get("emergence_times_s") or []
        return float(times[0]) if times else None

    @property
    def steer_limit_deg(self) -> float:
        """[deg] the controller's steering limit (10 if the configuration lacks it)."""
        steer = ((self.config.get("planner") or {}).get("controller") or {}).get("steer_max_rad")
        return math.degrees(float(steer)) if steer else 10.0

    def row_at(self, time_s: float) -> int:
        """Index of the trace row nearest to ``time_s`` [s]."""
        return int(np.argmin(np.abs(self.time_s - time_s)))

    def at(self, column: str, time_s: float) -> float:
        """Value of a trace column at the first row at or after ``time_s`` [s]."""
        t = self.time_s
        i = int(np.searchsorted(t, time_s - 1e-9))
        return float(self.trace[column][min(i, len(t) - 1)])

    def after(self, column: str, time_s: float | None) -> np.ndarray:
        """Trace column from ``time_s`` [s] on (all of it if None)."""
        if time_s is None:
            return self.trace[column]
        return self.trace[column][self.time_s >= time_s - 1e-9]

    def planner_sections(self) -> dict[str, Any] | None:
        """The resolved parameter sections of the run's planner, None if not recorded."""
        planner = self.config.get("planner")
        return planner if isinstance(planner, dict) else None


def is_run_folder(folder: Path) -> bool:
    """Whether ``folder`` holds a finished run's summary and trace."""
    return (Path(folder) / SUMMARY_FILE).is_file() and (Path(folder) / TRACE_FILE).is_file()


def read_run_folder(folder: Path, name: str | None = None) -> RunFolder:
    """Read a run folder; ``name`` defaults to the summary's planner (else the folder name)."""
    folder = Path(folder)
    summary = json.loads((folder / SUMMARY_FILE).read_text(encoding="utf-8"))
    cfg_path = folder / CONFIG_FILE
    config = yaml.safe_load(cfg_path.read_text(encoding="utf-8")) if cfg_path.is_file() else {}
    enc_path = folder / ENCOUNTER_FILE
    return RunFolder(
        name=name or str(summary.get("planner", folder.name)),
        folder=folder,
        summary=summary,
        trace=read_trace(folder / TRACE_FILE),
        config=config or {},
        encounter=load_encounter(enc_path) if enc_path.is_file() else None,
    )
