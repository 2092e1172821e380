"""Dynamic bicycle (single-track) model of the ego car, integrated with RK4.

State and frames
----------------
:class:`BicycleState` holds the centre of gravity (CoG) position ``x_m, y_m`` in the world
frame [m], the yaw ``yaw_rad`` (counter-clockwise from +x) [rad], the body-frame velocities
``vx_mps`` (forward) and ``vy_mps`` (left) [m/s] and the yaw rate ``yaw_rate_rps`` [rad/s].
Inputs (:class:`BicycleInput`): front-wheel steering angle δ ``steer_rad`` [rad, left +] and
the longitudinal acceleration ``accel_mps2`` [m/s²] that the powertrain and brakes impose
along the body x axis (force / mass). Both are held constant over one call of :func:`step`
(zero-order hold).

Equations (dynamic model; m mass, I_z yaw inertia, l_f / l_r CoG to front / rear axle,
C_f / C_r cornering stiffness per axle, v_x, v_y, r = vx, vy, yaw rate, ψ = yaw)::

    (1) α_f = δ − atan((v_y + l_f r) / v_x)          front slip angle
    (2) α_r =   − atan((v_y − l_r r) / v_x)          rear slip angle
    (3) F_yf = C_f α_f,  F_yr = C_r α_r               linear tyres
    (3') F_y = μ F_z tanh(C α / (μ F_z))              saturated tyres, per axle
    (4) dv_x/dt = a + r v_y − F_yf sin δ / m
    (5) dv_y/dt = −r v_x + (F_yf cos δ + F_yr) / m
    (6) dr/dt   = (l_f F_yf cos δ − l_r F_yr) / I_z
    (7) dx/dt = v_x cos ψ − v_y sin ψ,   dy/dt = v_x sin ψ + v_y cos ψ,   dψ/dt = r

F_z is the static axle load: F_zf = m g l_r / L, F_zr = m g l_f / L, L = l_f + l_r. The
saturated model (3') has the linear model's slope C at small slip and never exceeds μ F_z
(a smooth stand-in for the Fiala/brush limit; no load transfer, no combined slip).

For small angles and constant v_x, (1)–(6) with linear tyres give the textbook steady-state
yaw-rate gain r/δ = v_x / (L + K v_x²) with the understeer gradient
K = (m / L)(l_r / C_f − l_f / C_r) [rad/(m/s²)] (K > 0: understeer).

Low speed
---------
(1)–(2) are singular at v_x = 0 and the lateral dynamics become stiff (time constant
m v_x / (C_f + C_r)). Below ``kinematic_below_mps`` the model blends into a kinematic
bicycle: with v_lo = ``kinematic_below_mps`` / 2 and the weight
w = smoothstep((v_x − v_lo) / (kinematic_below_mps − v_lo)) ∈ [0, 1], the state derivative is
w · f_dynamic + (1 − w) · f_kinematic, where f_kinematic has dv_x/dt = a, the same (7), and
v_y, r relaxing to the no-slip values of the kinematic bicycle::

    (8) v_y,kin = v_x l_r tan δ / L,   r_kin = v_x tan δ / L
    (9) dv_y/dt = (v_y,kin − v_y) / τ_y,   dr/dt = (r_kin − r) / τ_r

with τ_y = m v_lo / (C_f + C_r) and τ_r = I_z v_lo / (C_f l_f² + C_r l_r²), the dynamic
model's own lateral time constants at v_lo. Below v_lo the model is purely kinematic, above
``kinematic_below_mps`` purely dynamic; the blend is C¹ in v_x. In the dynamic part the
slip-angle denominators are floored at v_lo. ``BicycleParams`` rejects a ``substep_s`` too
long for RK4 to stay stable at these time constants.

No reversing: v_x never goes below 0. A braking car that would reach v_x = 0 inside a
sub-step stops there: the sub-step is cut at the stopping time −v_x / a of dv_x/dt = a, and
with a ≤ 0 the car stays at rest with v_y = r = 0. Below v_lo that time is exact (the model is
kinematic); from v_x ≥ v_lo it is reached only at decelerations of at least v_lo / ``substep_s``
(200 m/s² by default, far beyond any controller command), where it is a first-order stop
instead of an RK4 step through v_x = 0, which would drive the car backwards.

Integration: classic RK4 with sub-steps of ``substep_s`` inside the outer step (the last
sub-step is shorter when ``dt_s`` is not a multiple). Scalar Python floats and :mod:`math`
throughout: for a 6-state system this is far cheaper than numpy.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, fields

import numpy as np

from oapp_sumo.core import kernels
from oapp_sumo.core.checks import check_fields, finite, nonnegative, positive

__all__ = [
    "GRAVITY_MPS2",
    "BicycleInput",
    "BicycleParams",
    "BicycleState",
    "derivatives",
    "step",
]

GRAVITY_MPS2 = 9.80665
"""Standard gravity [m/s²]."""

_TYRE_MODELS = ("linear", "saturated")
_RK4_STABILITY_FRACTION = 1.5
"""substep_s may be at most this multiple of the smallest lateral time constant at v_lo
(RK4's real stability limit is about 2.79)."""


@dataclass(frozen=True)
class BicycleParams:
    """Parameters of the single-track model: a typical mid-size passenger car.

    Cornering stiffnesses are per axle (both tyres). Passenger-car tyres have a cornering
    stiffness of very roughly 0.1–0.25 of their vertical load per degree, i.e. about
    40–120 kN/rad per axle for this car's static axle loads (8.4 kN front, 6.3 kN rear).
    The defaults, 80 kN/rad front (0.17/deg) and 90 kN/rad rear (0.25/deg), with the CoG
    ahead of the mid-wheelbase (l_f < l_r), give an understeer gradient
    K = (m/L)(l_r/C_f − l_f/C_r) ≈ 3.6e-3 rad/(m/s²) ≈ 2.0 deg/g and a characteristic speed
    √(L/K) ≈ 28 m/s: a moderately understeering car, within the usual 1–4 deg/g.
    """

    mass_kg: float = 1500.0
    yaw_inertia_kgm2: float = 2500.0
    lf_m: float = 1.2
    """CoG to front axle [m]."""
    lr_m: float = 1.6
    """CoG to rear axle [m]."""
    cornering_stiffness_front_n_per_rad: float = 80_000.0
    cornering_stiffness_rear_n_per_rad: float = 90_000.0
    length_m: float = 4.5
    width_m: float = 1.8
    dist_cog_to_front_bumper_m: float = 2.2
    """CoG to the front bumper [m]: l_f plus a 1.0 m front overhang."""
    tyre_model: str = "saturated"
    """"linear" (eq. 3) or "saturated" (eq. 3', lateral force limited at μ F_z per axle)."""
    friction_mu: float = 1.0
    """Tyre-road friction coefficient [-] (dry asphalt)."""
    kinematic_below_mps: float = 2.0
    """Below this speed [m/s] the model blends into the kinematic bicycle (pure below half)."""
    substep_s: float = 0.005
    """RK4 sub-step [s]."""

    def __post_init__(self) -> None:
        names = tuple(f.name for f in fields(self) if f.name != "tyre_model")
        check_fields(self, positive, names)
        if self.tyre_model not in _TYRE_MODELS:
            raise ValueError(f"tyre_model must be one of {_TYRE_MODELS}, got {self.tyre_model!r}")
        if self.dist_cog_to_front_bumper_m < self.lf_m:
            raise ValueError(
                f"dist_cog_to_front_bumper_m={self.dist_cog_to_front_bumper_m!r} must be >= "
                f"lf_m={self.lf_m!r} (the front bumper is ahead of the front axle)"
            )
        if self.dist_cog_to_front_bumper_m >= self.length_m:
            raise ValueError(
                f"dist_cog_to_front_bumper_m={self.dist_cog_to_front_bumper_m!r} must be < "
                f"length_m={self.length_m!r}"
            )
        limit = _RK4_STABILITY_FRACTION * min(self.lateral_time_constants_s)
        if self.substep_s > limit:
            raise ValueError(
                f"substep_s={self.substep_s!r} is too long for a stable RK4 at the low-speed "
                f"lateral time constants (kinematic_below_mps={self.kinematic_below_mps!r}): "
                f"must be <= {limit:.4g} s"
            )

    @property
    def wheelbase_m(self) -> float:
        """L = l_f + l_r [m]."""
        return self.lf_m + self.lr_m

    @property
    def axle_loads_n(self) -> tuple[float, float]:
        """Static vertical loads (front, rear) [N]."""
        weight = self.mass_kg * GRAVITY_MPS2
        return weight * self.lr_m / self.wheelbase_m, weight * self.lf_m / self.wheelbase_m

    @property
    def understeer_gradient_rad_per_mps2(self) -> float:
        """K = (m/L)(l_r/C_f − l_f/C_r) [rad/(m/s²)]; > 0 means understeer."""
        return (self.mass_kg / self.wheelbase_m) * (
            self.lr_m / self.cornering_stiffness_front_n_per_rad
            - self.lf_m / self.cornering_stiffness_rear_n_per_rad
        )

    @property
    def lateral_time_constants_s(self) -> tuple[float, float]:
        """(τ_y, τ_r) [s]: the lateral-velocity and yaw-rate time constants at v_lo, eq. (9)."""
        v_lo = 0.5 * self.kinematic_below_mps
        cf = self.cornering_stiffness_front_n_per_rad
        cr = self.cornering_stiffness_rear_n_per_rad
        tau_y = self.mass_kg * v_lo / (cf + cr)
        tau_r = self.yaw_inertia_kgm2 * v_lo / (cf * self.lf_m**2 + cr * self.lr_m**2)
        return tau_y, tau_r

    def steady_state_yaw_rate_gain(self, vx_mps: float) -> float:
        """Linear-bicycle steady-state r/δ = v_x / (L + K v_x²) [1/s]."""
        return vx_mps / (self.wheelbase_m + self.understeer_gradient_rad_per_mps2 * vx_mps**2)


@dataclass(frozen=True)
class BicycleState:
    """State of the single-track model; see the module docstring for frames."""

    x_m: float
    """CoG x, world frame [m]."""
    y_m: float
    """CoG y, world frame [m]."""
    yaw_rad: float
    """Heading, counter-clockwise from +x [rad]."""
    vx_mps: float
    """Forward velocity of the CoG, body frame [m/s], >= 0."""
    vy_mps: float = 0.0
    """Leftward velocity of the CoG, body frame [m/s]."""
    yaw_rate_rps: float = 0.0
    """Yaw rate [rad/s], counter-clockwise positive."""

    def __post_init__(self) -> None:
        check_fields(self, finite, ("x_m", "y_m", "yaw_rad", "vx_mps", "vy_mps", "yaw_rate_rps"))
        if self.vx_mps < 0.0:
            raise ValueError(f"vx_mps must be >= 0 (no reversing), got {self.vx_mps!r}")

    @property
    def sideslip_rad(self) -> float:
        """Body sideslip angle β = atan2(v_y, v_x) at the CoG [rad]."""
        return math.atan2(self.vy_mps, self.vx_mps)

    @property
    def speed_mps(self) -> float:
        """Speed of the CoG, √(v_x² + v_y²) [m/s]."""
        return math.hypot(self.vx_mps, self.vy_mps)


@dataclass(frozen=True)
class BicycleInput:
    """Inputs held constant over one :func:`step`."""

    steer_rad: float = 0.0
    """Front-wheel steering angle [rad], positive = left; |δ| < π/2."""
    accel_mps2: float = 0.0
    """Longitudinal acceleration along the body x axis [m/s²] (negative = braking)."""

    def __post_init__(self) -> None:
        check_fields(self, finite, ("steer_rad", "accel_mps2"))
        if abs(self.steer_rad) >= 0.5 * math.pi:
            raise ValueError(f"steer_rad must satisfy |steer_rad| < pi/2, got {self.steer_rad!r}")


def _make_deriv(inputs: BicycleInput, params: BicycleParams):
    """Build f(ψ, v_x, v_y, r) → (ẋ, ẏ, ψ̇, v̇_x, v̇_y, ṙ) for fixed inputs (eqs. 1–9)."""
    delta = inputs.steer_rad
    accel = inputs.accel_mps2
    m = params.mass_kg
    iz = params.yaw_inertia_kgm2
    lf = params.lf_m
    lr = params.lr_m
    cf = params.cornering_stiffness_front_n_per_rad
    cr = params.cornering_stiffness_rear_n_per_rad
    wheelbase = lf + lr
    v_hi = params.kinematic_below_mps
    v_lo = 0.5 * v_hi
    inv_band = 1.0 / (v_hi - v_lo)
    tau_y, tau_r = params.lateral_time_constants_s
    inv_tau_y = 1.0 / tau_y
    inv_tau_r = 1.0 / tau_r
    sin_d = math.sin(delta)
    cos_d = math.cos(delta)
    tan_d_over_l = math.tan(delta) / wheelbase
    saturated = params.tyre_model == "saturated"
    fzf, fzr = params.axle_loads_n
    fmax_f = params.friction_mu * fzf
    fmax_r = params.friction_mu * fzr
    atan = math.atan
    tanh = math.tanh
    cos = math.cos
    sin = math.sin

    def deriv(psi: float, vx: float, vy: float, r: float):
        c = cos(psi)
        s = sin(psi)
        dx = vx * c - vy * s
        dy = vx * s + vy * c
        if vx >= v_hi:
            w = 1.0
        elif vx <= v_lo:
            w = 0.0
        else:
            u = (vx - v_lo) * inv_band
            w = u * u * (3.0 - 2.0 * u)
        if w > 0.0:
            vxe = vx if vx > v_lo else v_lo
            alpha_f = delta - atan((vy + lf * r) / vxe)
            alpha_r = -atan((vy - lr * r) / vxe)
            if saturated:
                fyf = fmax_f * tanh(cf * alpha_f / fmax_f)
                fyr = fmax_r * tanh(cr * alpha_r / fmax_r)
            else:
                fyf = cf * alpha_f
                fyr = cr * alpha_r
            dvx_d = accel + r * vy - fyf * sin_d / m
            dvy_d = -r * vx + (fyf * cos_d + fyr) / m
            dr_d = (lf * fyf * cos_d - lr * fyr) / iz
            if w == 1.0:
                return dx, dy, r, dvx_d, dvy_d, dr_d
        else:
            dvx_d = dvy_d = dr_d = 0.0
        r_kin = vx * tan_d_over_l
        dvy_k = (lr * r_kin - vy) * inv_tau_y
        dr_k = (r_kin - r) * inv_tau_r
        k = 1.0 - w
        return (
            dx,
            dy,
            r,
            w * dvx_d + k * accel,
            w * dvy_d + k * dvy_k,
            w * dr_d + k * dr_k,
        )

    return deriv


def derivatives(
    state: BicycleState, inputs: BicycleInput, params: BicycleParams
) -> tuple[float, float, float, float, float, float]:
    """Time derivative of the state: (ẋ [m/s], ẏ [m/s], ψ̇ [rad/s], v̇_x [m/s²], v̇_y [m/s²],
    ṙ [rad/s²]). Lateral acceleration at the CoG is v̇_y + v_x r."""
    f = _make_deriv(inputs, params)
    return f(state.yaw_rad, state.vx_mps, state.vy_mps, state.yaw_rate_rps)


def step(
    state: BicycleState, inputs: BicycleInput, dt_s: float, params: BicycleParams
) -> BicycleState:
    """Advance the model by ``dt_s`` [s] with inputs held constant; pure function.

    RK4 with sub-steps of ``params.substep_s``; the last sub-step is shorter when ``dt_s``
    is not a multiple. ``dt_s == 0`` returns ``state`` unchanged. The compiled kernel
    (:mod:`oapp_sumo.core.kernels`) where built, else :func:`step_reference`: the same floats.
    """
    fast = kernels.compiled
    if fast is None:
        return step_reference(state, inputs, dt_s, params)
    nonnegative("dt_s", dt_s)
    out = fast.bicycle_step(
        state.x_m,
        state.y_m,
        state.yaw_rad,
        state.vx_mps,
        state.vy_mps,
        state.yaw_rate_rps,
        inputs.steer_rad,
        inputs.accel_mps2,
        float(dt_s),
        _kernel_params(params),
    )
    if not all(math.isfinite(v) for v in out):  # diverged: the reference's error, as it says it
        return step_reference(state, inputs, dt_s, params)
    return BicycleState(*out)


@functools.lru_cache(maxsize=16)
def _kernel_params(params: BicycleParams) -> np.ndarray:
    """The model's constants in the order of ``_kernels.c`` (its enum D_...)."""
    fzf, fzr = params.axle_loads_n
    tau_y, tau_r = params.lateral_time_constants_s
    row = np.array(
        [
            params.mass_kg,
            params.yaw_inertia_kgm2,
            params.lf_m,
            params.lr_m,
            params.cornering_stiffness_front_n_per_rad,
            params.cornering_stiffness_rear_n_per_rad,
            params.kinematic_below_mps,
            tau_y,
            tau_r,
            1.0 if params.tyre_model == "saturated" else 0.0,
            params.friction_mu * fzf,
            params.friction_mu * fzr,
            params.substep_s,
        ]
    )
    row.setflags(write=False)
    return row


def step_reference(
    state: BicycleState, inputs: BicycleInput, dt_s: float, params: BicycleParams
) -> BicycleState:
    """:func:`step` in Python: the definition the compiled kernel reproduces."""
    nonnegative("dt_s", dt_s)
    f = _make_deriv(inputs, params)
    accel = inputs.accel_mps2
    h_max = params.substep_s
    x = state.x_m
    y = state.y_m
    psi = state.yaw_rad
    vx = state.vx_mps
    vy = state.vy_mps
    r = state.yaw_rate_rps
    remaining = float(dt_s)
    # Sub-steps shorter than this are absorbed into the previous one (rounding of dt_s).
    eps = 1e-9 * h_max
    while remaining > eps:
        if vx <= 0.0 and accel <= 0.0:  # at rest and not driving off: stay at rest
            vx = vy = r = 0.0
            break
        h = h_max if remaining > h_max + eps else remaining
        stops = False
        if accel < 0.0 and vx + accel * h <= 0.0:
            # Cut the sub-step at the stopping time of dv_x/dt = a (exact below v_lo, where
            # the model is kinematic; above it only at >= v_lo / substep_s of deceleration).
            h = -vx / accel
            stops = True
        k1 = f(psi, vx, vy, r)
        hh = 0.5 * h
        k2 = f(psi + hh * k1[2], vx + hh * k1[3], vy + hh * k1[4], r + hh * k1[5])
        k3 = f(psi + hh * k2[2], vx + hh * k2[3], vy + hh * k2[4], r + hh * k2[5])
        k4 = f(psi + h * k3[2], vx + h * k3[3], vy + h * k3[4], r + h * k3[5])
        h6 = h / 6.0
        x += h6 * (k1[0] + 2.0 * (k2[0] + k3[0]) + k4[0])
        y += h6 * (k1[1] + 2.0 * (k2[1] + k3[1]) + k4[1])
        psi += h6 * (k1[2] + 2.0 * (k2[2] + k3[2]) + k4[2])
        vx += h6 * (k1[3] + 2.0 * (k2[3] + k3[3]) + k4[3])
        vy += h6 * (k1[4] + 2.0 * (k2[4] + k3[4]) + k4[4])
        r += h6 * (k1[5] + 2.0 * (k2[5] + k3[5]) + k4[5])
        remaining -= h
        if stops or vx < 0.0:
            vx = vy = r = 0.0
    psi = math.pi - (math.pi - psi) % (2.0 * math.pi)
    if psi <= -math.pi:
        psi += 2.0 * math.pi
    return BicycleState(x, y, psi, vx, vy, r)
