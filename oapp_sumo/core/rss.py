"""RSS safe distances (Shalev-Shwartz, Shammah & Shashua 2017) for PF-OAPP.

These are the paper's sigma_x / sigma_y (text under Eq. 4), implemented in the corrected form of
the shared equation notes ("RSS safe distances"). All distances are gaps (bumper-to-bumper or
side-to-side) in metres, speeds in m/s, accelerations in m/s^2 (all given as positive magnitudes).

Public API
----------
``RSSParams``
    Frozen, validated parameter set (defaults from Intel's ad-rss-lib).
``longitudinal_safe_distance(v_rear_mps, v_front_mps, params)``
    Same-direction longitudinal safe gap:
    ``d_lon = [v_r*rho + a_acc*rho^2/2 + (v_r + rho*a_acc)^2/(2*b_min) - v_f^2/(2*b_max)]_+``.
``lateral_safe_distance(u1_mps, u2_mps, params)``
    Lateral safe gap ``d_lat = mu + [g(u1) + g(u2)]_+`` where ``u1``, ``u2`` are each car's lateral
    speed *towards the other* (negative: moving apart) and
    ``g(u) = u*rho + a_lat*rho^2/2 + [u_rho]_+^2/(2*b_lat)`` with ``u_rho = u + rho*a_lat``.
    The stopping term only counts while the car is still moving towards the other one after the
    response time (``u_rho > 0``), as in ad-rss-lib; for ``u_rho >= 0`` this is exactly the
    printed ``u_rho^2/(2*b_lat)``. Without the ``[.]_+`` a car moving *away* quickly would get a
    large positive stopping term and demand a larger gap than a stationary one.
``safe_distances(ego_x_m, ego_vx_mps, ego_y_m, ego_vy_mps, ob_x_m, ob_vx_mps, ob_y_m, ob_vy_mps,
params)`` -> ``(sigma_x_m, sigma_y_m)``
    Side-aware, vectorised over obstacles. Longitudinal: if ``ob_x >= ego_x`` the ego is the rear
    car, otherwise the obstacle is. Lateral (Y positive to the left): if ``ob_y > ego_y`` the
    obstacle is on the left, so the ego moves towards it with ``+ego_vy`` and the obstacle towards
    the ego with ``-ob_vy``; if ``ob_y < ego_y`` both signs flip; if ``ob_y == ego_y`` the larger
    of the two readings is used (conservative).
``rss_state(..., ego_length_m, ego_width_m, ob_length_m, ob_width_m, params)`` -> ``RSSState``
    Per-obstacle check: ``gap_x_m = [|dX| - (L_ego + L_ob)/2]_+``,
    ``gap_y_m = [|dY| - (W_ego + W_ob)/2]_+``, ``lon_unsafe = gap_x_m <= sigma_x_m``,
    ``lat_unsafe = gap_y_m <= sigma_y_m`` and ``violation = lon_unsafe & lat_unsafe``
    (a gap is safe only if it strictly exceeds the safe distance, as in ad-rss-lib).

Scalar inputs give Python floats (booleans for ``RSSState`` flags); array inputs broadcast with
numpy rules and give arrays. Non-finite inputs and negative longitudinal speeds raise
``ValueError`` naming the argument.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, fields
from typing import NamedTuple

import numpy as np

from oapp_sumo.core import kernels
from oapp_sumo.core.checks import check_fields, finite, nonnegative, positive, shaped_like

__all__ = [
    "DEFAULT_RSS_PARAMS",
    "RSSParams",
    "RSSState",
    "lateral_safe_distance",
    "longitudinal_safe_distance",
    "rss_state",
    "safe_distances",
]


@dataclass(frozen=True)
class RSSParams:
    """RSS dynamics; accelerations and brakes are positive magnitudes.

    Attributes:
        response_time_s: response time rho [s], > 0.
        accel_max_mps2: max longitudinal acceleration of the rear car during rho [m/s^2], > 0.
        brake_min_mps2: min braking the rear car applies after rho [m/s^2], > 0.
        brake_max_mps2: max braking the front car may apply [m/s^2], >= brake_min_mps2.
        lat_accel_max_mps2: max lateral acceleration towards the other car during rho [m/s^2].
        lat_brake_min_mps2: min lateral braking after rho [m/s^2], > 0.
        lat_margin_m: lateral fluctuation margin mu (the paper's zeta) [m], >= 0.
    """

    response_time_s: float = 1.0
    accel_max_mps2: float = 3.5
    brake_min_mps2: float = 4.0
    brake_max_mps2: float = 8.0
    lat_accel_max_mps2: float = 0.2
    lat_brake_min_mps2: float = 0.8
    lat_margin_m: float = 0.1

    def __post_init__(self) -> None:
        names = [f.name for f in fields(self)]
        check_fields(self, positive, [n for n in names if n != "lat_margin_m"])
        check_fields(self, nonnegative, ("lat_margin_m",))
        if self.brake_max_mps2 < self.brake_min_mps2:
            raise ValueError(
                "RSSParams.brake_max_mps2 must be >= brake_min_mps2 "
                f"({self.brake_min_mps2!r}), got {self.brake_max_mps2!r}"
            )


DEFAULT_RSS_PARAMS = RSSParams()


class RSSState(NamedTuple):
    """Per-obstacle RSS check (all distances in metres)."""

    gap_x_m: np.ndarray | float
    gap_y_m: np.ndarray | float
    sigma_x_m: np.ndarray | float
    sigma_y_m: np.ndarray | float
    lon_unsafe: np.ndarray | bool
    lat_unsafe: np.ndarray | bool
    violation: np.ndarray | bool


def _out(arr: np.ndarray, *inputs):
    """Float (or bool) for all-scalar inputs, else an ndarray of the inputs' broadcast shape."""
    return _outs((arr,), inputs)[0]


def _outs(arrays: tuple[np.ndarray, ...], inputs: tuple) -> tuple:
    """:func:`_out` of each of ``arrays`` (fresh results: one of the right shape is returned
    as it is, not copied)."""
    return shaped_like(arrays, inputs)


def _lon(v_rear: np.ndarray, v_front: np.ndarray, p: RSSParams) -> np.ndarray:
    rho, a = p.response_time_s, p.accel_max_mps2
    v_rho = v_rear + rho * a
    d = (
        v_rear * rho
        + 0.5 * a * rho**2
        + v_rho**2 / (2.0 * p.brake_min_mps2)
        - v_front**2 / (2.0 * p.brake_max_mps2)
    )
    return np.maximum(d, 0.0)


def _g_lat(u: np.ndarray, p: RSSParams) -> np.ndarray:
    rho, a = p.response_time_s, p.lat_accel_max_mps2
    u_rho = np.maximum(u + rho * a, 0.0)
    return u * rho + 0.5 * a * rho**2 + u_rho**2 / (2.0 * p.lat_brake_min_mps2)


def _lat(u1: np.ndarray, u2: np.ndarray, p: RSSParams) -> np.ndarray:
    return p.lat_margin_m + np.maximum(_g_lat(u1, p) + _g_lat(u2, p), 0.0)


def longitudinal_safe_distance(v_rear_mps, v_front_mps, params: RSSParams = DEFAULT_RSS_PARAMS):
    """RSS same-direction minimum gap [m] between a rear car and a front car (paper's sigma_x).

    Args:
        v_rear_mps: longitudinal speed of the rear car [m/s], >= 0.
        v_front_mps: longitudinal speed of the front car [m/s], >= 0.
        params: RSS dynamics (rear uses rho, accel_max, brake_min; front uses brake_max).
    """
    vr = nonnegative("v_rear_mps", v_rear_mps, array=True)
    vf = nonnegative("v_front_mps", v_front_mps, array=True)
    return _out(_lon(vr, vf, params), v_rear_mps, v_front_mps)


def lateral_safe_distance(u1_mps, u2_mps, params: RSSParams = DEFAULT_RSS_PARAMS):
    """RSS minimum lateral gap [m] (paper's sigma_y, corrected): ``mu + [g(u1) + g(u2)]_+``.

    Args:
        u1_mps, u2_mps: each car's lateral speed towards the other car [m/s]; negative means
            moving apart. Any finite value.
        params: RSS dynamics (rho, lat_accel_max, lat_brake_min, lat_margin).
    """
    u1 = finite("u1_mps", u1_mps, array=True)
    u2 = finite("u2_mps", u2_mps, array=True)
    return _out(_lat(u1, u2, params), u1_mps, u2_mps)


def _side_aware(ex, evx, ey, evy, ox, ovx, oy, ovy, p):
    ahead = ox >= ex
    v_rear = np.where(ahead, evx, ovx)
    v_front = np.where(ahead, ovx, evx)
    sigma_x = _lon(v_rear, v_front, p)
    # Y positive left. Obstacle on the left: ego approaches with +ego_vy, obstacle with -ob_vy.
    lat_if_left = _lat(evy, -ovy, p)
    lat_if_right = _lat(-evy, ovy, p)
    dy = oy - ey
    sigma_y = np.where(
        dy > 0, lat_if_left, np.where(dy < 0, lat_if_right, np.maximum(lat_if_left, lat_if_right))
    )
    return sigma_x, sigma_y


def safe_distances(
    ego_x_m,
    ego_vx_mps,
    ego_y_m,
    ego_vy_mps,
    ob_x_m,
    ob_vx_mps,
    ob_y_m,
    ob_vy_mps,
    params: RSSParams = DEFAULT_RSS_PARAMS,
):
    """Side-aware RSS safe gaps ``(sigma_x_m, sigma_y_m)`` [m], vectorised over obstacles.

    Positions are Frenet (X along the road, Y positive left) [m]; ``*_vx_mps`` are longitudinal
    speeds (>= 0) and ``*_vy_mps`` lateral velocities (positive left) [m/s]. See the module
    docstring for which car is "rear" and how lateral speeds towards each other are formed.
    """
    args = _check_kinematics(
        ego_x_m, ego_vx_mps, ego_y_m, ego_vy_mps, ob_x_m, ob_vx_mps, ob_y_m, ob_vy_mps
    )
    return _outs(_side_aware(*args, params), args)


def _check_kinematics(ex, evx, ey, evy, ox, ovx, oy, ovy):
    return (
        finite("ego_x_m", ex, array=True),
        nonnegative("ego_vx_mps", evx, array=True),
        finite("ego_y_m", ey, array=True),
        finite("ego_vy_mps", evy, array=True),
        finite("ob_x_m", ox, array=True),
        nonnegative("ob_vx_mps", ovx, array=True),
        finite("ob_y_m", oy, array=True),
        finite("ob_vy_mps", ovy, array=True),
    )


def rss_state(
    ego_x_m,
    ego_vx_mps,
    ego_y_m,
    ego_vy_mps,
    ob_x_m,
    ob_vx_mps,
    ob_y_m,
    ob_vy_mps,
    *,
    ego_length_m,
    ego_width_m,
    ob_length_m,
    ob_width_m,
    params: RSSParams = DEFAULT_RSS_PARAMS,
) -> RSSState:
    """Per-obstacle RSS state: gaps, safe distances, unsafe flags and ``violation`` (see module).

    Arguments as in :func:`safe_distances`; positions are vehicle centres, lengths and widths
    in metres (>= 0). A violation needs both the longitudinal and the lateral gap to be unsafe.
    One ego (floats) against 1-D float64 arrays of obstacles runs the compiled kernel
    (:mod:`oapp_sumo.core.kernels`) where built: the same floats.
    """
    fast = kernels.compiled
    if fast is not None:
        ego = (ego_x_m, ego_vx_mps, ego_y_m, ego_vy_mps, ego_length_m, ego_width_m)
        obs = (ob_x_m, ob_vx_mps, ob_y_m, ob_vy_mps, ob_length_m, ob_width_m)
        if all(type(v) is float for v in ego) and all(
            type(a) is np.ndarray and a.dtype == np.float64 and a.ndim == 1 for a in obs
        ):
            n = obs[0].shape[0]
            if n and all(a.shape[0] == n for a in obs):
                out = np.empty((7, n))
                if fast.rss_state(out, np.stack(obs), *ego, _kernel_constants(params)):
                    flags = out[4:] != 0.0
                    return RSSState(out[0], out[1], out[2], out[3], flags[0], flags[1], flags[2])
    ex, evx, ey, evy, ox, ovx, oy, ovy = _check_kinematics(
        ego_x_m, ego_vx_mps, ego_y_m, ego_vy_mps, ob_x_m, ob_vx_mps, ob_y_m, ob_vy_mps
    )
    le = nonnegative("ego_length_m", ego_length_m, array=True)
    we = nonnegative("ego_width_m", ego_width_m, array=True)
    lo = nonnegative("ob_length_m", ob_length_m, array=True)
    wo = nonnegative("ob_width_m", ob_width_m, array=True)
    sigma_x, sigma_y = _side_aware(ex, evx, ey, evy, ox, ovx, oy, ovy, params)
    gap_x = np.maximum(np.abs(ox - ex) - 0.5 * (le + lo), 0.0)
    gap_y = np.maximum(np.abs(oy - ey) - 0.5 * (we + wo), 0.0)
    lon_unsafe = gap_x <= sigma_x
    lat_unsafe = gap_y <= sigma_y
    checked = (ex, evx, ey, evy, ox, ovx, oy, ovy, le, we, lo, wo)  # the inputs' shapes
    results = (gap_x, gap_y, sigma_x, sigma_y, lon_unsafe, lat_unsafe, lon_unsafe & lat_unsafe)
    return RSSState(*_outs(results, checked))


@functools.lru_cache(maxsize=16)
def _kernel_constants(p: RSSParams) -> np.ndarray:
    """The constants of _lon and _g_lat as they compute them, in the order of ``_kernels.c``
    (its enum R_...)."""
    rho, a, a_lat = p.response_time_s, p.accel_max_mps2, p.lat_accel_max_mps2
    row = np.array(
        [
            rho,
            rho * a,
            0.5 * a * rho**2,
            2.0 * p.brake_min_mps2,
            2.0 * p.brake_max_mps2,
            rho * a_lat,
            0.5 * a_lat * rho**2,
            2.0 * p.lat_brake_min_mps2,
            p.lat_margin_m,
        ]
    )
    row.setflags(write=False)
    return row


def max_safe_speed(gap_m, v_front_mps, params: RSSParams = DEFAULT_RSS_PARAMS):
    """The largest rear speed [m/s] whose RSS longitudinal distance fits in ``gap_m`` [m].

    Solves ``d_lon(v, v_front) = gap`` for v >= 0, with d_lon the same-direction safe
    distance of :func:`longitudinal_safe_distance` (rear car: response time rho, worst
    acceleration a, then braking b_min; front car braking b_max)::

        v^2 / (2 b_min) + v (rho + rho a / b_min) + c = 0,
        c = a rho^2 / 2 + (rho a)^2 / (2 b_min) - v_front^2 / (2 b_max) - gap.

    0 where even a standing rear car is too close. Scalars give a float, arrays an array.
    """
    gap = finite("gap_m", gap_m, array=True)
    vf = nonnegative("v_front_mps", v_front_mps, array=True)
    rho, a, b = params.response_time_s, params.accel_max_mps2, params.brake_min_mps2
    qa = 1.0 / (2.0 * b)
    qb = rho + rho * a / b
    qc = 0.5 * a * rho**2 + (rho * a) ** 2 / (2.0 * b) - vf**2 / (2.0 * params.brake_max_mps2) - gap
    disc = np.maximum(qb * qb - 4.0 * qa * qc, 0.0)
    v = np.where(qc >= 0.0, 0.0, (-qb + np.sqrt(disc)) / (2.0 * qa))
    return _out(np.maximum(v, 0.0), gap_m, v_front_mps)
