"""The planner's call, guarded: a planner's failure is reported as the planner's, and a
non-finite plan is replaced by braking in lane (documented in ``docs/errors.md``).

:func:`guarded_plan` calls ``planner.plan`` and checks what comes back:

1. the planner raised (any ``Exception``), or returned something that is not a
   :class:`~oapp_sumo.planning.planner.PlannerOutput` with a numeric speed reference and
   numeric path arrays of one length (a string, ``None``, ...): :class:`PlannerError`, one
   line naming the planner, the time and what went wrong; the run ends with
   ``end_reason: planner_error`` and its summary, the CLI exits with status 1;
2. the speed reference or a waypoint is NaN or infinite (or the speed negative): this step
   the ego brakes in its lane instead (:func:`brake_in_lane`), and the step is flagged in
   ``trace.csv`` (column ``planner_fallback`` = 1) and counted in ``summary.json``
   (``planner_fallback_steps``, ``planner_fallback_first_s``); the CLI then exits with 1.

Signals (:class:`~oapp_sumo.sim.interrupt.RunInterrupted`), ``KeyboardInterrupt`` and
``SystemExit`` are BaseExceptions and pass through untouched.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from oapp_sumo.planning.planner import (
    LocalPath,
    Planner,
    PlannerDiagnostics,
    PlannerInput,
    PlannerOutput,
)
from oapp_sumo.sim.faults import PlannerError

__all__ = [
    "FALLBACK_DECEL_MPS2",
    "PlannerError",
    "brake_in_lane",
    "guarded_plan",
]

#: [m/s^2] deceleration of the in-lane fallback (a firm stop, below the controller's limit)
FALLBACK_DECEL_MPS2 = 4.0
#: [s] horizon and waypoint spacing of the fallback path
FALLBACK_HORIZON_S = 2.0
FALLBACK_PATH_DT_S = 0.1
#: [s] the fallback's speed reference lies this far ahead on the braking profile,
#: ``v - a * lead``: with the default speed gain (``controller.speed_kp_1ps`` = 2 /s) the
#: tracking controller then brakes at about ``a``
FALLBACK_LEAD_S = 0.5
#: [m/s] the fallback path keeps the waypoint spacing of at least this speed
FALLBACK_MIN_PATH_SPEED_MPS = 1.0


def _planner_name(planner: Planner) -> str:
    """``'pf-oapp' (oapp_sumo.planning.planner:PFPlanner)``: its name and its class."""
    cls = type(planner)
    name = getattr(planner, "name", None) or cls.__name__
    return f"{str(name)!r} ({cls.__module__}:{cls.__qualname__})"


def _is_number(value: object) -> bool:
    """A real number (a numpy scalar or 0-d array of one too), not a bool."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        return value.dtype.kind in "iuf"
    return isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)


def _path_arrays(path: object) -> list[np.ndarray] | str:
    """The path's four arrays as floats, or what is wrong with them."""
    if not isinstance(path, LocalPath):
        return f"its path is {type(path).__name__}, expected a LocalPath"
    arrays = []
    for name in ("t_s", "x_m", "y_m", "yaw_rad"):
        try:
            arr = np.asarray(getattr(path, name), dtype=float)
        except (TypeError, ValueError):
            return f"path.{name} is not numbers"
        if arr.ndim != 1 or len(arr) < 2:
            return f"path.{name} has shape {arr.shape}, expected (M,) with M >= 2"
        arrays.append(arr)
    if len({len(a) for a in arrays}) != 1:
        return "the path's arrays differ in length"
    return arrays


def _finite(output: PlannerOutput, arrays: list[np.ndarray]) -> bool:
    v = float(output.speed_ref_mps)
    return math.isfinite(v) and v >= 0.0 and all(bool(np.isfinite(a).all()) for a in arrays)


def brake_in_lane(
    inp: PlannerInput, dt_s: float, decel_mps2: float = FALLBACK_DECEL_MPS2
) -> PlannerOutput:
    """The fallback plan: brake at about ``decel_mps2`` [m/s^2] (speed reference
    ``v - a * max(dt, FALLBACK_LEAD_S)``, never below 0) along a path parallel to the road
    from the ego's position, easing to the centre of the ego's lane over the horizon (road
    frame, Y left)."""
    ego, road = inp.ego, inp.road
    centres = road.lane_centers_y_m
    centre = float(centres[road.lane_index(ego.y_m)]) if len(centres) else ego.y_m
    t = np.arange(0.0, FALLBACK_HORIZON_S + 1e-9, FALLBACK_PATH_DT_S)
    v_path = max(ego.speed_mps, FALLBACK_MIN_PATH_SPEED_MPS)
    x = ego.x_m + v_path * t
    share = t / t[-1]
    y = ego.y_m + (centre - ego.y_m) * (3 * share**2 - 2 * share**3)  # smooth, flat ends
    yaw = np.arctan2(np.gradient(y), np.gradient(x))
    diag = PlannerDiagnostics(
        fx=0.0,
        fy=0.0,
        alpha1=1.0,
        alpha2=1.0,
        local_minimum=False,
        accel_des_mps2=-decel_mps2,
        extra={"fallback": True},
    )
    speed = max(ego.speed_mps - decel_mps2 * max(dt_s, FALLBACK_LEAD_S), 0.0)
    return PlannerOutput(LocalPath(t, x, y, yaw), speed, diag)


def guarded_plan(planner: Planner, inp: PlannerInput, dt_s: float) -> tuple[PlannerOutput, bool]:
    """``planner.plan(inp)`` checked; returns (the plan to follow, True if it is the
    in-lane fallback because the planner's was not finite). Raises :class:`PlannerError`."""
    name = _planner_name(planner)
    when = f"at t = {inp.time_s:.2f} s"
    try:
        output = planner.plan(inp)
    except Exception as exc:
        raise PlannerError(
            f"planner {name} raised {type(exc).__name__}: {exc} {when}".replace("\n", " ")
        ) from exc
    if not isinstance(output, PlannerOutput):
        raise PlannerError(
            f"planner {name} returned {type(output).__name__} {_short(output)} {when}; "
            "expected a PlannerOutput"
        )
    if not _is_number(output.speed_ref_mps):
        raise PlannerError(
            f"planner {name} returned speed_ref_mps {_short(output.speed_ref_mps)} {when}; "
            "expected a number [m/s]"
        )
    arrays = _path_arrays(output.path)
    if isinstance(arrays, str):
        raise PlannerError(f"planner {name} returned a plan {when} whose {arrays}")
    if not isinstance(output.diagnostics, PlannerDiagnostics):
        raise PlannerError(
            f"planner {name} returned diagnostics of type "
            f"{type(output.diagnostics).__name__} {when}; expected PlannerDiagnostics"
        )
    if _finite(output, arrays):
        return output, False
    return brake_in_lane(inp, dt_s), True


def _short(value: object) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."
