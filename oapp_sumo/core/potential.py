"""Potential field of the road and the obstacles (paper Eqs. 1-6, corrected forms).

Everything here is pure numpy and works in the *road frame*: X is the longitudinal road
coordinate (Frenet s) and Y the lateral one (Frenet d, positive to the left), both in metres.
Potentials are dimensionless "field units"; their negative gradients are the virtual forces
[field units per metre]. The printed equations and the forms implemented here are compared in
``docs/equations.md``:

* Eq. 1, attractive potential with a receding goal ``X_des = X + D_p``: ``F_AT = lambda * D_p``,
  which is also the criterion force ``F_C`` of Eq. 9.
* Eq. 2, one term per road edge on the clearances ``d_l = Y - Y_l - W/2`` and
  ``d_u = Y_u - Y - W/2``; each clearance is clamped at ``d_min`` by a tangent (C1) extension so
  that a discrete step never crosses the singularity; optionally cut off at ``d_0``.
* Eq. 3, Gaussian lane-divider ridges of width ``s`` (not the paper's sigma).
* Eq. 4, the RSS-based obstacle potential as an ellipse whose semi-axes come from the RSS safe
  distances; zero outside the RSS-safe ellipse, never attractive.
* Eqs. 5-6, net force, desired heading with atan2 (F_x floored, angle clipped) and a reported
  local minimum when the net force collapses.

All functions broadcast over the ego position (any shape) and vectorise over obstacles (last
axis) without a Python loop per obstacle.
"""

from __future__ import annotations

import bisect
import dataclasses
import functools
import itertools
import math
from dataclasses import dataclass, fields
from enum import Enum

import numpy as np
from numpy.typing import ArrayLike, NDArray

from oapp_sumo.core import kernels
from oapp_sumo.core.checks import check_fields, finite, in_range, nonnegative, positive

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class FieldParams:
    """Gains of the universal potential field (all in field units unless a unit is named).

    Attributes:
        attraction_gain: lambda of Eq. 1 [field units / m^2].
        preview_distance_m: D_p, distance of the receding goal ahead of the ego [m].
        edge_gain: xi of Eq. 2 [field units * m^2].
        edge_min_clearance_m: d_min, clearance below which the edge term continues linearly [m].
        edge_cutoff_m: d_0, clearance beyond which the edge term is zero [m]; None for no cut-off.
        divider_amplitude: A_LD of Eq. 3 [field units].
        divider_width_m: s of Eq. 3, the Gaussian width of a divider ridge [m].
        edge_markings: also put a divider ridge on each road edge line, so that every lane
            centre, not only the inner ones, is an equilibrium of the lateral field.
        obstacle_amplitude: A_OB of Eq. 4 [field units].
        epsilon: value of the unscaled Gaussian on the RSS boundary, in (0, 1).
        sigma_min_m: floor of the RSS safe distances used as ellipse margins [m].
        fx_floor: smallest F_x used in the heading of Eq. 6 [field units / m].
        heading_max_rad: largest |desired heading| relative to the road [rad].
        local_minimum_ratio: the net force counts as collapsed (a local minimum) when F_x is
            below this fraction of the attractive force, i.e. the field no longer drives the ego
            forward.
        route_force: our extension for route following, not in the paper (0 turns it off):
            the largest lateral pull towards ``RoadGeometry.target_y_m`` [field units / m],
            ``F_route = route_pull * route_force * tanh((Y_target - Y) / route_width_m)``.
        route_width_m: the lateral distance over which that pull saturates [m].
    """

    attraction_gain: float = 0.29
    preview_distance_m: float = 30.0
    edge_gain: float = 0.05
    edge_min_clearance_m: float = 0.05
    edge_cutoff_m: float | None = 0.8
    divider_amplitude: float = 0.6
    divider_width_m: float = 3.5 / 6.0
    edge_markings: bool = True
    obstacle_amplitude: float = 4.0
    epsilon: float = 0.05
    sigma_min_m: float = 0.1
    fx_floor: float = 1e-3
    heading_max_rad: float = math.radians(30.0)
    local_minimum_ratio: float = 0.1
    route_force: float = 0.0
    route_width_m: float = 1.0

    def __post_init__(self) -> None:
        owner = type(self).__name__
        check_fields(self, nonnegative, ("edge_gain", "divider_amplitude", "route_force"))
        check_fields(self, in_range, ("epsilon",), lo=0.0, hi=1.0, lo_open=True, hi_open=True)
        check_fields(self, in_range, ("local_minimum_ratio",), lo=0.0, hi=1.0, hi_open=True)
        special = (
            "edge_gain",
            "divider_amplitude",
            "epsilon",
            "local_minimum_ratio",
            "route_force",
        )
        rest = [f.name for f in fields(self) if f.name not in special and f.name != "edge_markings"]
        check_fields(self, positive, [n for n in rest if getattr(self, n) is not None])
        if self.edge_cutoff_m is not None and self.edge_cutoff_m <= self.edge_min_clearance_m:
            raise ValueError(
                f"{owner}.edge_cutoff_m must exceed edge_min_clearance_m "
                f"({self.edge_min_clearance_m!r}), got {self.edge_cutoff_m!r}"
            )

    @property
    def attractive_force(self) -> float:
        """F_AT = lambda * D_p [field units / m]; the criterion force F_C of Eq. 9."""
        return self.attraction_gain * self.preview_distance_m


