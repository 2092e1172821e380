"""Path- and speed-tracking controller for the ego's dynamic bicycle model.

Lateral control: LQR on the path-error dynamics of the linear bicycle
-------------------------------------------------------------------------
Why LQR. At 30 m/s the car's lateral response is governed by tyre slip and yaw inertia,
not geometry: a kinematic law (pure pursuit, the original Stanley) ignores the sideslip and
the lag of the yaw response, and only stays well damped with a long look-ahead or low gains,
which also low-pass filters the planner's path. That would hide exactly what this project
compares: the PF planners' sway must reach the car as the steering, yaw and sideslip it
really causes. A state-feedback law designed on the same single-track model that
:mod:`oapp_sumo.core.dynamics` integrates uses all four error states, is well damped at any
speed through gain scheduling, needs no look-ahead distance in its feedback, and follows
the path as closely as the steering limits allow (about 0.7 Hz bandwidth at 30 m/s with
the defaults: a ±0.5 m sway at 0.5 Hz reaches the car at ~90 % of its amplitude). MPC
would handle the limits explicitly, but costs a QP per call (milliseconds, not
microseconds) for little gain within the ±10° the paper allows.

Error states, with the CoG's signed distance e₁ from the path (left +) and the heading error
e₂ = ψ − ψ_path (the standard lateral-error model of the linear bicycle, per-axle cornering
stiffnesses C_f, C_r, speed v_x)::

    d/dt [e₁, ė₁, e₂, ė₂]ᵀ = A(v_x) [e₁, ė₁, e₂, ė₂]ᵀ + B₁ δ + B₂ ψ̇_path

    A = [[0, 1,       0,      0      ],
         [0, −c₁/v_x, c₁,     −c₂/v_x],
         [0, 0,       0,      1      ],
         [0, −c₃/v_x, c₃,     −c₄/v_x]]
    c₁ = (C_f + C_r)/m,   c₂ = (C_f l_f − C_r l_r)/m,
    c₃ = (C_f l_f − C_r l_r)/I_z,   c₄ = (C_f l_f² + C_r l_r²)/I_z
    B₁ = [0, C_f/m, 0, C_f l_f/I_z]ᵀ

The law is δ = −K(v_x)·[e₁, ė₁, e₂, ė₂]ᵀ + δ_ff with K the continuous-time LQR gain for
weights Q = diag(q₁, q₂, q₃, q₄) and R = r_δ, computed on a speed grid at construction and
interpolated linearly in v_x. The feedforward cancels the steady-state error on a constant
curvature κ (read ``preview_time_s`` ahead along the path to make up for the steering lag)::

    δ_ff = κ (L + K_us v_x²) + K₃ κ (−l_r + l_f m v_x² / (C_r L))

(the second term is K₃ times the steady-state heading error, i.e. minus the car's
steady-state sideslip on that curve).

Steering limits: the command is first limited to ±``steer_rate_max_rps``·dt around the
previous command, then to ±``steer_max_rad`` (the paper's hard bound, 10°). The default rate
limit, 30°/s at the road wheels (about 450°/s at the steering wheel for a 15:1 ratio),
is in the range of electric power-steering actuators and of a brisk evasive manoeuvre by a
driver: a full 0 → 10° swing takes a third of a second, so the limit never shapes a normal
lane change but rules out physically impossible steering steps.

Longitudinal control: PI on the speed error, with an optional acceleration feedforward,
clipped to [−``brake_max_mps2``, ``accel_max_mps2``]. Anti-windup by conditional
integration: the integrator is frozen while the output is saturated in the direction the
error pushes, and while |error| ≥ ``speed_integral_band_mps`` (it is there to remove small
steady errors such as cornering drag, not to drive large speed changes).

The controller is stateful (last steering command, speed integrator); :meth:`reset` clears
it. All per-call work is scalar math plus a few numpy operations over the M waypoints.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from . import kernels
from .checks import check_fields, finite, in_range, nonnegative, positive
from .dynamics import BicycleInput, BicycleParams, BicycleState
from .frames import wrap_angle_rad as _wrap

__all__ = [
    "ControllerParams",
    "TrackingController",
    "TrackingDiagnostics",
    "lateral_error_model",
    "lqr_gain",
]


@dataclass(frozen=True)
class ControllerParams:
    """Tuning of :class:`TrackingController`; units in the names."""

    steer_max_rad: float = math.radians(10.0)
    """Hard limit on the front-wheel steering angle, ± [rad] (the paper's 10°)."""
    steer_rate_max_rps: float = math.radians(30.0)
    """Limit on the front-wheel steering rate [rad/s]."""
    lqr_q_cross_track_1pm2: float = 0.1
    """LQR weight on e₁ [1/m²]."""
    lqr_q_cross_track_rate_s2pm2: float = 0.0
    """LQR weight on ė₁ [s²/m²] (may be 0)."""
    lqr_q_heading_1prad2: float = 30.0
    """LQR weight on e₂ [1/rad²]."""
    lqr_q_heading_rate_s2prad2: float = 0.0
    """LQR weight on ė₂ [s²/rad²] (may be 0)."""
    lqr_r_steer_1prad2: float = 100.0
    """LQR weight on δ [1/rad²]."""
    preview_time_s: float = 0.2
    """Curvature feedforward is read v_x · preview_time_s ahead of the CoG [s] (may be 0)."""
    schedule_min_speed_mps: float = 2.0
    """Lowest speed of the gain schedule [m/s]; slower uses these gains."""
    schedule_max_speed_mps: float = 60.0
    """Highest speed of the gain schedule [m/s]; faster uses these gains."""
    schedule_step_mps: float = 0.5
    """Spacing of the gain schedule [m/s]."""
    speed_kp_1ps: float = 2.0
    """Proportional gain of the speed loop [(m/s²)/(m/s) = 1/s] (time constant 0.5 s)."""
    speed_ki_1ps2: float = 0.5
    """Integral gain of the speed loop [1/s²] (may be 0)."""
    speed_integral_band_mps: float = 1.0
    """The integrator only runs while |speed error| is below this [m/s]: it removes small
    steady errors (cornering drag) without winding up during large speed changes."""
    accel_max_mps2: float = 3.5
    """Largest commanded acceleration [m/s²]."""
    brake_max_mps2: float = 8.0
    """Largest commanded deceleration, as a positive number [m/s²]."""

    def __post_init__(self) -> None:
        may_be_zero = {
            "lqr_q_cross_track_rate_s2pm2",
            "lqr_q_heading_rate_s2prad2",
            "preview_time_s",
            "speed_ki_1ps2",
        }
        names = [f.name for f in fields(self)]
        check_fields(self, positive, [n for n in names if n not in may_be_zero])
        check_fields(self, nonnegative, sorted(may_be_zero))
        if self.steer_max_rad >= 0.5 * math.pi:
            raise ValueError(f"steer_max_rad must be < pi/2, got {self.steer_max_rad!r}")
        if self.schedule_max_speed_mps <= self.schedule_min_speed_mps:
            raise ValueError(
                f"schedule_max_speed_mps={self.schedule_max_speed_mps!r} must be > "
                f"schedule_min_speed_mps={self.schedule_min_speed_mps!r}"
            )


@dataclass(frozen=True)
class TrackingDiagnostics:
    """What the last :meth:`TrackingController.command` computed."""

    cross_track_error_m: float
    """e₁: signed distance of the CoG from the path, left of the path positive [m]."""
    heading_error_rad: float
    """e₂: yaw minus the path heading at the CoG's projection, wrapped [rad]."""
    path_curvature_1pm: float
    """Path curvature used for the feedforward [1/m]."""
    nearest_index: int
    """Index of the path segment (waypoint i → i+1) the CoG projects onto."""
    steer_request_rad: float
    """Steering the control law asked for, before the limits [rad]."""
    steer_rad: float
    """Steering commanded, after the rate and magnitude limits [rad]."""
    steer_saturated: bool
    """True when the ±steer_max_rad limit cut the command."""
    steer_rate_limited: bool
    """True when the rate limit cut the command."""
    speed_error_mps: float
    """Speed reference minus v_x [m/s]."""
    accel_request_mps2: float
    """Acceleration the speed loop asked for, before the limits [m/s²]."""
    accel_mps2: float
    """Acceleration commanded [m/s²]."""
    accel_saturated: bool
    """True when the accel/brake limits cut the command."""


def lateral_error_model(
    vehicle: BicycleParams, vx_mps: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B₁, B₂) of the linear bicycle's path-error dynamics at speed v_x [m/s].

    State [e₁ (m), ė₁ (m/s), e₂ (rad), ė₂ (rad/s)], inputs δ (B₁, (4, 1)) and the path's
    heading rate ψ̇_path (B₂, (4, 1)); see the module docstring.
    """
    positive("vx_mps", vx_mps)
    m = vehicle.mass_kg
    iz = vehicle.yaw_inertia_kgm2
    lf = vehicle.lf_m
    lr = vehicle.lr_m
    cf = vehicle.cornering_stiffness_front_n_per_rad
    cr = vehicle.cornering_stiffness_rear_n_per_rad
    v = vx_mps
    a = np.array(
        [
            [0.0, 1.0, 0.0, 0.0],
            [0.0, -(cf + cr) / (m * v), (cf + cr) / m, (cr * lr - cf * lf) / (m * v)],
            [0.0, 0.0, 0.0, 1.0],
            [
                0.0,
                (cr * lr - cf * lf) / (iz * v),
                (cf * lf - cr * lr) / iz,
                -(cf * lf**2 + cr * lr**2) / (iz * v),
            ],
        ]
    )
    b1 = np.array([[0.0], [cf / m], [0.0], [cf * lf / iz]])
    b2 = np.array(
        [[0.0], [(cr * lr - cf * lf) / (m * v) - v], [0.0], [-(cf * lf**2 + cr * lr**2) / (iz * v)]]
    )
    return a, b1, b2


def lqr_gain(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Continuous-time LQR gain K = R⁻¹BᵀP (u = −Kx) for ẋ = Ax + Bu.

    P solves the algebraic Riccati equation AᵀP + PA − PBR⁻¹BᵀP + Q = 0; it is obtained
    from the stable invariant subspace of the Hamiltonian matrix [[A, −BR⁻¹Bᵀ], [−Q, −Aᵀ]].
    Raises ValueError when no stabilising solution exists.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    q = np.asarray(q, dtype=float)
    r = np.atleast_2d(np.asarray(r, dtype=float))
    n = a.shape[0]
    r_inv = np.linalg.inv(r)
    ham = np.block([[a, -b @ r_inv @ b.T], [-q, -a.T]])
    eigval, eigvec = np.linalg.eig(ham)
    stable = eigval.real < 0.0
    if int(np.count_nonzero(stable)) != n:
        raise ValueError("no stabilising LQR solution (Hamiltonian has imaginary-axis eigenvalues)")
    u = eigvec[:, stable]
    p = np.real(u[n:] @ np.linalg.inv(u[:n]))
    p = 0.5 * (p + p.T)
    return r_inv @ b.T @ p


class TrackingController:
    """Tracks a local path (world-frame waypoints with headings) and a speed reference.

    Parameters
    ----------
    params:
        Controller tuning.
    vehicle:
        The single-track model's parameters; the LQR gains are designed on them (linear
        tyres) for a grid of speeds.
    """

    def __init__(self, params: ControllerParams, vehicle: BicycleParams) -> None:
        self._params = params
        self._vehicle = vehicle
        q = np.diag(
            [
                params.lqr_q_cross_track_1pm2,
                params.lqr_q_cross_track_rate_s2pm2,
                params.lqr_q_heading_1prad2,
                params.lqr_q_heading_rate_s2prad2,
            ]
        )
        r = np.array([[params.lqr_r_steer_1prad2]])
        n = math.floor(
            (params.schedule_max_speed_mps - params.schedule_min_speed_mps)
            / params.schedule_step_mps
            + 1e-9
        )
        speeds = params.schedule_min_speed_mps + params.schedule_step_mps * np.arange(n + 1)
        if speeds[-1] < params.schedule_max_speed_mps - 1e-9:
            speeds = np.append(speeds, params.schedule_max_speed_mps)
        gains = []
        for v in speeds:
            a, b1, _ = lateral_error_model(vehicle, float(v))
            gains.append(lqr_gain(a, b1, q, r)[0])
        self._speeds = speeds
        self._gains = np.array(gains)
        self._speed_list = speeds.tolist()
        self._gain_rows = [tuple(g) for g in self._gains.tolist()]
        m = vehicle.mass_kg
        self._ff_k_us = vehicle.understeer_gradient_rad_per_mps2
        self._ff_sideslip = (
            m * vehicle.lf_m / (vehicle.cornering_stiffness_rear_n_per_rad * vehicle.wheelbase_m)
        )
        self._steer = 0.0
        self._integral = 0.0
        self._diag: TrackingDiagnostics | None = None
        self.reset()

    @property
    def params(self) -> ControllerParams:
        return self._params

    @property
    def vehicle(self) -> BicycleParams:
        return self._vehicle

    @property
    def steer_rad(self) -> float:
        """The last steering command [rad] (the rate limit's reference)."""
        return self._steer

    @property
    def diagnostics(self) -> TrackingDiagnostics:
        """Diagnostics of the last :meth:`command` (zeros after :meth:`reset`)."""
        return self._diag

    def gain_at(self, vx_mps: float) -> tuple[float, float, float, float]:
        """The scheduled LQR gain (K₁ [rad/m], K₂ [rad·s/m], K₃ [-], K₄ [s]) at v_x [m/s]."""
        speeds = self._speed_list
        if vx_mps <= speeds[0]:
            return self._gain_rows[0]
        if vx_mps >= speeds[-1]:
            return self._gain_rows[-1]
        i = int((vx_mps - speeds[0]) / self._params.schedule_step_mps)
        i = min(max(i, 0), len(speeds) - 2)
        if vx_mps < speeds[i]:
            i -= 1
        elif vx_mps > speeds[i + 1]:
            i += 1
        u = (vx_mps - speeds[i]) / (speeds[i + 1] - speeds[i])
        g0 = self._gain_rows[i]
        g1 = self._gain_rows[i + 1]
        return (
            g0[0] + u * (g1[0] - g0[0]),
            g0[1] + u * (g1[1] - g0[1]),
            g0[2] + u * (g1[2] - g0[2]),
            g0[3] + u * (g1[3] - g0[3]),
        )

    def reset(self, steer_rad: float = 0.0) -> None:
        """Forget the controller's memory; the next rate limit starts from ``steer_rad``."""
        limit = self._params.steer_max_rad
        in_range("steer_rad", steer_rad, -limit, limit)
        self._steer = float(steer_rad)
        self._integral = 0.0
        self._diag = TrackingDiagnostics(
            cross_track_error_m=0.0,
            heading_error_rad=0.0,
            path_curvature_1pm=0.0,
            nearest_index=0,
            steer_request_rad=self._steer,
            steer_rad=self._steer,
            steer_saturated=False,
            steer_rate_limited=False,
            speed_error_mps=0.0,
            accel_request_mps2=0.0,
            accel_mps2=0.0,
            accel_saturated=False,
        )

    def command(
        self,
        state: BicycleState,
        path_xy: np.ndarray,
        path_yaw_rad: np.ndarray,
        speed_ref_mps: float,
        dt_s: float,
        *,
        accel_ff_mps2: float = 0.0,
    ) -> BicycleInput:
        """Steering and acceleration for the next ``dt_s`` [s].

        ``path_xy`` (M, 2) [m] are world-frame waypoints (M ≥ 2, in driving order,
        consecutive points distinct), ``path_yaw_rad`` (M,) their headings [rad, CCW from
        +x]. The CoG is projected onto the polyline (the first and last segments extend
        beyond the ends). ``accel_ff_mps2`` [m/s²] is added to the speed loop's output
        before the limits (e.g. the planner's desired acceleration).
        """
        p = self._params
        positive("dt_s", dt_s)
        nonnegative("speed_ref_mps", speed_ref_mps)
        finite("accel_ff_mps2", accel_ff_mps2)
        pts = np.asarray(path_xy, dtype=float)
        yaws = np.asarray(path_yaw_rad, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 2:
            raise ValueError(f"path_xy must have shape (M, 2) with M >= 2, got {pts.shape}")
        if yaws.shape != (pts.shape[0],):
            raise ValueError(f"path_yaw_rad must have shape ({pts.shape[0]},), got {yaws.shape}")

        px = state.x_m
        py = state.y_m
        vx = state.vx_mps
        vy = state.vy_mps
        yaw = state.yaw_rad

        # --- projection of the CoG onto the path polyline, and the segment a preview ahead
        preview = vx * p.preview_time_s
        fast = kernels.compiled
        if fast is None:
            proj = _project_reference(pts, yaws, px, py, preview)
        else:
            proj = fast.path_projection(
                np.ascontiguousarray(pts), np.ascontiguousarray(yaws), px, py, preview
            )
        if proj is None:
            raise ValueError(
                "path_xy and path_yaw_rad must be finite, with distinct consecutive waypoints"
            )
        i, ti, seg_len, sxi, syi, rxi, ryi, j, len_j = proj
        e1 = (sxi * ryi - syi * rxi) / seg_len
        y0 = float(yaws[i])
        dyaw = _wrap(float(yaws[i + 1]) - y0)
        path_heading = y0 + min(max(ti, 0.0), 1.0) * dyaw
        e2 = _wrap(yaw - path_heading)
        # curvature a preview distance ahead (piecewise constant per segment)
        curvature = dyaw / seg_len
        if j >= 0:
            curvature = _wrap(float(yaws[j + 1]) - float(yaws[j])) / len_j

        # --- lateral control law
        c2 = math.cos(e2)
        s2 = math.sin(e2)
        local_curv = dyaw / seg_len
        s_dot = (vx * c2 - vy * s2) / max(1.0 - local_curv * e1, 0.1)
        e1_dot = vy * c2 + vx * s2
        e2_dot = state.yaw_rate_rps - local_curv * s_dot
        k1, k2, k3, k4 = self.gain_at(vx)
        veh = self._vehicle
        v2 = vx * vx
        steer_ff = curvature * (veh.wheelbase_m + self._ff_k_us * v2) + k3 * curvature * (
            -veh.lr_m + self._ff_sideslip * v2
        )
        request = -(k1 * e1 + k2 * e1_dot + k3 * e2 + k4 * e2_dot) + steer_ff

        step_max = p.steer_rate_max_rps * dt_s
        lo = self._steer - step_max
        hi = self._steer + step_max
        rate_limited = request < lo or request > hi
        steer = min(max(request, lo), hi)
        saturated = abs(steer) > p.steer_max_rad
        steer = min(max(steer, -p.steer_max_rad), p.steer_max_rad)
        self._steer = steer

        # --- longitudinal control law
        speed_err = speed_ref_mps - vx
        accel_req = p.speed_kp_1ps * speed_err + p.speed_ki_1ps2 * self._integral + accel_ff_mps2
        accel = min(max(accel_req, -p.brake_max_mps2), p.accel_max_mps2)
        accel_sat = accel != accel_req
        if abs(speed_err) < p.speed_integral_band_mps and (
            not accel_sat or (accel_req > accel) != (speed_err > 0.0)
        ):
            self._integral += speed_err * dt_s

        self._diag = TrackingDiagnostics(
            cross_track_error_m=e1,
            heading_error_rad=e2,
            path_curvature_1pm=curvature,
            nearest_index=i,
            steer_request_rad=request,
            steer_rad=steer,
            steer_saturated=saturated,
            steer_rate_limited=rate_limited,
            speed_error_mps=speed_err,
            accel_request_mps2=accel_req,
            accel_mps2=accel,
            accel_saturated=accel_sat,
        )
        return BicycleInput(steer, accel)


def _project_reference(
    pts: np.ndarray, yaws: np.ndarray, px: float, py: float, preview: float
) -> tuple | None:
    """The CoG (px, py) [m] onto the polyline ``pts`` (M, 2) (its first and last segments
    extended) and the segment ``preview`` [m] ahead: (i, t, seg_len, sx, sy, rx, ry, j,
    len_j) as ``_kernels.path_projection`` gives it (j = -1: none); None if a value is not
    finite or two consecutive points coincide."""
    xs = pts[:, 0]
    ys = pts[:, 1]
    sx = xs[1:] - xs[:-1]
    sy = ys[1:] - ys[:-1]
    seg_len2 = sx * sx + sy * sy
    total = float(seg_len2.sum()) + float(yaws.sum())
    if not math.isfinite(total) or not float(seg_len2.min()) > 0.0:
        return None
    wx = px - xs[:-1]
    wy = py - ys[:-1]
    t = (wx * sx + wy * sy) / seg_len2
    # Clip to the segments, except beyond the path's two ends.
    t_clip = np.minimum(np.maximum(t, 0.0), 1.0)
    n_seg = t.shape[0]
    t_clip[0] = min(float(t[0]), 1.0) if n_seg > 1 else float(t[0])
    if n_seg > 1:
        t_clip[-1] = max(float(t[-1]), 0.0)
    rx = wx - t_clip * sx
    ry = wy - t_clip * sy
    i = int(np.argmin(rx * rx + ry * ry))
    ti = float(t_clip[i])
    seg_len = math.sqrt(float(seg_len2[i]))
    remaining = preview - (1.0 - ti) * seg_len
    j, len_j = -1, 0.0
    if remaining > 0.0 and i + 1 < n_seg:
        lengths = np.sqrt(seg_len2[i + 1 :])
        k = int(np.searchsorted(np.cumsum(lengths), remaining))
        k = min(k, lengths.shape[0] - 1)
        j, len_j = i + 1 + k, float(lengths[k])
    return i, ti, seg_len, float(sx[i]), float(sy[i]), float(rx[i]), float(ry[i]), j, len_j
