"""Emergence analysis: what each emergence from the blind area looked like and how the ego
answered it, for ``summary.json`` (``emergence_events``).

:class:`EmergenceAnalysis` observes the run's :class:`~oapp_sumo.sim.step.StepRecord`\\ s. At
every emergence (an id in ``record.perception.emerged_now``) it records, in the road frame
of the step (``s`` along, ``d`` left; the ego at its CoG, as in the RSS check):

``vehicle``, ``time_s``
    who emerged, when [s].
``hidden_s``
    how long it had been ``OCCLUDED`` without a break before [s] (as perception measures it).
``gap_m``, ``lateral_gap_m``, ``center_distance_m``
    the RSS bumper gap along the road, the side gap across it, and the distance of the
    centres [m].
``lon_offset_m``, ``lat_offset_m``
    where its centre is relative to the ego's, along the road (positive: ahead) and across
    it (positive: left) [m]. With ``lon_offset_m >= 0`` the ego is the rear car (as the
    RSS check takes it, :func:`oapp_sumo.core.rss.rss_state`), which RSS asks to keep the
    longitudinal distance: only then can the ego's speed make the emergence RSS-safe
    (:func:`ahead_of_ego`).
``rel_lon_mps``, ``rel_lat_mps``
    its velocity relative to the ego's, along and across the road [m/s] (left positive).
``rss_lon_unsafe``, ``rss_lat_unsafe``, ``rss_violation``
    its ground-truth RSS state w.r.t. the ego.
``time_to_react_s``
    the time left until both gaps would be closed at the current relative speeds: the larger
    of each open gap over its closing speed (a closed gap needs 0 s); None if an open gap
    closes more slowly than :data:`CLOSING_FLOOR_MPS` (0.1 m/s): below that the quotient
    says nothing about urgency (20 m at 1 mm/s would read 20 000 s), and the JSON/CSV field
    stays null rather than huge or infinite.
``response_s``, ``peak_lat_accel_mps2``, ``peak_decel_mps2``, ``max_lat_dev_m``
    the ego's answer over the next :data:`RESPONSE_WINDOW_S` (``response_s`` is the part of
    it the run covered): the peak |lateral acceleration| ``dv_y/dt + v_x r`` and the peak
    deceleration ``-(dv_x/dt - v_y r)`` of the ego's CoG from its states (differences of
    consecutive steps; 0 if it never decelerates), and the largest |d - d at emergence| [m].
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from oapp_sumo.core.perception import Label
from oapp_sumo.sim.callbacks import RunCallback
from oapp_sumo.sim.step import CLOSING_LON_MPS, StepRecord, closing_speeds

#: [s] how long after an emergence the ego's response is measured
RESPONSE_WINDOW_S = 5.0
#: [m/s] an open gap closing more slowly than this is "not closing" for ``time_to_react_s``:
#: the closing test of perception's rule 5 (``step.CLOSING_LON_MPS``, 0.1 m/s)
CLOSING_FLOOR_MPS = CLOSING_LON_MPS


def ahead_of_ego(event: Mapping[str, Any]) -> bool:
    """Whether the emerged vehicle's centre was at or ahead of the ego's along the road
    (``lon_offset_m >= 0``: the ego the rear car; False for an event without the field,
    from an older run)."""
    offset = event.get("lon_offset_m")
    return offset is not None and float(offset) >= 0.0


def time_to_react_s(
    gap_x_m: float, gap_y_m: float, lon_closing_mps: float, lat_closing_mps: float
) -> float | None:
    """The larger of each open gap [m] over its closing speed [m/s], in s; None if an open
    gap closes more slowly than :data:`CLOSING_FLOOR_MPS` (a closed gap counts 0 s)."""
    times = []
    for gap, v in ((gap_x_m, lon_closing_mps), (gap_y_m, lat_closing_mps)):
        if gap <= 0.0:
            times.append(0.0)
        elif v >= CLOSING_FLOOR_MPS:
            times.append(gap / v)
        else:
            return None
    return max(times)


class EmergenceAnalysis(RunCallback):
    """Collects one dict per emergence (module docstring); :meth:`values` gives them all."""

    def __init__(self, window_s: float = RESPONSE_WINDOW_S) -> None:
        self.window_s = window_s
        self.events: list[dict[str, Any]] = []
        self._open: list[tuple[dict[str, Any], float]] = []  # (event, ego d at emergence)
        self._occ_since: dict[str, float] = {}
        self._prev: StepRecord | None = None

    def on_step(self, r: StepRecord) -> None:
        t = r.time_s
        acc = self._accelerations(r)
        for ev, d0 in self._open:
            if t - ev["time_s"] > self.window_s + 1e-9:
                continue
            ev["response_s"] = round(t - ev["time_s"], 9)
            ev["max_lat_dev_m"] = max(ev["max_lat_dev_m"], abs(r.d_m - d0))
            if acc is not None:
                ev["peak_lat_accel_mps2"] = max(ev["peak_lat_accel_mps2"], abs(acc[1]))
                ev["peak_decel_mps2"] = max(ev["peak_decel_mps2"], -acc[0])
        self._open = [(e, d) for e, d in self._open if t - e["time_s"] < self.window_s - 1e-9]
        ids = r.perception.ids
        for vid in r.perception.emerged_now:
            ev = self._event(r, ids.index(vid))
            self.events.append(ev)
            self._open.append((ev, r.d_m))
        since = self._occ_since
        hidden = np.flatnonzero(r.perception.labels == Label.OCCLUDED).tolist()
        self._occ_since = {ids[i]: since.get(ids[i], t) for i in hidden}
        self._prev = r

    def _accelerations(self, r: StepRecord) -> tuple[float, float] | None:
        """Longitudinal and lateral acceleration [m/s^2] of the ego's CoG (body frame) over
        the step that led from the previous record to this one."""
        p = self._prev
        if p is None or r.time_s <= p.time_s:
            return None
        h = r.time_s - p.time_s
        a, b = p.ego, r.ego
        r_mean = 0.5 * (a.yaw_rate_rps + b.yaw_rate_rps)
        vx, vy = 0.5 * (a.vx_mps + b.vx_mps), 0.5 * (a.vy_mps + b.vy_mps)
        ax = (b.vx_mps - a.vx_mps) / h - vy * r_mean
        ay = (b.vy_mps - a.vy_mps) / h + vx * r_mean
        return ax, ay

    def _event(self, r: StepRecord, k: int) -> dict[str, Any]:
        vid = r.perception.ids[k]
        g = r.around_rss
        ds = float(r.around_s_m[k] - r.s_m)
        dd = float(r.around_d_m[k] - r.d_m)
        rel_s, rel_d = (float(v) for v in r.around_rel_v_mps[k])
        lon, lat = closing_speeds(np.array([ds]), np.array([dd]), rel_s, rel_d)
        gap_x, gap_y = float(g.gap_x_m[k]), float(g.gap_y_m[k])
        since = self._occ_since.get(vid)
        return {
            "vehicle": vid,
            "time_s": round(r.time_s, 6),
            "hidden_s": None if since is None else round(r.time_s - since, 6),
            "gap_m": gap_x,
            "lateral_gap_m": gap_y,
            "center_distance_m": math.hypot(ds, dd),
            "lon_offset_m": ds,
            "lat_offset_m": dd,
            "rel_lon_mps": rel_s,
            "rel_lat_mps": rel_d,
            "rss_lon_unsafe": bool(g.lon_unsafe[k]),
            "rss_lat_unsafe": bool(g.lat_unsafe[k]),
            "rss_violation": bool(g.violation[k]),
            "time_to_react_s": time_to_react_s(gap_x, gap_y, float(lon[0]), float(lat[0])),
            "response_s": 0.0,
            "peak_lat_accel_mps2": 0.0,
            "peak_decel_mps2": 0.0,
            "max_lat_dev_m": 0.0,
        }

    def values(self) -> list[dict[str, Any]]:
        """The events so far, oldest first (copies)."""
        return [dict(e) for e in self.events]

    def result(self) -> list[dict[str, Any]]:
        return self.values()