@dataclass(frozen=True)
class RoadGeometry:
    """Cross-section of the road in the road frame (Y positive to the left).

    Attributes:
        y_lower_m: Y of the lower (right) road edge [m].
        y_upper_m: Y of the upper (left) road edge [m].
        lane_width_m: width of every lane [m] (of the narrowest, with ``boundaries_y_m``).
        speed_limit_mps: legal speed limit [m/s].
        curvature_1pm: road curvature at the ego [1/m], positive for a left bend.
        boundaries_y_m: the lane boundaries right to left, edges included [m]; None for
            equal lanes of ``lane_width_m`` between the edges. Lanes of a real network differ
            in width and number along the road; each cross-section lists its own.
        open_boundaries: indices into the interior boundaries (0 = the rightmost divider)
            that carry no divider ridge (Eq. 3): the lane change the route asks for.
        target_y_m: Y the route pulls towards (the centre of the nearest lane that continues
            the ego's route), None where the ego's lane continues it.
        route_pull: how strongly, in [0, 1] (it grows as the end of the ego's lane nears).
    """

    y_lower_m: float = -1.75
    y_upper_m: float = 8.75
    lane_width_m: float = 3.5
    speed_limit_mps: float = 33.33
    curvature_1pm: float = 0.0
    boundaries_y_m: tuple[float, ...] | None = None
    open_boundaries: tuple[int, ...] = ()
    target_y_m: float | None = None
    route_pull: float = 0.0

    def __post_init__(self) -> None:
        owner = type(self).__name__
        check_fields(self, finite, ("y_lower_m", "y_upper_m", "curvature_1pm"))
        check_fields(self, positive, ("lane_width_m", "speed_limit_mps"))
        check_fields(self, in_range, ("route_pull",), lo=0.0, hi=1.0)
        if self.y_upper_m - self.y_lower_m < self.lane_width_m - 1e-9:
            raise ValueError(
                f"{owner}.y_upper_m must be at least one lane width above y_lower_m, "
                f"got {self.y_upper_m!r} and {self.y_lower_m!r}"
            )
        b = self.boundaries_y_m
        if b is not None:
            if (
                len(b) < 2
                or any(not math.isfinite(v) for v in b)
                or any(hi <= lo for lo, hi in itertools.pairwise(b))
            ):
                raise ValueError(
                    f"{owner}.boundaries_y_m must be at least two increasing finite values, "
                    f"got {b!r}"
                )
            if abs(b[0] - self.y_lower_m) > 1e-9 or abs(b[-1] - self.y_upper_m) > 1e-9:
                raise ValueError(
                    f"{owner}.boundaries_y_m must start at y_lower_m and end at y_upper_m, "
                    f"got {b!r}"
                )
        if self.target_y_m is not None:
            finite(f"{owner}.target_y_m", self.target_y_m)

    @functools.cached_property
    def _bounds(self) -> FloatArray:
        # read-only: views of it are handed out, and one geometry serves many steps
        if self.boundaries_y_m is not None:
            b = np.asarray(self.boundaries_y_m, float)
        else:
            n = round((self.y_upper_m - self.y_lower_m) / self.lane_width_m)
            b = self.y_lower_m + self.lane_width_m * np.arange(n + 1)
        b.setflags(write=False)
        return b

    @property
    def lane_count(self) -> int:
        return len(self._bounds) - 1

    @property
    def lane_centers_y_m(self) -> FloatArray:
        """Y of each lane centre, lane 0 (rightmost) first [m]."""
        b = self._bounds
        return 0.5 * (b[:-1] + b[1:])

    @property
    def divider_y_m(self) -> FloatArray:
        """Y of the lane dividers between the edges [m] (open ones included)."""
        return self._bounds[1:-1]

    def marking_y_m(self, include_edges: bool) -> FloatArray:
        """Y of the lane markings that carry a ridge [m]: the dividers that are not open,
        and the two edge lines if asked."""
        inner = self._bounds[1:-1]
        if self.open_boundaries:
            inner = np.delete(inner, [i for i in self.open_boundaries if 0 <= i < len(inner)])
        if include_edges:
            return np.concatenate(([self._bounds[0]], inner, [self._bounds[-1]]))
        return inner

    def lane_index(self, y_m: float) -> int:
        """Index of the lane containing Y (clipped to the road), lane 0 rightmost."""
        i = int(np.searchsorted(self._bounds, y_m, side="right")) - 1
        return min(max(i, 0), self.lane_count - 1)

    def lane_indices(self, y_m: FloatArray) -> np.ndarray:
        """:meth:`lane_index` of every Y [m] of an array, in one call (int array)."""
        i = np.searchsorted(self._bounds, np.asarray(y_m, dtype=float), side="right") - 1
        return np.clip(i, 0, self.lane_count - 1)


