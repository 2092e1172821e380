"""PF-OAPP: reweighting of obstacles that emerged from the blind area, and the speed reference.

Paper Eqs. 7-10 in the corrected form of the shared equation notes.

Reweighting (Eqs. 7-8)
----------------------
For an obstacle labelled EMERGED (it came out of the ego's blind area), its repulsive force
components are scaled: ``Fx -> alpha1*Fx``, ``Fy -> alpha2*Fy``; every other obstacle is left
unchanged (:func:`reweight_forces`). The label is owned by the perception module: reweighting
applies only while that label is EMERGED, and the caller passes the label as the ``emerged`` mask.

With the gaps ``D_x`` (bumper-to-bumper) and ``D_y`` (side-to-side) and the RSS safe distances
``sigma_x``, ``sigma_y`` of :mod:`oapp_sumo.core.rss`, using the 2/pi normalisation of the
arctangent (the printed pi/2 turns repulsion into attraction once ``D_x/sigma_x > 1.74``):

* ``alpha1 = 1 - (2/pi)*atan(D_x/sigma_x - 1)``: continuous, strictly decreasing in ``D_x``,
  ``1.5`` at ``D_x = 0``, ``1`` at ``D_x = sigma_x``, tends to ``0`` (never reached).
* ``alpha2 = (2/pi)*atan(1 - D_y/sigma_y)`` for ``D_y < sigma_y`` (in ``(0, 0.5]``), else
  ``1 - (2/pi)*atan(D_y/sigma_y - 1)`` (in ``(0, 1]``).

Both ``sigma`` are floored at ``sigma_min_m`` (an RSS distance can be 0) and negative gaps
(overlap) are clipped to 0 (:func:`alpha_weights`).

Treatment of the alpha2 jump. Raw ``alpha2`` jumps from ~0 to 1 at ``D_y = sigma_y``, which would
put a lateral force step into the planner. The default treatment is :class:`Alpha2Filter`, a
per-obstacle rate limiter: the first step an obstacle id is seen its output is the raw value;
afterwards the output moves towards the raw value by at most ``max_rate_per_s * dt_s`` per step
(so it converges to the raw value once that stops changing). Ids absent from an update are
forgotten, so an obstacle that reappears starts again at its raw value. A stateless alternative,
:func:`alpha2_smooth`, blends the two branches with a ``tanh`` step of relative width
``blend_width`` around ``D_y = sigma_y`` (continuous, clipped to ``[0, 1]``).

Speed reference (Eqs. 9-10)
---------------------------
``a_des = clip((F_x - F_C)/M_v, -b_max, a_acc)``;
``V_max = min(V_limit, sqrt(mu*g/|kappa|))`` (``V_limit`` where ``|kappa| < curvature_eps_1pm``);
``V* = max(0, min(V_max, V + a_des*T))`` (:func:`speed_reference`, :func:`speed_command`).
``V*`` is never negative and never NaN: non-finite inputs raise ``ValueError`` instead.

Units: the virtual forces ``F`` are gradients of the (dimensionless) potentials, i.e. in
"potential units per metre" [U/m]; the virtual mass ``M_v`` converts them to acceleration and so
has units [U/m per m/s^2]. ``F_C`` is in the same units as ``F`` (``lambda*D_p`` for the
receding-goal attractive potential).
"""

from __future__ import annotations

import math
from collections.abc import Hashable, Sequence
from dataclasses import dataclass, fields
from typing import NamedTuple

import numpy as np

from oapp_sumo.core.checks import check_fields, finite, nonnegative, positive, shaped_like

__all__ = [
    "Alpha2Filter",
    "SpeedRefParams",
    "SpeedReference",
    "alpha2_smooth",
    "alpha_weights",
    "reweight_forces",
    "speed_command",
    "speed_reference",
]

_TWO_OVER_PI = 2.0 / math.pi


def _out(arr: np.ndarray, *inputs):
    """Float for all-scalar inputs, else an ndarray of the inputs' broadcast shape (a fresh
    result of that shape is returned as it is, not copied)."""
    return shaped_like((arr,), inputs)[0]


def _ratios(gap_m, sigma_m, sigma_min_m: float, gap_name: str, sigma_name: str) -> np.ndarray:
    positive("sigma_min_m", sigma_min_m)
    gap = np.maximum(finite(gap_name, gap_m, array=True), 0.0)
    sigma = np.maximum(finite(sigma_name, sigma_m, array=True), sigma_min_m)
    return gap / sigma


def _one_minus_atan(x: np.ndarray) -> np.ndarray:
    """``1 - (2/pi)*atan(x)`` written as ``(2/pi)*atan2(1, x)``: stays > 0 for large ``x``."""
    return _TWO_OVER_PI * np.arctan2(1.0, x)


