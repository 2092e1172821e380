"""Perception layer: labels every obstacle each step and keeps its history between steps.

The caller passes, per step, the ground-truth vehicles around the ego (the ego excluded),
their boxes ``[x_m, y_m, length_m, width_m, heading_rad]`` in the world frame, the sensor
point and heading, per vehicle whether it is currently RSS-safe with respect to the ego, and
optionally whether it is closing on the ego (moving towards it laterally, or the longitudinal
gap shrinking; the caller decides from the relative state).
Every vehicle blocks the line of sight, whatever its label (see :mod:`oapp_sumo.core.occlusion`).

Labelling rules (applied at every :meth:`Perception.update`, in this order)
--------------------------------------------------------------------------
1. ``OUT_OF_RANGE``: no point of the vehicle's box is within the sensor range and field of
   view (:func:`~oapp_sumo.core.occlusion.in_sensor_range`). This overrides occlusion. Leaving
   the range ends any occluded period and clears ``EMERGED``.
2. ``OCCLUDED``: the vehicle is in range and :func:`~oapp_sumo.core.occlusion.occluded` says its
   box is entirely hidden by the other vehicles. Its occluded period starts at the first
   update at which it is observed ``OCCLUDED`` (also when that is the vehicle's first update).
   A vehicle that was ``EMERGED`` when its occluded period started is remembered as such for
   the whole period (rule 4).
3. ``EMERGED`` ("emerged from the blind area"): the vehicle is in range, not occluded, it was
   ``OCCLUDED`` at the previous update, and its occluded period lasted at least
   ``min_occluded_s``; the duration is the time of this update minus the start of the
   period. This is an emergence: the vehicle's id is in ``emerged_now`` of this frame and
   ``(time_s, id)`` is appended to :attr:`Perception.events`. The label is ``EMERGED`` in the
   frame of the emergence in every case.
   A vehicle that becomes visible by entering the sensor range or field of view, or that is
   first seen unoccluded, is ``VISIBLE``, not ``EMERGED``; so is one whose occluded period
   was shorter than ``min_occluded_s`` (unless rule 4 applies).
4. ``EMERGED`` again after a flicker: a vehicle that was ``EMERGED``, was hidden for a period
   shorter than ``min_occluded_s`` and shows again (in range, unoccluded) is ``EMERGED``
   again; this is no new emergence (no event). A flicker at an occluder's silhouette does not
   drop the label. The hidden updates broke its quiet run (rule 5): a new run may start at
   this update. A longer occlusion ends in a new emergence (rule 3).
5. An ``EMERGED`` vehicle that stays in range and unoccluded keeps ``EMERGED`` until it has
   been *quiet* continuously for ``emerged_clear_after_s``, then becomes ``VISIBLE``. Quiet
   means RSS-safe (``rss_safe`` True) and not closing on the ego (``closing`` False): a car
   that emerges at a safe distance but keeps coming closer keeps the label until it is safe
   and no longer closes.
   "Continuously" is judged on the updates: a quiet run starts at the first update (the
   emergence update included) at which the vehicle is quiet and is broken by any update at
   which it is not; the label is cleared at the first later update of the run at which
   ``time_s - run start >= emerged_clear_after_s``. ``rss_safe=None`` counts as False for
   every vehicle (conservative: the label then lasts until the vehicle leaves the range or
   the simulation, or is occluded for ``min_occluded_s`` or longer); ``closing=None`` counts
   as False (no vehicle closing: RSS safety alone clears the label).
6. Otherwise ``VISIBLE``.

Vehicles missing from an update (they left the simulation) lose their history; if the same
id comes back it is treated as new. The event log is kept. Time comparisons allow
:data:`TIME_TOL_S` of floating-point slack, so sampled durations such as ``0.3 - 0.2`` reach
0.1 s. The planner may only use ``VISIBLE`` and ``EMERGED`` vehicles
(:attr:`PerceptionFrame.perceived_mask`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import IntEnum
from typing import NamedTuple

import numpy as np

from oapp_sumo.core import kernels
from oapp_sumo.core.checks import check_fields, finite, nonnegative
from oapp_sumo.core.occlusion import (
    DEFAULT_ANGLE_TOL_RAD,
    SensorParams,
    sensor_view,
)

__all__ = [
    "TIME_TOL_S",
    "EmergenceEvent",
    "Label",
    "Perception",
    "PerceptionFrame",
    "PerceptionParams",
]

TIME_TOL_S = 1e-9
"""Slack [s] on the duration thresholds, for sums of float time steps."""


class Label(IntEnum):
    """Perception label of one obstacle."""

    VISIBLE = 0
    OCCLUDED = 1
    EMERGED = 2
    OUT_OF_RANGE = 3


_NEW = np.int8(-1)  # "previous label" of a vehicle seen for the first time
_VIS = np.int8(Label.VISIBLE)
_OCC = np.int8(Label.OCCLUDED)
_EMG = np.int8(Label.EMERGED)
_OUT = np.int8(Label.OUT_OF_RANGE)
#: the labels as the compiled kernel takes them
_CODES = (int(_VIS), int(_OCC), int(_EMG), int(_OUT), int(_NEW))


@dataclass(frozen=True)
class PerceptionParams:
    """Timing of the labels.

    Attributes:
        emerged_clear_after_s: [s] >= 0; an ``EMERGED`` vehicle becomes ``VISIBLE`` once it
            has been RSS-safe w.r.t. the ego and not closing on it continuously for this long.
        min_occluded_s: [s] >= 0; a vehicle must have been ``OCCLUDED`` (in range) at least
            this long for its reappearance to count as an emergence.
        occlusion_angle_tol_rad: [rad] >= 0; angular tolerance of the occlusion test
            (:func:`~oapp_sumo.core.occlusion.compute_occlusion`).
        hidden_until_detected: False (default): rule 1 as stated. True (an assumption, used
            by ``reproduce``'s "paper timing" variant only): out of range, a vehicle is
            ``OCCLUDED`` instead of ``OUT_OF_RANGE`` while the occlusion geometry hides it
            or its occluded period goes on (it has not been detected since it was hidden);
            it emerges (rule 3) when it is first in range and unoccluded. A vehicle never
            hidden that enters the range is ``VISIBLE`` as before.
    """

    emerged_clear_after_s: float = 1.0
    min_occluded_s: float = 0.1
    occlusion_angle_tol_rad: float = DEFAULT_ANGLE_TOL_RAD
    hidden_until_detected: bool = False

    def __post_init__(self) -> None:
        names = ("emerged_clear_after_s", "min_occluded_s", "occlusion_angle_tol_rad")
        check_fields(self, nonnegative, names)


class EmergenceEvent(NamedTuple):
    """One emergence from the blind area: a ``(time_s, vehicle_id)`` pair."""

    time_s: float
    vehicle_id: str


def _frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class PerceptionFrame:
    """What the ego perceives at one update; arrays are read-only and aligned with ``ids``.

    Attributes:
        time_s: [s] time of the update.
        ids: vehicle ids, in the order they were passed.
        labels: ``(N,)`` ``np.int8`` values of :class:`Label`.
        visible_fraction: ``(N,)`` share [0, 1] of each box's angular extent that the sensor
            sees unhidden; 0 for ``OUT_OF_RANGE`` and ``OCCLUDED`` vehicles.
        emerged_now: ids that emerged from the blind area at this update.
    """

    time_s: float
    ids: tuple[str, ...]
    labels: np.ndarray
    visible_fraction: np.ndarray
    emerged_now: tuple[str, ...] = field(default=())

    @property
    def perceived_mask(self) -> np.ndarray:
        """``(N,)`` bool: ``VISIBLE`` or ``EMERGED``, the only vehicles the planner may use."""
        return (self.labels == Label.VISIBLE) | (self.labels == Label.EMERGED)

    @property
    def occluded_mask(self) -> np.ndarray:
        """``(N,)`` bool: label ``OCCLUDED``."""
        return self.labels == Label.OCCLUDED

    @property
    def emerged_mask(self) -> np.ndarray:
        """``(N,)`` bool: label ``EMERGED``."""
        return self.labels == Label.EMERGED

    @property
    def occluded_count(self) -> int:
        """Number of ``OCCLUDED`` vehicles."""
        return int(np.count_nonzero(self.labels == Label.OCCLUDED))

    @property
    def emerged_count(self) -> int:
        """Number of ``EMERGED`` vehicles (not only those that emerged at this update)."""
        return int(np.count_nonzero(self.labels == Label.EMERGED))

    def label_of(self, vehicle_id: str) -> Label:
        """Label of one vehicle; ``KeyError`` if it is not in this frame."""
        try:
            k = self.ids.index(vehicle_id)
        except ValueError:
            raise KeyError(vehicle_id) from None
        return Label(int(self.labels[k]))


class Perception:
    """Stateful labeller: call :meth:`update` once per simulation step, in time order.

    See the module docstring for the rules.
    """

    def __init__(
        self,
        sensor_params: SensorParams | None = None,
        params: PerceptionParams | None = None,
    ) -> None:
        sensor_params = SensorParams() if sensor_params is None else sensor_params
        params = PerceptionParams() if params is None else params
        if not isinstance(sensor_params, SensorParams):
            raise ValueError("sensor_params must be a SensorParams")
        if not isinstance(params, PerceptionParams):
            raise ValueError("params must be a PerceptionParams")
        self._sensor = sensor_params
        self._params = params
        self._events: list[EmergenceEvent] = []
        self.reset()

    @property
    def sensor_params(self) -> SensorParams:
        return self._sensor

    @property
    def params(self) -> PerceptionParams:
        return self._params

    @property
    def events(self) -> list[EmergenceEvent]:
        """Log of all emergences so far, oldest first (a copy)."""
        return list(self._events)

    @property
    def tracked_ids(self) -> frozenset[str]:
        """Ids whose history is kept (those of the last update)."""
        return frozenset(self._row)

    def reset(self) -> None:
        """Forget all history and the event log."""
        self._time: float | None = None
        self._ids: tuple[str, ...] = ()  # ids of the last update, in its order
        self._row: dict[str, int] = {}  # id -> row of the state arrays
        self._rows = np.zeros(0, np.intp)  # arange(len(self._ids))
        # Per tracked vehicle (row of self._row) plus a last sentinel entry for new ones:
        self._label = np.array([_NEW])  # label at the last update
        self._occ_since = np.array([np.nan])  # start of the occluded period [s], or NaN
        self._safe_since = np.array([np.nan])  # start of the quiet run while EMERGED (rule 5)
        self._held = np.array([False])  # OCCLUDED, and EMERGED before this occluded period
        self._events.clear()

    def _advance_reference(
        self,
        t: float,
        rows: np.ndarray,
        in_range: np.ndarray,
        occluded: np.ndarray,
        visible_fraction: np.ndarray,
        safe: np.ndarray,
    ) -> tuple[np.ndarray, ...]:
        """Rules 1-6 for the ``n`` vehicles at rows ``rows`` of the previous state: (label,
        occ_since, safe_since, held) of ``n + 1`` entries (the last the sentinel), the visible
        fractions and the ``emerge`` mask; ``_kernels.perception_labels`` bit for bit."""
        p = self._params
        n = rows.shape[0]
        prev_label = self._label[rows]
        prev_occ = self._occ_since[rows]
        prev_safe = self._safe_since[rows]
        prev_held = self._held[rows]

        was_occ = prev_label == _OCC
        hidden = in_range & occluded  # rule 2
        if p.hidden_until_detected:  # out of range, still hidden until first detected
            hidden = hidden | (~in_range & (occluded | was_occ))
        shown = in_range & ~occluded
        was_em = prev_label == _EMG
        long_enough = t - prev_occ >= p.min_occluded_s - TIME_TOL_S
        emerge = shown & was_occ & long_enough  # rule 3
        resume = shown & was_occ & ~long_enough & prev_held  # rule 4
        held = np.zeros(n + 1, bool)
        held[:n] = hidden & (was_em | (was_occ & prev_held))
        still_em = shown & was_em  # rule 5
        run = np.where(np.isnan(prev_safe), t, prev_safe)
        safe_since = np.full(n + 1, np.nan)
        starts = emerge | resume
        safe_since[:n] = np.where((still_em | starts) & safe, np.where(still_em, run, t), np.nan)
        cleared = still_em & safe & (t - safe_since[:n] >= p.emerged_clear_after_s - TIME_TOL_S)
        safe_since[:n][cleared] = np.nan
        occ_since = np.full(n + 1, np.nan)
        occ_since[:n] = np.where(hidden, np.where(was_occ, prev_occ, t), np.nan)

        label = np.full(n + 1, _VIS, dtype=np.int8)  # rule 6
        label[:n][hidden] = _OCC
        label[:n][starts | (still_em & ~cleared)] = _EMG
        label[:n][~in_range & ~hidden] = _OUT  # rule 1 (hidden is in range unless the option)
        label[n] = _NEW

        vis = np.where(shown, visible_fraction, 0.0)
        return label, occ_since, safe_since, held, vis, emerge

    def update(
        self,
        time_s: float,
        sensor_xy: np.ndarray,
        sensor_heading_rad: float,
        ids: Sequence[str],
        boxes: np.ndarray,
        rss_safe: np.ndarray | None = None,
        closing: np.ndarray | None = None,
    ) -> PerceptionFrame:
        """Label the vehicles around the ego at ``time_s`` and advance the history.

        Args:
            time_s: [s] simulation time; must not decrease between updates.
            sensor_xy: [m] sensor point in the world frame (the caller applies any mounting
                offset).
            sensor_heading_rad: [rad] sensor heading, counter-clockwise from +x.
            ids: unique ids of the ``N`` vehicles around the ego (ego excluded).
            boxes: ``(N, 5)`` their ground-truth boxes.
            rss_safe: ``(N,)`` bool, vehicle currently RSS-safe w.r.t. the ego, or None
                (all False).
            closing: ``(N,)`` bool, vehicle currently closing on the ego, or None (all
                False).

        Returns:
            The :class:`PerceptionFrame` of this update.
        """
        t = finite("time_s", time_s)
        if self._time is not None and t < self._time:
            raise ValueError(f"time_s must not decrease: {t} after {self._time}")
        ids = tuple(ids)
        n = len(ids)
        boxes = np.asarray(boxes, dtype=float)
        if n == 0 and boxes.size == 0:
            boxes = np.zeros((0, 5))
        if boxes.ndim != 2 or boxes.shape[0] != n:
            raise ValueError(f"boxes must have shape ({n}, 5) for {n} ids, got {boxes.shape}")
        if len(set(ids)) != n:
            raise ValueError("ids must be unique")
        if rss_safe is None:
            safe = np.zeros(n, bool)
        else:
            safe = np.asarray(rss_safe)
            if safe.shape != (n,) or safe.dtype != bool:
                raise ValueError(f"rss_safe must be a bool array of shape ({n},) or None")
        if closing is not None:
            near = np.asarray(closing)
            if near.shape != (n,) or near.dtype != bool:
                raise ValueError(f"closing must be a bool array of shape ({n},) or None")
            safe = safe & ~near  # rule 5: quiet = RSS-safe and not closing on the ego

        p = self._params
        tol_rad = p.occlusion_angle_tol_rad
        in_range, geo = sensor_view(
            sensor_xy, sensor_heading_rad, boxes, self._sensor, angle_tol_rad=tol_rad
        )

        # Previous state per vehicle. The state arrays end with a sentinel entry (row -1)
        # for vehicles seen for the first time: label _NEW, no periods.
        if ids == self._ids:
            rows = self._rows
        else:
            get = self._row.get
            rows = np.array([get(v, -1) for v in ids], dtype=np.intp)
        fast = kernels.compiled
        if fast is None:
            label, occ_since, safe_since, held, vis, emerge = self._advance_reference(
                t, rows, in_range, geo.occluded, geo.visible_fraction, safe
            )
            any_emerged = bool(emerge.any())
        else:
            label = np.empty(n + 1, np.int8)
            occ_since, safe_since, vis = np.empty(n + 1), np.empty(n + 1), np.empty(n)
            held, emerge = np.empty(n + 1, bool), np.empty(n, bool)
            count = fast.perception_labels(
                label,
                occ_since,
                safe_since,
                held,
                vis,
                emerge,
                in_range,
                geo.occluded,
                geo.visible_fraction,
                rows,
                self._label,
                self._occ_since,
                self._safe_since,
                self._held,
                np.ascontiguousarray(safe),
                t,
                int(bool(p.hidden_until_detected)),
                p.min_occluded_s - TIME_TOL_S,
                p.emerged_clear_after_s - TIME_TOL_S,
                _CODES,
            )
            any_emerged = count > 0

        emerged_now = tuple(ids[k] for k in np.flatnonzero(emerge)) if any_emerged else ()
        self._events.extend(EmergenceEvent(t, v) for v in emerged_now)
        self._time = t
        if ids != self._ids:
            self._ids = ids
            self._row = {v: k for k, v in enumerate(ids)}
            self._rows = np.arange(n)
        self._label = label
        self._occ_since = occ_since
        self._safe_since = safe_since
        self._held = held

        return PerceptionFrame(
            time_s=t,
            ids=ids,
            labels=_frozen(label[:n].copy()),
            visible_fraction=_frozen(vis),
            emerged_now=emerged_now,
        )