@dataclass(frozen=True)
class RoadCorridor:
    """Cross-sections of the road along X, for the points of a local path.

    ``sections[i]`` holds from ``x_m[i]`` (increasing) to the next; before the first, the
    first. The PF planners evaluate Eqs. 2-3 at each path point from the section there, so
    lanes may begin, end and change width along the path.
    """

    x_m: tuple[float, ...]
    sections: tuple[RoadGeometry, ...]

    def __post_init__(self) -> None:
        if not self.sections or len(self.x_m) != len(self.sections):
            raise ValueError("RoadCorridor needs one x_m per section and at least one section")
        if not all(math.isfinite(x) for x in self.x_m) or any(
            b <= a for a, b in itertools.pairwise(self.x_m)
        ):
            raise ValueError(f"RoadCorridor.x_m must be finite and increase, got {self.x_m!r}")

    def at(self, x_m: float) -> RoadGeometry:
        """The cross-section at X [m]."""
        i = bisect.bisect_right(self.x_m, x_m) - 1
        return self.sections[max(i, 0)]


class FieldState(Enum):
    """Whether the net force still drives the ego forward."""

    OK = "ok"
    LOCAL_MINIMUM = "local_minimum"


# --- Eq. 1 -----------------------------------------------------------------------------------
def attractive_potential(x_m: ArrayLike, params: FieldParams) -> FloatArray:
    """U_AT of Eq. 1 with the receding goal X_des = X + D_p: constant 0.5*lambda*D_p^2.

    Its gradient is the constant (-lambda*D_p, 0): the field is evaluated with the goal placed
    at the ego, so only the force, not the potential, matters for planning.
    """
    x = np.asarray(x_m, dtype=float)
    return np.full(x.shape, 0.5 * params.attraction_gain * params.preview_distance_m**2)


def attractive_gradient(x_m: ArrayLike, params: FieldParams) -> tuple[FloatArray, FloatArray]:
    """(dU_AT/dX, dU_AT/dY) of Eq. 1 with the receding goal [field units / m]."""
    x = np.asarray(x_m, dtype=float)
    return np.full(x.shape, -params.attractive_force), np.zeros(x.shape)


def fixed_goal_potential(x_m: ArrayLike, x_goal_m: float, params: FieldParams) -> FloatArray:
    """U_AT of Eq. 1 exactly as printed, for a fixed goal X_des (used in field plots)."""
    x = np.asarray(x_m, dtype=float)
    return 0.5 * params.attraction_gain * (x - x_goal_m) ** 2


# --- Eq. 2 -----------------------------------------------------------------------------------
def _edge_scalar(d: float, params: FieldParams) -> tuple[float, float]:
    """Potential and d(potential)/d(clearance) of one edge at clearance d [m] (scalar)."""
    xi = params.edge_gain
    d_min = params.edge_min_clearance_m
    d_0 = params.edge_cutoff_m
    if d_0 is not None and d >= d_0:
        return 0.0, 0.0
    inv0 = 0.0 if d_0 is None else 1.0 / d_0
    dc = d if d > d_min else d_min
    core = 1.0 / dc - inv0
    u = 0.5 * xi * core * core
    du = -xi * core / (dc * dc)
    if d < d_min:  # tangent extension: the force stays at its value at d_min
        u += du * (d - d_min)
    return u, du


def _edge_pair(
    y: float, road: RoadGeometry, ego_width_m: float, params: FieldParams
) -> tuple[float, float]:
    """(U_RE, dU_RE/dY) at one lateral position Y [m]."""
    u_l, du_l = _edge_scalar(y - road.y_lower_m - 0.5 * ego_width_m, params)
    u_u, du_u = _edge_scalar(road.y_upper_m - y - 0.5 * ego_width_m, params)
    return u_l + u_u, du_l - du_u


def road_edge_potential(
    y_m: ArrayLike, road: RoadGeometry, ego_width_m: float, params: FieldParams
) -> FloatArray:
    """U_RE of Eq. 2 (one term per edge): 0.5*xi*(1/d_l - 1/d_0)^2 + same for d_u."""
    f = np.vectorize(lambda y: _edge_pair(y, road, ego_width_m, params)[0], otypes=[float])
    return f(np.asarray(y_m, dtype=float))


def road_edge_gradient(
    y_m: ArrayLike, road: RoadGeometry, ego_width_m: float, params: FieldParams
) -> FloatArray:
    """dU_RE/dY of Eq. 2 [field units / m]; dU_RE/dX is zero."""
    f = np.vectorize(lambda y: _edge_pair(y, road, ego_width_m, params)[1], otypes=[float])
    return f(np.asarray(y_m, dtype=float))


# --- Eq. 3 -----------------------------------------------------------------------------------
def _divider_pair(
    y: float, markings: tuple[float, ...], params: FieldParams
) -> tuple[float, float]:
    """(U_LD, dU_LD/dY) at one lateral position Y [m]."""
    a = params.divider_amplitude
    inv_2s2 = 0.5 / params.divider_width_m**2
    u = du = 0.0
    for m in markings:
        dy = y - m
        g = a * math.exp(-dy * dy * inv_2s2)
        u += g
        du -= 2.0 * inv_2s2 * dy * g
    return u, du