def _alpha2_branches(r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return _TWO_OVER_PI * np.arctan(1.0 - r), _one_minus_atan(r - 1.0)


def alpha_weights(gap_x_m, gap_y_m, sigma_x_m, sigma_y_m, sigma_min_m: float = 0.1):
    """Raw reweighting factors ``(alpha1, alpha2)`` of paper Eqs. 7-8 (2/pi normalisation).

    Args:
        gap_x_m, gap_y_m: bumper-to-bumper and side-to-side gaps [m]; negative clipped to 0.
        sigma_x_m, sigma_y_m: RSS safe distances [m]; floored at ``sigma_min_m``.
        sigma_min_m: positive floor for the safe distances [m].

    Returns alpha1 in ``(0, 1.5]`` and alpha2 in ``[0, 1]`` (floats for scalar inputs).
    """
    rx = _ratios(gap_x_m, sigma_x_m, sigma_min_m, "gap_x_m", "sigma_x_m")
    ry = _ratios(gap_y_m, sigma_y_m, sigma_min_m, "gap_y_m", "sigma_y_m")
    alpha1 = _one_minus_atan(rx - 1.0)
    inner, outer = _alpha2_branches(ry)
    alpha2 = np.where(ry < 1.0, inner, outer)
    inputs = (gap_x_m, gap_y_m, sigma_x_m, sigma_y_m)
    return _out(alpha1, *inputs), _out(alpha2, *inputs)


def alpha2_smooth(gap_y_m, sigma_y_m, blend_width: float = 0.1, sigma_min_m: float = 0.1):
    """Stateless continuous alpha2: tanh blend of the two Eq. 8 branches around D_y = sigma_y.

    ``s = (1 + tanh((D_y/sigma_y - 1)/blend_width))/2``,
    ``alpha2 = clip((1 - s)*inner + s*outer, 0, 1)`` with ``inner``/``outer`` the two branches.
    ``blend_width`` (> 0, dimensionless) is the width of the blend in units of ``sigma_y``.
    """
    positive("blend_width", blend_width)
    r = _ratios(gap_y_m, sigma_y_m, sigma_min_m, "gap_y_m", "sigma_y_m")
    s = 0.5 * (1.0 + np.tanh((r - 1.0) / blend_width))
    inner, outer = _alpha2_branches(r)
    return _out(np.clip((1.0 - s) * inner + s * outer, 0.0, 1.0), gap_y_m, sigma_y_m)


class Alpha2Filter:
    """Per-obstacle rate limiter for alpha2 (the default treatment of its jump).

    ``update(ids, alpha2_raw, dt_s)`` returns, per obstacle, the raw value the first time an id
    is seen, and otherwise the previous output moved towards the raw value by at most
    ``max_rate_per_s * dt_s``. Pass every obstacle being reweighted at each step: ids missing
    from an update are forgotten.
    """

    def __init__(self, max_rate_per_s: float = 2.0) -> None:
        self.max_rate_per_s = positive("max_rate_per_s", max_rate_per_s)
        self._state: dict[Hashable, float] = {}

    def update(self, ids: Sequence[Hashable], alpha2_raw, dt_s: float) -> np.ndarray:
        """Rate-limited alpha2 for obstacles ``ids`` (same order) after a step of ``dt_s`` [s]."""
        raw = np.reshape(finite("alpha2_raw", alpha2_raw, array=True), -1)
        ids = list(ids)
        if raw.shape[0] != len(ids):
            raise ValueError(f"alpha2_raw has {raw.shape[0]} values for {len(ids)} ids")
        if len(set(ids)) != len(ids):
            raise ValueError("ids must be unique")
        nonnegative("dt_s", dt_s)
        step = self.max_rate_per_s * dt_s
        # Python floats: a handful of obstacles, the same IEEE operations as array code.
        state, out = self._state, []
        for i, r in zip(ids, raw.tolist(), strict=True):
            prev = state.get(i)
            if prev is None:  # seen for the first time
                out.append(r)
            else:
                delta = r - prev
                out.append(r if abs(delta) <= step else prev + math.copysign(step, delta))
        self._state = dict(zip(ids, out, strict=True))
        return np.array(out, dtype=float)

    def reset(self) -> None:
        """Forget all obstacles."""
        self._state.clear()


def reweight_forces(fx, fy, emerged, alpha1, alpha2):
    """Per-obstacle forces after Eqs. 7-8: ``(alpha1*Fx, alpha2*Fy)`` where ``emerged``.

    Args:
        fx, fy: per-obstacle force components (negative gradients of each obstacle potential).
        emerged: boolean mask, True while the obstacle's perception label is EMERGED.
        alpha1, alpha2: per-obstacle factors (e.g. from :func:`alpha_weights`, alpha2 treated).

    Returns arrays ``(fx_new, fy_new)`` of the broadcast shape; non-emerged entries unchanged.
    """
    fx = np.asarray(fx, dtype=float)
    fy = np.asarray(fy, dtype=float)
    mask = np.asarray(emerged, dtype=bool)
    a1 = np.asarray(alpha1, dtype=float)
    a2 = np.asarray(alpha2, dtype=float)
    return np.where(mask, a1 * fx, fx), np.where(mask, a2 * fy, fy)


@dataclass(frozen=True)
class SpeedRefParams:
    """Parameters of the speed reference (Eqs. 9-10).

    Attributes:
        virtual_mass: M_v [force units per m/s^2], > 0.
        criterion_force: F_C, the net longitudinal force at constant speed without obstacles
            [force units], >= 0.
        brake_max_mps2: largest commanded deceleration b_max [m/s^2], > 0.
        accel_max_mps2: largest commanded acceleration a_acc [m/s^2], > 0.
        friction_mu: tyre-road friction coefficient mu [-], > 0.
        g_mps2: gravitational acceleration [m/s^2], > 0.
        speed_limit_mps: road speed limit V_limit [m/s], > 0.
        curvature_eps_1pm: |kappa| below this counts as straight [1/m], > 0.
        sample_time_s: planner step T [s], > 0.
    """

    virtual_mass: float
    criterion_force: float
    brake_max_mps2: float = 8.0
    accel_max_mps2: float = 3.5
    friction_mu: float = 0.8
    g_mps2: float = 9.81
    speed_limit_mps: float = 33.33
    curvature_eps_1pm: float = 1e-4
    sample_time_s: float = 0.1

    def __post_init__(self) -> None:
        names = [f.name for f in fields(self)]
        check_fields(self, positive, [n for n in names if n != "criterion_force"])
        check_fields(self, nonnegative, ("criterion_force",))


class SpeedReference(NamedTuple):
    """Result of :func:`speed_command` (floats for scalar inputs, arrays otherwise)."""

    v_ref_mps: np.ndarray | float
    a_des_mps2: np.ndarray | float
    v_max_mps: np.ndarray | float


def speed_command(fx, speed_mps, curvature_1pm, params: SpeedRefParams) -> SpeedReference:
    """Speed reference V*, desired acceleration a_des and speed cap V_max (Eqs. 9-10).

    Args:
        fx: net longitudinal virtual force F_x (after reweighting) [force units].
        speed_mps: current ego speed V [m/s], >= 0.
        curvature_1pm: path curvature kappa [1/m] (sign ignored).
        params: :class:`SpeedRefParams`.
    """
    f = finite("fx", fx, array=True)
    v = nonnegative("speed_mps", speed_mps, array=True)
    c = finite("curvature_1pm", curvature_1pm, array=True)
    p = params
    if type(f) is float and type(v) is float and type(c) is float:
        return _speed_command_scalar(f, v, abs(c), p)
    k = np.abs(c)
    a_des = np.clip((f - p.criterion_force) / p.virtual_mass, -p.brake_max_mps2, p.accel_max_mps2)
    curved = k >= p.curvature_eps_1pm
    v_curve = np.sqrt(p.friction_mu * p.g_mps2 / np.where(curved, k, 1.0))
    v_max = np.where(curved, np.minimum(p.speed_limit_mps, v_curve), p.speed_limit_mps)
    v_ref = np.maximum(0.0, np.minimum(v_max, v + a_des * p.sample_time_s))
    inputs = (fx, speed_mps, curvature_1pm)
    return SpeedReference(_out(v_ref, *inputs), _out(a_des, *inputs), _out(v_max, *inputs))


def _np_min(a: float, b: float) -> float:
    """``np.minimum`` of two floats that are not NaN (of equals, the second: its zero's sign)."""
    return a if a < b else b


def _np_max(a: float, b: float) -> float:
    """``np.maximum`` of two floats that are not NaN (of equals, the second)."""
    return a if a > b else b


def _speed_command_scalar(f: float, v: float, k: float, p: SpeedRefParams) -> SpeedReference:
    """:func:`speed_command` of checked floats (``k`` = |kappa|) with Python's float maths, the
    numpy path's operations one for one (the same IEEE results, bit for bit), without its
    per-call overhead: it runs once per planner call."""
    x = (f - p.criterion_force) / p.virtual_mass
    lo, hi = -p.brake_max_mps2, p.accel_max_mps2
    a_des = lo if x < lo else (hi if x > hi else x)  # np.clip keeps x when equal to a bound
    if k >= p.curvature_eps_1pm:
        v_max = _np_min(p.speed_limit_mps, math.sqrt(p.friction_mu * p.g_mps2 / k))
    else:
        v_max = p.speed_limit_mps
    v_ref = _np_max(0.0, _np_min(v_max, v + a_des * p.sample_time_s))
    return SpeedReference(v_ref, a_des, v_max)


def speed_reference(fx, speed_mps, curvature_1pm, params: SpeedRefParams):
    """Speed reference V* [m/s] of Eq. 10 (see :func:`speed_command` for the arguments)."""
    return speed_command(fx, speed_mps, curvature_1pm, params).v_ref_mps
