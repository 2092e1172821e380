"""The thin SUMO adapter: the only module that imports libsumo (or traci).

It starts headless SUMO in-process (``backend="libsumo"``, the default) or, to watch a run,
``sumo-gui`` over a TraCI socket (``backend="traci"``: the same module API, so every other
method is the same code). It reads the vehicles around the ego through one context
subscription, converts SUMO's frame to ours (front-bumper position and navigation degrees
to centre position and radians counter-clockwise from +x, via :mod:`oapp_sumo.core.frames`),
places the ego with ``moveToXY`` and carries out scripted lane changes. libsumo allows one
simulation per process; :class:`SumoAdapter` refuses to start a second one.
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import shutil
import socket
import subprocess
import sys
import tempfile
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from enum import IntFlag
from typing import TYPE_CHECKING, Any

import numpy as np

from oapp_sumo.config.loader import UserError
from oapp_sumo.core import dynamics, frames
from oapp_sumo.exec.pool import no_fork_from_here

if TYPE_CHECKING:
    from types import ModuleType

FloatArray = np.ndarray


class SpeedMode(IntFlag):
    """Bits of ``vehicle.setSpeedMode``; 0 switches every SUMO check off."""

    SAFE_SPEED = 1
    MAX_ACCEL = 2
    MAX_DECEL = 4
    RIGHT_OF_WAY = 8
    RED_LIGHT = 16


@dataclass(frozen=True)
class VehicleBatch:
    """Vehicles at one instant in our frame, arrays of shape (N,).

    Attributes:
        ids: vehicle ids.
        x_m, y_m: box centre, world frame [m].
        yaw_rad: heading, counter-clockwise from +x [rad].
        speed_mps: speed along the heading [m/s].
        lat_speed_mps: SUMO's lateral speed (sublane model), positive to the left [m/s].
        length_m, width_m: dimensions [m].
    """

    ids: tuple[str, ...]
    x_m: FloatArray
    y_m: FloatArray
    yaw_rad: FloatArray
    speed_mps: FloatArray
    lat_speed_mps: FloatArray
    length_m: FloatArray
    width_m: FloatArray

    def __len__(self) -> int:
        return len(self.ids)

    def boxes(self) -> FloatArray:
        """(N, 5) ``[x_center_m, y_center_m, length_m, width_m, heading_rad]`` (read-only;
        built once, then shared by perception, the collision check and the recorders)."""
        b = self.__dict__.get("_boxes")
        if b is None:
            b = np.stack([self.x_m, self.y_m, self.length_m, self.width_m, self.yaw_rad], -1)
            b.setflags(write=False)
            object.__setattr__(self, "_boxes", b)
        return b

    def velocity_xy(self) -> tuple[FloatArray, FloatArray]:
        """World-frame velocity [m/s].

        SUMO's angle already contains the lateral motion (the heading is the lane's direction
        plus ``atan(lat_speed / speed)``), so the velocity is the whole speed
        ``hypot(speed, lat_speed)`` along the heading; rotating (speed, lat_speed) by the
        heading would count the lateral part twice.
        """
        v = np.hypot(self.speed_mps, self.lat_speed_mps)
        return v * np.cos(self.yaw_rad), v * np.sin(self.yaw_rad)


@dataclass(frozen=True)
class Collision:
    """A collision SUMO reported (one per pair and step while they overlap)."""

    collider: str
    victim: str
    kind: str


_active: SumoAdapter | None = None

#: the backends :class:`SumoAdapter` can run
BACKENDS = ("libsumo", "traci")
#: sumo-gui's one view
VIEW = "View #0"
#: sumo-gui's window (width,height in pixels; the screenshots are of its view)
GUI_WINDOW_SIZE = "1000,640"


class SumoStartError(Exception):
    """SUMO refused to start; the message holds everything it said (one reason a line)."""


@contextlib.contextmanager
def _stderr_captured() -> Iterator[Callable[[], str]]:
    """Catch what C++ code writes to file descriptor 2 inside the block; yields a function
    returning it (stripped). If fd 2 cannot be redirected, nothing is caught."""
    sys.stderr.flush()
    with tempfile.TemporaryFile() as tmp:
        try:
            saved = os.dup(2)
        except OSError:
            yield lambda: ""
            return
        text = ""
        try:
            os.dup2(tmp.fileno(), 2)
            yield lambda: text
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            text = tmp.read().decode("utf-8", "replace").strip()


def sumo_message(exc: BaseException) -> str:
    """SUMO's whole error message on one line: its lines joined by '; ', without the
    ``Error:`` prefixes and the closing ``Quitting (on error).``."""
    lines = []
    for line in str(exc).splitlines():
        line = line.strip().removeprefix("Error:").strip()
        if line and not line.startswith("Quitting") and line not in lines:
            lines.append(line)
    text = ""
    for line in lines:
        text += line if not text else (" " if text.endswith(":") else "; ") + line
    return text or type(exc).__name__


def display_problem() -> str | None:
    """Why no X display can be used (``DISPLAY`` unset or its server unreachable), or None."""
    display = os.environ.get("DISPLAY", "")
    if not display:
        return "DISPLAY is not set"
    xdpyinfo = shutil.which("xdpyinfo")
    if xdpyinfo is not None:
        try:
            ok = (
                subprocess.run(
                    [xdpyinfo], capture_output=True, timeout=10, env=os.environ.copy()
                ).returncode
                == 0
            )
        except (OSError, subprocess.TimeoutExpired):
            ok = False
        return None if ok else f"X server not reachable at DISPLAY={display}"
    return None if _x_connects(display) else f"X server not reachable at DISPLAY={display}"


def _x_connects(display: str) -> bool:
    """A socket to the X server of ``display`` (``[host]:N[.screen]``) opens."""
    host, _, rest = display.rpartition(":")
    try:
        number = int(rest.split(".")[0])
    except ValueError:
        return False
    try:
        if host in ("", "unix"):
            with socket.socket(socket.AF_UNIX) as sock:
                sock.settimeout(5)
                sock.connect(f"/tmp/.X11-unix/X{number}")
        else:
            socket.create_connection((host, 6000 + number), timeout=5).close()
    except OSError:
        return False
    return True


def preload() -> None:
    """Import libsumo now (about 0.1 s of CPU) without starting SUMO, so that the children a
    pool forks from this process have it already."""
    import libsumo  # noqa: F401


class SumoAdapter:
    """One SUMO simulation; use as a context manager.

    ``backend="libsumo"`` runs headless SUMO in this process; ``backend="traci"`` runs
    ``sumo-gui`` (started at once, closed at the end, ``gui_delay_ms`` between steps) and
    needs a display: without one the constructor raises :class:`UserError`.
    """

    def __init__(self, backend: str = "libsumo", *, gui_delay_ms: int = 0) -> None:
        if backend not in BACKENDS:
            raise ValueError(f"backend {backend!r} is not allowed; expected one of {BACKENDS}")
        if backend == "traci":
            problem = display_problem()
            if problem is not None:
                raise UserError(f"--gui needs a display ({problem})")
            import traci

            module: Any = traci
        else:
            import libsumo  # imported here so that nothing loads SUMO at import time

            module = libsumo
        self.backend = backend
        self.gui_delay_ms = int(gui_delay_ms)
        self._sumo: ModuleType = module
        self._tc: Any = module.constants
        self._vars = [
            self._tc.VAR_POSITION,
            self._tc.VAR_ANGLE,
            self._tc.VAR_SPEED,
            self._tc.VAR_SPEED_LAT,
            self._tc.VAR_LENGTH,
            self._tc.VAR_WIDTH,
        ]
        self._running = False
        self._static: dict[str, tuple[float, float]] = {}
        #: SUMO runs the sublane model (``--lateral-resolution`` > 0); read at start
        self.sublane_model = False
        self._ctx: tuple[float, str, dict] | None = None

    # -- lifecycle ----------------------------------------------------------------------
    def start(self, args: list[str]) -> None:
        """Start SUMO with command-line ``args`` (without the binary): ``sumo`` in-process
        with libsumo, ``sumo-gui`` with traci (never sumo-gui through libsumo)."""
        global _active
        if _active is not None and _active is not self:
            raise RuntimeError("libsumo runs one simulation per process; close the other first")
        # before the start: a failed one may leave SUMO half set up in this process too
        no_fork_from_here(f"{self.backend} has started a simulation in this process")
        if self.backend == "traci":
            import sumolib

            binary = sumolib.checkBinary("sumo-gui")
            gui = ["--start", "--quit-on-end", "--delay", str(self.gui_delay_ms)]
            gui += ["--window-size", GUI_WINDOW_SIZE]
            # traci prints its connection retries on stdout, which our summary line owns
            with contextlib.redirect_stdout(io.StringIO()):
                self._sumo.start([binary, *args, *gui], stdout=subprocess.DEVNULL)
        else:
            # SUMO prints the reasons of an error on the process's stderr and puts only its
            # last line in the exception: catch them, so that the error says all of it
            with _stderr_captured() as said:
                try:
                    self._sumo.start(["sumo", *args])
                except (self._sumo.TraCIException, self._sumo.FatalTraCIError) as exc:
                    failure: BaseException | None = exc
                else:
                    failure = None
            if failure is not None:
                raise SumoStartError(f"{said()}\n{failure}") from None
            if said():
                sys.stderr.write(said() + "\n")  # anything else SUMO said stays on stderr
        self._running = True
        _active = self
        self.sublane_model = float(self._sumo.simulation.getOption("lateral-resolution")) > 0

    def close(self) -> None:
        global _active
        if self._running:
            self._sumo.close()
            self._running = False
        if _active is self:
            _active = None

    def __enter__(self) -> SumoAdapter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def version(self) -> str:
        return str(self._sumo.getVersion()[1])

    # -- simulation ---------------------------------------------------------------------
    def step(self) -> float:
        """Advance one step; returns SUMO's time after it [s]. SUMO refusing its inputs while
        it runs (a ``departLane`` the edge lacks, ...) is a :class:`UserError` with its whole
        message."""
        try:
            self._sumo.simulationStep()
        except (self._sumo.TraCIException, self._sumo.FatalTraCIError) as exc:
            raise UserError(f"SUMO stopped the run: {sumo_message(exc)}") from None
        return float(self._sumo.simulation.getTime())

    def time_s(self) -> float:
        return float(self._sumo.simulation.getTime())

    def step_length_s(self) -> float:
        """The step length SUMO runs with [s] (a configuration's own, or ``--step-length``)."""
        return float(self._sumo.simulation.getDeltaT())

    def min_expected(self) -> int:
        return int(self._sumo.simulation.getMinExpectedNumber())

    def vehicle_ids(self) -> tuple[str, ...]:
        return tuple(self._sumo.vehicle.getIDList())

    def has_vehicle(self, vid: str) -> bool:
        return vid in self._sumo.vehicle.getIDList()

    def departed(self) -> tuple[str, ...]:
        """Vehicles that departed in the last step."""
        return tuple(self._sumo.simulation.getDepartedIDList())

    def depart_delay_s(self, vid: str) -> float:
        """How much later than planned SUMO let ``vid`` depart [s] (its place was taken)."""
        return float(self._sumo.vehicle.getDepartDelay(vid))

    def arrived(self) -> tuple[str, ...]:
        return tuple(self._sumo.simulation.getArrivedIDList())

    def collisions(self) -> list[Collision]:
        return [
            Collision(str(c.collider), str(c.victim), str(c.type))
            for c in self._sumo.simulation.getCollisions()
        ]

    # -- network ------------------------------------------------------------------------
    def route_lane0_shape(self, vid: str) -> FloatArray:
        """Centre line of lane 0 along the vehicle's route, (M, 2) [m].

        Long segments get extra points 1 m from their ends, so that the normal blending of
        :class:`oapp_sumo.core.frames.Centerline` at a bend is confined to 1 m of each straight.
        """
        pts: list[tuple[float, float]] = []
        for edge in self._sumo.vehicle.getRoute(vid):
            for p in self._sumo.lane.getShape(f"{edge}_0"):
                q = (float(p[0]), float(p[1]))
                if pts and math.dist(pts[-1], q) <= 1e-3:
                    continue
                if pts and math.dist(pts[-1], q) > 2.0:
                    (x0, y0), length = pts[-1], math.dist(pts[-1], q)
                    ux, uy = (q[0] - x0) / length, (q[1] - y0) / length
                    pts.append((x0 + ux, y0 + uy))
                    pts.append((q[0] - ux, q[1] - uy))
                pts.append(q)
        return np.asarray(pts, dtype=float)

    def lane_layout(self, vid: str) -> tuple[int, float]:
        """(number of lanes, width of lane 0 [m]) of the first edge of the vehicle's route."""
        edge = self._sumo.vehicle.getRoute(vid)[0]
        return int(self._sumo.edge.getLaneNumber(edge)), float(
            self._sumo.lane.getWidth(f"{edge}_0")
        )

    def route_edges(self, vid: str) -> tuple[str, ...]:
        """The vehicle's route (edge ids)."""
        return tuple(self._sumo.vehicle.getRoute(vid))

    def vehicle_class(self, vid: str) -> str:
        """SUMO's vehicle class of ``vid`` (decides which lanes it may use)."""
        return str(self._sumo.vehicle.getVehicleClass(vid))

    def lane_index(self, vid: str) -> int:
        """Index of the vehicle's lane on its edge (0 rightmost)."""
        return int(self._sumo.vehicle.getLaneIndex(vid))

    def speed_factor(self, vid: str) -> float:
        """The vehicle's speed factor (its desired speed over the lane's limit)."""
        return float(self._sumo.vehicle.getSpeedFactor(vid))

    def max_speed_mps(self, vid: str) -> float:
        """The vehicle's top speed [m/s]."""
        return float(self._sumo.vehicle.getMaxSpeed(vid))

    def speed_limit_mps(self, vid: str) -> float:
        edge = self._sumo.vehicle.getRoute(vid)[0]
        return float(self._sumo.lane.getMaxSpeed(f"{edge}_0"))

    # -- reading ------------------------------------------------------------------------
    def subscribe_around(self, ego: str, range_m: float) -> None:
        """One context subscription around the ego: the only per-step read of other cars."""
        self._sumo.vehicle.subscribeContext(
            ego, self._tc.CMD_GET_VEHICLE_VARIABLE, float(range_m), self._vars
        )

    def _context(self, ego: str) -> dict:
        """The context subscription's results of this step (read from SUMO once a step)."""
        now = self._sumo.simulation.getTime()
        cached = self._ctx
        if cached is not None and cached[0] == now and cached[1] == ego:
            return cached[2]
        res = self._sumo.vehicle.getContextSubscriptionResults(ego)
        self._ctx = (now, ego, res)
        return res

    def ego_running(self, ego: str) -> bool:
        """The subscribed ego is still in the simulation: it is in its own context results
        (cheap), else SUMO's list of vehicles decides (:meth:`has_vehicle`)."""
        return ego in self._context(ego) or self.has_vehicle(ego)

    def read_around(self, ego: str) -> VehicleBatch:
        """Vehicles in the subscription range (ego excluded), converted to our frame."""
        res = self._context(ego)
        ids = tuple(v for v in res if v != ego)
        n = len(ids)
        tc = self._tc
        p_, a_, s_, l_, n_, w_ = (
            tc.VAR_POSITION,
            tc.VAR_ANGLE,
            tc.VAR_SPEED,
            tc.VAR_SPEED_LAT,
            tc.VAR_LENGTH,
            tc.VAR_WIDTH,
        )
        raw = np.array(
            [(*r[p_][:2], r[a_], r[s_], r[l_], r[n_], r[w_]) for r in (res[vid] for vid in ids)],
            dtype=float,
        ).reshape(n, 7)
        yaw = frames.sumo_angle_deg_to_yaw_rad(raw[:, 2])
        cx, cy = frames.front_bumper_to_centre(raw[:, 0], raw[:, 1], yaw, raw[:, 5])
        return VehicleBatch(
            ids=ids,
            x_m=np.asarray(cx, float),
            y_m=np.asarray(cy, float),
            yaw_rad=np.asarray(yaw, float),
            speed_mps=raw[:, 3].copy(),
            lat_speed_mps=raw[:, 4].copy(),
            length_m=raw[:, 5].copy(),
            width_m=raw[:, 6].copy(),
        )

    def ego_state(self, ego: str, dist_cog_to_front_bumper_m: float) -> dynamics.BicycleState:
        """SUMO's view of the ego as a bicycle state at rest laterally: CoG position [m],
        yaw [rad], forward speed [m/s] (SUMO's front bumper converted here)."""
        v = self._sumo.vehicle
        x_fb, y_fb = v.getPosition(ego)
        yaw = float(frames.sumo_angle_deg_to_yaw_rad(v.getAngle(ego)))
        x, y = frames.front_bumper_to_cog(x_fb, y_fb, yaw, dist_cog_to_front_bumper_m)
        return dynamics.BicycleState(float(x), float(y), yaw, max(float(v.getSpeed(ego)), 0.0))

    def lane_view(self, vid: str) -> tuple[str, int, float]:
        """(lane id, lane index, lateral offset from the lane centre [m]) as SUMO sees it."""
        v = self._sumo.vehicle
        return str(v.getLaneID(vid)), int(v.getLaneIndex(vid)), float(v.getLateralLanePosition(vid))

    def min_ttc_s(self, ego: str) -> float | None:
        """Minimum time-to-collision of the ego's SSM device so far, None if no conflict."""
        try:
            text = self._sumo.vehicle.getParameter(ego, "device.ssm.minTTC")
        except self._sumo.TraCIException:
            return None
        try:
            value = float(text)
        except (TypeError, ValueError):
            return None
        return value if math.isfinite(value) and value >= 0 else None

    # -- writing ------------------------------------------------------------------------
    def take_control(self, ego: str) -> None:
        """Switch SUMO's own speed and lane-change control of the ego off."""
        self._sumo.vehicle.setSpeedMode(ego, int(SpeedMode(0)))
        self._sumo.vehicle.setLaneChangeMode(ego, 0)

    def place_ego(
        self, ego: str, state: dynamics.BicycleState, dist_cog_to_front_bumper_m: float
    ) -> None:
        """Put the ego at its CoG pose with moveToXY (keepRoute 2) and tell SUMO its speed."""
        speed_mps = state.vx_mps
        if not (math.isfinite(speed_mps) and speed_mps >= 0):
            raise ValueError(f"ego speed must be finite and >= 0, got {speed_mps!r}")
        x_fb, y_fb = frames.cog_to_front_bumper(
            state.x_m, state.y_m, state.yaw_rad, dist_cog_to_front_bumper_m
        )
        angle = float(frames.yaw_rad_to_sumo_angle_deg(state.yaw_rad))
        self._sumo.vehicle.moveToXY(ego, "", -1, float(x_fb), float(y_fb), angle, 2)
        self._sumo.vehicle.setPreviousSpeed(ego, float(speed_mps))

    def replace_vehicle(self, old: str, new: str, route_id: str, type_id: str) -> None:
        """Put a new vehicle exactly where ``old`` is (lane, position, speed) and remove ``old``.

        ``new`` (type ``type_id``, on route ``route_id``, which must contain ``old``'s edge) is
        added and moved into place with ``moveTo``, which inserts it without SUMO's insertion
        checks; it is in the simulation from the next step on. A place another vehicle held in
        the traffic has normal gaps, which an insertion of our own could not guarantee.
        """
        v = self._sumo.vehicle
        lane_id = v.getLaneID(old)
        pos = float(v.getLanePosition(old))
        speed = min(float(v.getSpeed(old)), float(self._sumo.lane.getMaxSpeed(lane_id)))
        v.remove(old)
        v.add(new, route_id, typeID=type_id, depart="now", departSpeed=repr(speed))
        v.moveTo(new, lane_id, pos)

    def set_desired_speed(self, vid: str, speed_mps: float) -> None:
        """Make ``speed_mps`` the vehicle's desired speed (up or down) on its current lane.

        SUMO's desired speed is speedFactor x lane limit, capped by the vehicle's maxSpeed, so
        both are set; SUMO's car-following model still keeps it safe.
        """
        v = self._sumo.vehicle
        limit = float(self._sumo.lane.getMaxSpeed(v.getLaneID(vid)))
        v.setMaxSpeed(vid, float(speed_mps))
        if limit > 0:
            v.setSpeedFactor(vid, float(speed_mps) / limit)

    def start_lane_change(
        self, vid: str, to_lane: int, lateral_speed_mps: float, lateral_offset_m: float = 0.0
    ) -> None:
        """A lane change at ``lateral_speed_mps`` [m/s], continuous when SUMO allows it.

        SUMO's own lane-change decisions are switched off for the vehicle (lane-change mode 0:
        it stays in the lane it ends in) and its lateral speed limit is set to
        ``lateral_speed_mps``. Then

        - with the sublane model, ``changeSublane`` moves it to the target lane's centre
          (plus ``lateral_offset_m``, positive left), ``lcAccelLat`` raised so that it
          reaches the lateral speed at once;
        - without it, ``changeLane`` to ``to_lane``: with ``--lanechange.duration`` > 0
          (SUMO's continuous lane-change model) the vehicle moves sideways at exactly
          ``lateral_speed_mps`` to the target lane's centre, lane after lane, occupying both
          lanes while it crosses (followers in either lane react to it), with SUMO's car
          following throughout; without that option SUMO jumps lanes at once.
          ``lateral_offset_m`` must be 0 (a lane's centre is the only end point).
        """
        v = self._sumo.vehicle
        lane = v.getLaneIndex(vid)
        n = self._sumo.edge.getLaneNumber(v.getRoadID(vid))
        if not 0 <= to_lane < n:
            raise ValueError(
                f"lane change of {vid!r}: value to_lane {to_lane} is not allowed; expected "
                f"0..{n - 1} (the lanes of edge {v.getRoadID(vid)!r})"
            )
        if not self.sublane_model and lateral_offset_m != 0:
            raise ValueError(
                f"lane change of {vid!r}: value lateral_offset_m {lateral_offset_m!r} is not "
                "allowed without SUMO's sublane model (lateral_resolution_m); expected 0"
            )
        v.setLaneChangeMode(vid, 0)
        v.setMaxSpeedLat(vid, float(lateral_speed_mps))
        width = self._sumo.lane.getWidth(v.getLaneID(vid))
        if self.sublane_model:
            dy = (to_lane - lane) * width - v.getLateralLanePosition(vid) + lateral_offset_m
            v.setParameter(vid, "laneChangeModel.lcAccelLat", "20")
            v.changeSublane(vid, float(dy))
        elif to_lane != lane:
            # the request holds twice as long as the change takes: long enough for the
            # second of two lanes, after which lane-change mode 0 keeps the vehicle there
            duration_s = 2.0 * abs(to_lane - lane) * width / float(lateral_speed_mps) + 1.0
            v.changeLane(vid, int(to_lane), duration_s)

    # -- drawing (sumo-gui only; changes what is shown, never the traffic) ---------------
    def set_vehicle_color(self, vid: str, rgba: tuple[int, int, int, int]) -> None:
        self._sumo.vehicle.setColor(vid, tuple(int(c) for c in rgba))

    def draw_polygon(
        self,
        pid: str,
        shape_xy: FloatArray,
        rgba: tuple[int, int, int, int],
        *,
        fill: bool,
        layer: int,
        line_width_m: float = 1.0,
    ) -> None:
        """Add polygon ``pid`` or move the one there (a line when not ``fill``)."""
        shape = [(float(x), float(y)) for x, y in np.asarray(shape_xy, float)]
        poly = self._sumo.polygon
        if pid in poly.getIDList():
            poly.setShape(pid, shape)
            poly.setColor(pid, tuple(int(c) for c in rgba))
        else:
            poly.add(
                pid,
                shape,
                tuple(int(c) for c in rgba),
                fill=fill,
                layer=int(layer),
                lineWidth=float(line_width_m),
            )

    def remove_polygon(self, pid: str) -> None:
        if pid in self._sumo.polygon.getIDList():
            self._sumo.polygon.remove(pid)

    def track_vehicle(self, vid: str, zoom: float | None = None) -> None:
        """Centre sumo-gui's view on ``vid`` as it drives (and zoom, in percent)."""
        if zoom is not None:
            self._sumo.gui.setZoom(VIEW, float(zoom))
        self._sumo.gui.trackVehicle(VIEW, vid)

    def screenshot(self, path: str, width: int = -1, height: int = -1) -> None:
        """sumo-gui saves the view to ``path`` (PNG) at the end of this step."""
        self._sumo.gui.screenshot(VIEW, str(path), int(width), int(height))