@functools.lru_cache(maxsize=64)
def _marking_tuple(road: RoadGeometry, include_edges: bool, closed: bool) -> tuple[float, ...]:
    if closed and road.open_boundaries:
        road = dataclasses.replace(road, open_boundaries=())
    return tuple(float(m) for m in road.marking_y_m(include_edges))


def _markings(road: RoadGeometry, params: FieldParams) -> tuple[float, ...]:
    """The ridges of Eq. 3; a divider is open only where route following is on."""
    return _marking_tuple(road, params.edge_markings, params.route_force == 0.0)


def lane_divider_potential(y_m: ArrayLike, road: RoadGeometry, params: FieldParams) -> FloatArray:
    """U_LD of Eq. 3: sum_i A_LD * exp(-(Y - Y_i)^2 / (2 s^2)) over the lane markings."""
    marks = _markings(road, params)
    f = np.vectorize(lambda y: _divider_pair(y, marks, params)[0], otypes=[float])
    return f(np.asarray(y_m, dtype=float))


def lane_divider_gradient(y_m: ArrayLike, road: RoadGeometry, params: FieldParams) -> FloatArray:
    """dU_LD/dY of Eq. 3 [field units / m]; dU_LD/dX is zero."""
    marks = _markings(road, params)
    f = np.vectorize(lambda y: _divider_pair(y, marks, params)[1], otypes=[float])
    return f(np.asarray(y_m, dtype=float))


# --- Eq. 4 -----------------------------------------------------------------------------------
def ellipse_semi_axes(
    sigma_x_m: ArrayLike,
    sigma_y_m: ArrayLike,
    ego_length_m: float,
    ego_width_m: float,
    ob_length_m: ArrayLike,
    ob_width_m: ArrayLike,
    params: FieldParams,
) -> tuple[FloatArray, FloatArray]:
    """Centre-to-centre semi-axes a_x, a_y [m] of the RSS zone (Eq. 4, corrected).

    a_x = max(sigma_x, sigma_min) + (L_ego + L_ob)/2 and a_y likewise with widths: RSS safe
    distances are gaps, the ellipse is centred on the obstacle's centre.
    """
    a_x = np.maximum(np.asarray(sigma_x_m, float), params.sigma_min_m) + 0.5 * (
        ego_length_m + np.asarray(ob_length_m, float)
    )
    a_y = np.maximum(np.asarray(sigma_y_m, float), params.sigma_min_m) + 0.5 * (
        ego_width_m + np.asarray(ob_width_m, float)
    )
    return a_x, a_y


