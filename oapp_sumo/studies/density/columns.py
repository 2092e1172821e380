"""The result row: its columns (key, study metrics, run summary, timing) and their types."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

from oapp_sumo.studies.density.schema import planner_label
from oapp_sumo.studies.density.specs import RunSpec

KEY_COLUMNS = (
    "run_id",
    "study",
    "density_veh_per_km_lane",
    "planner",
    "seed_index",
    "traffic_seed",
    "sumo_seed",
    "lane_change_seed",
    "status",
    "error",
)
STUDY_COLUMNS = (
    "density_realised_veh_per_km_lane",
    "density_local_veh_per_km_lane",
    "vehicles_initial",
    "vehicles_inflow",
    "trucks",
    "ego_lane",
    "ego_depart_s",
    "measured_s",
    "distance_km",
    "mean_speed_mps",
    "hard_braking_events",
    "max_decel_mps2",
    "unplanned_lane_departures",
    "emergence_events",
    "emergence_per_veh_km",
    "emergences_rss_unsafe",
    "emergences_rss_unsafe_ahead",
    "min_time_to_react_s",
    "forced_lane_changes",
    "cut_ins",
    "cut_ins_unavailable",
)
SUMMARY_COLUMNS = (
    "collisions",
    "collisions_at_fault",
    "collision_blame",
    "max_lateral_deviation_m",
    "max_lateral_deviation_on_road_m",
    "left_road_at_s",
    "lane_jumps_before_leaving_road",
    "max_abs_yaw_deg",
    "max_abs_sideslip_deg",
    "max_abs_steer_deg",
    "steer_saturated_s",
    "min_speed_mps",
    "distance_m",
    "min_ttc_s",
    "local_minimum",
    "local_minimum_first_s",
    "rss_violation_s",
    "planner_fallback_steps",
    "planner_fallback_first_s",
    "delayed_departures",
    "delayed_departure_max_s",
    "delayed_departure_first",
    "rss_violation_ahead_s",
    "steps",
    "sim_time_s",
    "end_reason",
    "sumo_version",
    "emergence_times_s",
    "emergence_vehicles",
    "collision_events",
    "events_fired",
    "wall_time_s",
)
TIMING_COLUMNS = ("run_wall_time_s",)
COLUMNS = KEY_COLUMNS + STUDY_COLUMNS + SUMMARY_COLUMNS + TIMING_COLUMNS
WALL_TIME_COLUMNS = ("wall_time_s", "run_wall_time_s")
EVENT_COLUMNS = (
    "run_id",
    "vehicle",
    "time_s",
    "hidden_s",
    "gap_m",
    "lateral_gap_m",
    "center_distance_m",
    "lon_offset_m",
    "lat_offset_m",
    "rel_lon_mps",
    "rel_lat_mps",
    "rss_lon_unsafe",
    "rss_lat_unsafe",
    "rss_violation",
    "time_to_react_s",
    "response_s",
    "peak_lat_accel_mps2",
    "peak_decel_mps2",
    "max_lat_dev_m",
)
"""Columns of ``events.csv``: one row per emergence (:mod:`oapp_sumo.sim.emergence`)."""
EVENTS_KEY = "emergence_event_rows"
"""Key of a row that carries its run's events to the store (not a column of results.csv)."""
"""Columns that differ between otherwise identical runs."""
SUMMARY_KEYS_IN_KEY = ("planner", "scenario", "seed")
JSON_COLUMNS = (
    "lane_jumps_before_leaving_road",
    "emergence_times_s",
    "emergence_vehicles",
    "collision_blame",
    "collision_events",
    "events_fired",
)
INT_COLUMNS = frozenset(
    {
        "seed_index",
        "planner_fallback_steps",
        "delayed_departures",
        "traffic_seed",
        "sumo_seed",
        "lane_change_seed",
        "vehicles_initial",
        "vehicles_inflow",
        "trucks",
        "ego_lane",
        "hard_braking_events",
        "unplanned_lane_departures",
        "emergence_events",
        "emergences_rss_unsafe",
        "emergences_rss_unsafe_ahead",
        "forced_lane_changes",
        "cut_ins",
        "cut_ins_unavailable",
        "collisions",
        "collisions_at_fault",
        "steps",
    }
)
BOOL_COLUMNS = frozenset({"local_minimum"})
STR_COLUMNS = frozenset(
    {
        "run_id",
        "study",
        "planner",
        "status",
        "error",
        "end_reason",
        "sumo_version",
        "delayed_departure_first",
        *JSON_COLUMNS,
    }
)


def key_row(spec: RunSpec) -> dict[str, Any]:
    return {
        "run_id": spec.run_id,
        "study": spec.study.name,
        "density_veh_per_km_lane": spec.density_veh_per_km_lane,
        "planner": planner_label(spec.planner),
        "seed_index": spec.seed_index,
        "traffic_seed": spec.seed_of("traffic"),
        "sumo_seed": spec.seed_of("sumo"),
        "lane_change_seed": spec.seed_of("lane-changes"),
        "status": "ok",
        "error": None,
    }


def error_row(spec: RunSpec, message: str) -> dict[str, Any]:
    """The row of a run that failed: its key, status ``error`` and a one-line message."""
    row = key_row(spec)
    line = " ".join(str(message).split())
    row.update(status="error", error=line[:500] or "unknown error")
    return row


def csv_cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ""
    return str(value)


def parse_cell(column: str, text: str) -> Any:
    """A CSV cell back to its value (None for an empty cell)."""
    if text == "":
        return None
    if column in STR_COLUMNS:
        return text
    if column in BOOL_COLUMNS:
        return text == "true"
    if column in INT_COLUMNS:
        return int(text)
    try:
        return float(text)
    except ValueError:
        return text


def ordered_columns(rows: Iterable[Mapping[str, Any]]) -> list[str]:
    """The documented columns, then any other key (sorted) that the rows carry."""
    extra = sorted({k for r in rows for k in r} - set(COLUMNS))
    return [*COLUMNS, *extra]