def _obstacle_terms(
    x_m: ArrayLike,
    y_m: ArrayLike,
    ob_x_m: ArrayLike,
    ob_y_m: ArrayLike,
    a_x_m: ArrayLike,
    a_y_m: ArrayLike,
    params: FieldParams,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    x = np.asarray(x_m, dtype=float)[..., None]
    y = np.asarray(y_m, dtype=float)[..., None]
    a_x = np.asarray(a_x_m, dtype=float)
    a_y = np.asarray(a_y_m, dtype=float)
    dx = x - np.asarray(ob_x_m, dtype=float)
    dy = y - np.asarray(ob_y_m, dtype=float)
    eps = params.epsilon
    k = -math.log(eps)
    e = np.exp(-k * ((dx / a_x) ** 2 + (dy / a_y) ** 2))
    scale = params.obstacle_amplitude / (1.0 - eps)
    inside = e > eps
    u = np.where(inside, scale * (e - eps), 0.0)
    common = np.where(inside, -scale * e * k * 2.0, 0.0)
    return u, common * dx / a_x**2, common * dy / a_y**2, e


def obstacle_potential(
    x_m: ArrayLike,
    y_m: ArrayLike,
    ob_x_m: ArrayLike,
    ob_y_m: ArrayLike,
    a_x_m: ArrayLike,
    a_y_m: ArrayLike,
    params: FieldParams,
) -> FloatArray:
    """U_OB^j of Eq. 4 (corrected), one value per obstacle on the last axis.

    q = (dX/a_x)^2 + (dY/a_y)^2, e = exp(-ln(1/eps) q), U = A_OB * max(e - eps, 0) / (1 - eps):
    A_OB at the obstacle's centre, 0 on and outside the RSS-safe ellipse.
    """
    return _obstacle_terms(x_m, y_m, ob_x_m, ob_y_m, a_x_m, a_y_m, params)[0]


def obstacle_gradient(
    x_m: ArrayLike,
    y_m: ArrayLike,
    ob_x_m: ArrayLike,
    ob_y_m: ArrayLike,
    a_x_m: ArrayLike,
    a_y_m: ArrayLike,
    params: FieldParams,
) -> tuple[FloatArray, FloatArray]:
    """(dU_OB^j/dX, dU_OB^j/dY) of Eq. 4 per obstacle [field units / m].

    Inside the ellipse dU/dX = -A_OB * e * ln(1/eps) * 2 dX / (a_x^2 (1 - eps)), likewise for Y.
    """
    _, gx, gy, _ = _obstacle_terms(x_m, y_m, ob_x_m, ob_y_m, a_x_m, a_y_m, params)
    return gx, gy


# --- Eqs. 5-6 --------------------------------------------------------------------------------
@dataclass(frozen=True)
class Obstacles:
    """Obstacles in the road frame at one instant, as arrays of shape (N,).

    Attributes:
        x_m, y_m: centre position [m].
        a_x_m, a_y_m: semi-axes of the RSS ellipse, centre to centre [m] (see ellipse_semi_axes).
        weight_x, weight_y: force weights (alpha1, alpha2 of Eqs. 7-8; 1 for no reweighting).
    """

    x_m: FloatArray
    y_m: FloatArray
    a_x_m: FloatArray
    a_y_m: FloatArray
    weight_x: FloatArray
    weight_y: FloatArray

    @staticmethod
    def empty() -> Obstacles:
        z = np.zeros(0)
        return Obstacles(z, z, z, z, z, z)

    def __len__(self) -> int:
        return int(self.x_m.shape[0])


def universal_potential(
    x_m: ArrayLike,
    y_m: ArrayLike,
    road: RoadGeometry,
    ego_width_m: float,
    obstacles: Obstacles,
    params: FieldParams,
    x_goal_m: float | None = None,
) -> FloatArray:
    """U_N of Eq. 5: road edges + dividers + sum of obstacle potentials (+ Eq. 1).

    With ``x_goal_m`` the printed fixed-goal attraction is added (for plots of the field, paper
    Fig. 2); without it the receding-goal attraction, which is constant, is left out.
    """
    x = np.asarray(x_m, dtype=float)
    y = np.asarray(y_m, dtype=float)
    u = road_edge_potential(y, road, ego_width_m, params) + lane_divider_potential(y, road, params)
    if len(obstacles):
        u = u + np.sum(
            obstacle_potential(
                x, y, obstacles.x_m, obstacles.y_m, obstacles.a_x_m, obstacles.a_y_m, params
            ),
            axis=-1,
        )
    if x_goal_m is not None:
        u = u + fixed_goal_potential(x, x_goal_m, params)
    return np.broadcast_to(u, np.broadcast_shapes(x.shape, y.shape)).copy()


_EMPTY = np.zeros(0)
_EMPTY.setflags(write=False)


@dataclass(frozen=True)
class NetForce:
    """Virtual forces on the ego at one point, decomposed (paper Eqs. 5, 7, 8).

    All in field units per metre; ``obstacle_x``/``obstacle_y`` are per obstacle, after the
    weights of Eqs. 7-8 have been applied.
    """

    fx: float
    fy: float
    attractive_x: float
    edge_y: float
    divider_y: float
    obstacle_x: FloatArray
    obstacle_y: FloatArray
    heading_rad: float
    state: FieldState
    route_y: float = 0.0


def route_force(y_m: float, road: RoadGeometry, params: FieldParams) -> float:
    """Lateral pull towards the lane that continues the route (our extension, not the paper's)
    [field units / m]: ``route_pull * route_force * tanh((Y_target - Y) / route_width_m)``."""
    if road.target_y_m is None or road.route_pull == 0.0 or params.route_force == 0.0:
        return 0.0
    return (
        road.route_pull
        * params.route_force
        * math.tanh((road.target_y_m - y_m) / params.route_width_m)
    )


def desired_heading(fx: float, fy: float, params: FieldParams) -> float:
    """theta_des of Eq. 6 with atan2, F_x floored at fx_floor and the angle clipped [rad]."""
    theta = math.atan2(fy, max(fx, params.fx_floor))
    return min(max(theta, -params.heading_max_rad), params.heading_max_rad)


def field_state(fx: float, params: FieldParams) -> FieldState:
    """LOCAL_MINIMUM when F_x has collapsed below local_minimum_ratio * F_AT."""
    if fx < params.local_minimum_ratio * params.attractive_force:
        return FieldState.LOCAL_MINIMUM
    return FieldState.OK


def net_force(
    x_m: float,
    y_m: float,
    road: RoadGeometry,
    ego_width_m: float,
    obstacles: Obstacles,
    params: FieldParams,
) -> NetForce:
    """F_N = -grad U_N at the ego (Eq. 5) with obstacle weights (Eqs. 7-8) and heading (Eq. 6)."""
    fa = params.attractive_force
    f_edge = -_edge_pair(float(y_m), road, ego_width_m, params)[1]
    f_div = -_divider_pair(float(y_m), _markings(road, params), params)[1]
    f_route = route_force(float(y_m), road, params)
    if len(obstacles):
        gx, gy = obstacle_gradient(
            x_m, y_m, obstacles.x_m, obstacles.y_m, obstacles.a_x_m, obstacles.a_y_m, params
        )
        fox = -obstacles.weight_x * gx
        foy = -obstacles.weight_y * gy
        fx = fa + float(fox.sum())
        fy = f_edge + f_div + f_route + float(foy.sum())
    else:
        fox = foy = _EMPTY
        fx = fa
        fy = f_edge + f_div + f_route
    return NetForce(
        fx=fx,
        fy=fy,
        attractive_x=fa,
        edge_y=f_edge,
        divider_y=f_div,
        obstacle_x=fox,
        obstacle_y=foy,
        heading_rad=desired_heading(fx, fy, params),
        state=field_state(fx, params),
        route_y=f_route,
    )


# --- Eq. 6 along a local path -----------------------------------------------------------------
#: relative and absolute [m] widening of the ellipses' boxes in the reach test of
#: :class:`PathField`, and the slack on "outside the ellipse" (all far above rounding)
_REACH_REL = 1e-9
_REACH_ABS_M = 1e-9
_OUTSIDE_Q = 1.0 + 1e-9
#: [rad] slack on the heading bounds of :func:`reach_boxes` and [m] on its position bounds
#: (per metre of path and absolute): far above the rounding of the path's recurrence
_BOX_HEADING_RAD = 1e-9
_BOX_REL = 1e-9
_BOX_ABS_M = 1e-6

#: per point of a path, the obstacles that may act there: (start, near), point k's being
#: entries start[k]:start[k + 1] of each list of near (x, y, a_x, a_y, w_x, w_y, index)
_Candidates = tuple[list[int], tuple[list, ...]]


def reach_boxes(
    x0_m: float,
    y0_m: float,
    heading0_rad: float,
    n: int,
    step_m: float,
    turn_max_rad: float,
    heading_max_rad: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(x_lo, x_hi, y_lo, y_hi) (n,) [m]: a box that holds point k of :meth:`PathField.follow`.

    Point 0 is (x0, y0) with heading h_0 = ``heading0_rad``; point k lies ``step_m`` from
    point k-1 along h_(k-1), and h_k turns from h_(k-1) towards the field's heading (within
    +-``heading_max_rad``, Eq. 6) by at most ``turn_max_rad`` (inf: all the way). So h_k
    stays in [lo_k, hi_k] with lo_k = max(lo_(k-1) - turn, min(lo_(k-1), -heading_max)) and
    likewise hi_k, and the boxes add up step * [min, max] of cos and sin over those ranges.
    """
    # Python floats: n is about 20, where numpy's per-call overhead is most of the cost.
    half_pi = 0.5 * math.pi
    floor = min(heading0_rad, -heading_max_rad)
    ceil = max(heading0_rad, heading_max_rad)
    finite_turn = math.isfinite(turn_max_rad)
    slack = _BOX_ABS_M + _BOX_REL * (abs(x0_m) + abs(y0_m) + n * step_m)
    out = np.empty((4, n))
    x_lo = x_hi = x0_m
    y_lo = y_hi = y0_m
    for k in range(n):
        out[0, k], out[1, k] = x_lo - slack, x_hi + slack
        out[2, k], out[3, k] = y_lo - slack, y_hi + slack
        turned = k * turn_max_rad if finite_turn else (math.inf if k else 0.0)
        lo = max(heading0_rad - turned, floor) - _BOX_HEADING_RAD
        hi = min(heading0_rad + turned, ceil) + _BOX_HEADING_RAD
        if lo >= -half_pi and hi <= half_pi:  # cos and sin are easy on [-pi/2, pi/2]
            c_lo, c_hi = math.cos(lo), math.cos(hi)
            cos_min = min(c_lo, c_hi)
            cos_max = max(c_lo, c_hi) if (lo > 0.0 or hi < 0.0) else 1.0
            sin_min, sin_max = math.sin(lo), math.sin(hi)
        else:
            cos_min, cos_max, sin_min, sin_max = -1.0, 1.0, -1.0, 1.0
        # Point k + 1 moves along h_k: running sums of the ranges.
        x_lo += step_m * cos_min
        x_hi += step_m * cos_max
        y_lo += step_m * sin_min
        y_hi += step_m * sin_max
    return out[0], out[1], out[2], out[3]


class PathField:
    """theta_des of Eq. 6 at the points of a local path, with the obstacles moving at
    constant velocity: ``heading(k, x, y, road)`` equals
    ``net_force(x, y, road, ego_width_m, moved_k, params).heading_rad`` bit for bit, where
    ``moved_k`` holds the obstacles at ``t_s[k]``; :meth:`follow` steps the local path
    along it.

    An obstacle's potential (Eq. 4) is exactly zero outside its RSS ellipse, so the field at
    point k of a path needs only the obstacles whose ellipse at ``t_s[k]`` can reach the box
    that holds point k (:func:`reach_boxes` of the path's start). The Python
    :meth:`follow_reference` tests every (point, obstacle) pair against those boxes in one
    vectorised call and evaluates at each point only the few obstacles left, and only those
    whose ellipse holds the point contribute (in the order and with the rounding of
    :func:`net_force`, which sums over all obstacles, the others adding exact zeros). The
    compiled :meth:`follow` tests every obstacle at every point, which costs it less.

    Args:
        obstacles: the obstacles at time 0 (ellipses and weights).
        vx_mps, vy_mps: their velocities along / across the road (N,) [m/s].
        t_s: times of the path's points (K,) [s].
        ego_width_m: the ego's width [m] (road edges, Eq. 2).
        params: the field's gains.
    """

    def __init__(
        self,
        obstacles: Obstacles,
        vx_mps: ArrayLike,
        vy_mps: ArrayLike,
        t_s: ArrayLike,
        ego_width_m: float,
        params: FieldParams,
    ) -> None:
        self.params = params
        self.ego_width_m = ego_width_m
        self._n = len(obstacles)
        self._obstacles = obstacles
        self._vx = np.asarray(vx_mps, dtype=float)
        self._vy = np.asarray(vy_mps, dtype=float)
        self._t = np.asarray(t_s, dtype=float)
        self._markings: dict[int, tuple[RoadGeometry, tuple[float, ...]]] = {}

    def _tables(self, bounds: tuple[np.ndarray, ...] | None) -> _Candidates:
        """Per point k, the obstacles that pass the reach test against ``bounds`` (x_lo,
        x_hi, y_lo, y_hi (K,) [m]; None: every obstacle at every point)."""
        t = self._t
        if not self._n:
            return [0] * (t.shape[0] + 1), ([],) * 7
        ob = self._obstacles
        ax, ay = ob.a_x_m, ob.a_y_m
        # The obstacles at every point's time, as net_force gets them: x + v t.
        ox = ob.x_m + self._vx * t[:, None]
        oy = ob.y_m + self._vy * t[:, None]
        if bounds is None:
            reach = np.ones(ox.shape, bool)
        else:
            x_lo, x_hi, y_lo, y_hi = (np.asarray(b, dtype=float)[:, None] for b in bounds)
            rx = ax * (1.0 + _REACH_REL) + _REACH_ABS_M
            ry = ay * (1.0 + _REACH_REL) + _REACH_ABS_M
            reach = (ox - rx <= x_hi) & (ox + rx >= x_lo) & (oy - ry <= y_hi) & (oy + ry >= y_lo)
        kk, jj = np.nonzero(reach)  # by point, then obstacle
        start = np.searchsorted(kk, np.arange(t.shape[0] + 1)).tolist()
        near = (
            ox[kk, jj].tolist(),
            oy[kk, jj].tolist(),
            ax.take(jj).tolist(),
            ay.take(jj).tolist(),
            ob.weight_x.take(jj).tolist(),
            ob.weight_y.take(jj).tolist(),
            jj.tolist(),
        )
        return start, near

    @functools.cached_property
    def _every(self) -> _Candidates:
        return self._tables(None)

    def _road_markings(self, road: RoadGeometry) -> tuple[float, ...]:
        hit = self._markings.get(id(road))
        if hit is None or hit[0] is not road:
            hit = (road, _markings(road, self.params))
            self._markings[id(road)] = hit
        return hit[1]

    def heading(
        self,
        k: int,
        x_m: float,
        y_m: float,
        road: RoadGeometry,
        candidates: _Candidates | None = None,
    ) -> float:
        """theta_des [rad] at point ``k`` at (x_m, y_m) [m], on the cross-section ``road``,
        of the obstacles in ``candidates`` (of :meth:`_tables`; None: every obstacle)."""
        p = self.params
        fa = p.attractive_force
        f_edge = -_edge_pair(y_m, road, self.ego_width_m, p)[1]
        f_div = -_divider_pair(y_m, self._road_markings(road), p)[1]
        f_route = route_force(y_m, road, p)
        if not self._n:
            return desired_heading(fa, f_edge + f_div + f_route, p)
        eps = p.epsilon
        k_exp = -math.log(eps)
        scale = p.obstacle_amplitude / (1.0 - eps)
        terms: list[tuple[int, float, float]] = []
        start, near = self._every if candidates is None else candidates
        a, b = start[k], start[k + 1]
        for ox, oy, ax, ay, wx, wy, j in zip(*(c[a:b] for c in near), strict=True):
            dx = x_m - ox
            dy = y_m - oy
            qx = dx / ax
            qy = dy / ay
            q = qx * qx + qy * qy
            if q >= _OUTSIDE_Q:  # outside the ellipse: e <= eps, an exact zero
                continue
            e = float(np.exp(-k_exp * q))  # numpy's exp, as in _obstacle_terms
            if not e > eps:
                continue
            common = -scale * e * k_exp * 2.0
            gx = common * dx / (ax * ax)
            gy = common * dy / (ay * ay)
            terms.append((j, -wx * gx, -wy * gy))
        sx, sy = self._sums(terms)
        return desired_heading(fa + sx, f_edge + f_div + f_route + sy, p)

    def _sums(self, terms: list[tuple[int, float, float]]) -> tuple[float, float]:
        """The sums over all obstacles of net_force, where only ``terms`` are not zero.

        With at most two non-zero values any order of summation gives their rounded sum;
        with more, numpy sums the zero-filled array as net_force does."""
        if not terms:
            return 0.0, 0.0
        if len(terms) == 1:
            return terms[0][1], terms[0][2]
        if len(terms) == 2:
            return terms[0][1] + terms[1][1], terms[0][2] + terms[1][2]
        fox = np.zeros(self._n)
        foy = np.zeros(self._n)
        for j, fx, fy in terms:
            fox[j] = fx
            foy[j] = fy
        return float(fox.sum()), float(foy.sum())

    def follow(
        self,
        x_m: float,
        y_m: float,
        heading_rad: float,
        step_m: float,
        turn_max_rad: float,
        heading_lo_rad: float,
        heading_hi_rad: float,
        road: RoadGeometry,
        corridor: RoadCorridor | None = None,
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The local path along the field: (x, y, heading) of its points [m, m, rad].

        Point 0 is (``x_m``, ``y_m``) with ``heading_rad``; point k lies ``step_m`` from point
        k-1 along its heading, and turns towards :meth:`heading` there (clipped to
        [``heading_lo_rad``, ``heading_hi_rad``]) by at most ``turn_max_rad`` (inf: all the
        way). The cross-section at point k is ``corridor.at(x)``, or ``road`` without one.
        The compiled kernel (:mod:`oapp_sumo.core.kernels`) where built, else
        :meth:`follow_reference`; the same floats either way.
        """
        args = (x_m, y_m, heading_rad, step_m, turn_max_rad, heading_lo_rad, heading_hi_rad)
        fast = kernels.compiled
        if fast is None or not self._kernel_takes or not all(math.isfinite(v) for v in args[:4]):
            # what the reference refuses (a division by zero, cos(inf)) it refuses itself
            return self.follow_reference(*args, road, corridor)
        sections = (road,) if corridor is None else corridor.sections
        marks: list[float] = []
        rows = []
        for sec in sections:
            m = self._road_markings(sec)
            target = math.nan if sec.target_y_m is None else sec.target_y_m
            rows.append(
                (
                    sec.y_lower_m,
                    sec.y_upper_m,
                    target,
                    sec.route_pull,
                    len(marks),
                    len(marks) + len(m),
                )
            )
            marks.extend(m)
        ob, n = self._obstacles, self._n
        out = np.empty((3, self._t.shape[0]))
        fast.follow(
            out,
            np.ascontiguousarray(self._t),
            np.stack(  # the velocities may be scalars, as the reference's broadcast allows
                [
                    ob.x_m,
                    ob.y_m,
                    np.broadcast_to(self._vx, (n,)),
                    np.broadcast_to(self._vy, (n,)),
                    ob.a_x_m,
                    ob.a_y_m,
                    ob.weight_x,
                    ob.weight_y,
                ]
            ).reshape(8, n),
            n,
            self._kernel_params,
            np.array((0.0,) if corridor is None else corridor.x_m, dtype=float),
            np.array(rows, dtype=float),
            np.array(marks, dtype=float),
            np.exp,
            *args,
        )
        if not np.isfinite(out).all():  # the reference's NaNs and errors, as it makes them
            return self.follow_reference(*args, road, corridor)
        return out[0], out[1], out[2]

    @functools.cached_property
    def _kernel_takes(self) -> bool:
        """The kernel computes what the reference does: every square it divides by is > 0
        (semi-axes, the edge's d_min; the reference raises ZeroDivisionError where one
        underflows, C would divide by zero) and the velocities broadcast to the obstacles."""
        ob, n = self._obstacles, self._n
        d_min = self.params.edge_min_clearance_m
        if not d_min * d_min > 0.0:
            return False
        if any(np.shape(v) not in ((), (1,), (n,)) for v in (self._vx, self._vy)):
            return False
        smallest = [float(a.min()) for a in (ob.a_x_m, ob.a_y_m)] if n else []
        return all(m * m > 0.0 for m in smallest)

    @functools.cached_property
    def _kernel_params(self) -> FloatArray:
        """The field's constants in the order of ``_kernels.c`` (its enum P_...)."""
        p = self.params
        eps = p.epsilon
        return np.array(
            [
                p.attractive_force,
                p.fx_floor,
                p.heading_max_rad,
                p.edge_gain,
                p.edge_min_clearance_m,
                math.nan if p.edge_cutoff_m is None else p.edge_cutoff_m,
                p.divider_amplitude,
                0.5 / p.divider_width_m**2,
                p.route_force,
                p.route_width_m,
                self.ego_width_m,
                eps,
                -math.log(eps),
                p.obstacle_amplitude / (1.0 - eps),
                _OUTSIDE_Q,
            ]
        )

    def follow_reference(
        self,
        x_m: float,
        y_m: float,
        heading_rad: float,
        step_m: float,
        turn_max_rad: float,
        heading_lo_rad: float,
        heading_hi_rad: float,
        road: RoadGeometry,
        corridor: RoadCorridor | None = None,
        *,
        cull: bool = True,
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """:meth:`follow` in Python: the definition the compiled kernel reproduces. The field
        at each point takes the obstacles that can reach the point's :func:`reach_boxes` box
        (``cull=False``: every obstacle; the same path, more slowly)."""
        n = self._t.shape[0]
        bounds = reach_boxes(
            x_m, y_m, heading_rad, n, step_m, turn_max_rad, self.params.heading_max_rad
        )
        candidates = self._tables(bounds if cull else None)
        xs, ys, yaws = np.empty(n), np.empty(n), np.empty(n)
        x, y, heading = x_m, y_m, heading_rad
        lo, hi, turn_max = heading_lo_rad, heading_hi_rad, turn_max_rad
        for k in range(n):
            if k:
                x += step_m * math.cos(heading)
                y += step_m * math.sin(heading)
                here = road if corridor is None else corridor.at(x)
                target = min(max(self.heading(k, x, y, here, candidates), lo), hi)
                heading += max(-turn_max, min(turn_max, target - heading))
            xs[k], ys[k], yaws[k] = x, y, heading
        return xs, ys, yaws
