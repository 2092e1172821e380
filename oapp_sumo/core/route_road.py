"""Road model of a vehicle's route, built from plain lane data (pure; no SUMO, no files).

:mod:`oapp_sumo.sim.road_model` reads the lane data from a SUMO network with :mod:`sumolib`
(:meth:`oapp_sumo.sim.road_model.RouteRoad.from_net`); this module builds the model from it
(:meth:`RouteRoad.from_lanes`) and answers the queries.

Frames and units
----------------
World frame: SUMO's network coordinates (x, y) [m]. Road frame: Frenet coordinates (s, d) of
:attr:`RouteRoad.reference` (a :class:`oapp_sumo.core.frames.Centerline`): s [m] is the arc
length along the reference from the start of the route, d [m] the lateral offset, positive
to the left of the direction of travel. d = 0 is the centre of the lane the ego departs in
(on the first route edge, at s = 0), so on a straight road of equal lanes lane i's centre
lies at d = i * lane width, as in :class:`oapp_sumo.core.potential.RoadGeometry`.

Reference line
--------------
SUMO places the lanes of an edge to the right of the edge's geometry line (netconvert's
default ``spreadType="right"``), so lanes added or dropped on the right (acceleration lanes,
lane drops, exits) move the right border of the road and leave the *left border of the
leftmost lane* where it was. The raw reference is therefore the left border of the leftmost
drivable lane of every route edge and of the junction (internal) lanes between consecutive
route edges. Where that border jumps sideways between two pieces (a lane added or dropped
on the left, a route joining from an on-ramp or leaving to an exit), the rest of the raw
line is shifted sideways by the jump: the line stays continuous and a lane that continues
through the junction keeps its d (the ego's ramp lane stays at d = 0 into the highway's
acceleration lane; the exit lane's d carries on along the ramp).

The raw line is resampled every ``step_m``, smoothed with a Gaussian filter of standard
deviation ``smoothing_sigma_m`` (odd reflection at the ends, which keeps both end points and
straight lines exact; the curvature of a smoothed kink of angle θ is about
θ / (σ √(2π))), resampled again and offset sideways so that d = 0 is the
centre of the depart lane.

Cross-section
-------------
Every lane on the route (route edges and the internal lanes of the connections between
them) is sampled at most ``step_m`` apart (its vertices kept), projected onto the reference
(``to_frenet``) and interpolated onto an s-grid of about ``grid_step_m``. At each grid point
the lanes present are ordered from right to left; lanes of consecutive pieces (an edge lane
and the junction lane it continues into) that overlap laterally by more than half a lane
width count as one and the one covering that s (then the one continuing the route further)
is kept. **Slots** are this right-to-left rank at each s: on a plain edge slot k is SUMO lane
index k. A slot is not a persistent lane identity; :attr:`CrossSection.lane_index` (an index
into :attr:`RouteRoad.lane_ids`) names the SUMO lane in each slot.

A lane is on-route if the route can be continued from it (it has a connection to the next
route edge, it is a junction lane of such a connection, or it is on the last edge). The
distance to its end follows its connections along the route; where two lanes of an edge
both connect to the same lane of the next edge (a merge), only the one whose end lines up
best with that lane (smallest |Δd|) continues, the other ends with its own lane.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import struct
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from oapp_sumo.core import kernels
from oapp_sumo.core.frames import Centerline
from oapp_sumo.core.potential import RoadCorridor, RoadGeometry

__all__ = [
    "Connection",
    "CrossSection",
    "Lane",
    "LaneJump",
    "RouteRoad",
    "RouteView",
    "lane_problem",
    "route_view",
    "speed_ahead_mps",
]

FloatArray = np.ndarray

_MIN_LANE_LENGTH_M = 0.05  # shorter lanes (degenerate junction lanes) have no cross-section


@dataclass(frozen=True)
class CrossSection:
    """Road cross-section at n_s positions s [m] of the route (road frame, d left +).

    Lane arrays are shaped (n_s, K), K = :attr:`RouteRoad.max_slots`; slot k is the k-th
    lane from the right at that s. Slots without a lane hold NaN (floats), False (masks)
    or -1 (``lane_index``).

    Attributes:
        s_m: the queried s [m], clamped to [0, length], shape (n_s,).
        center_d_m: lane centre d [m].
        width_m: lane width [m] (SUMO's lane width).
        drivable: the lane allows the vehicle class.
        on_route: the route can be continued from the lane.
        dist_to_end_m: distance along s [m] to where the lane ends or stops continuing the
            route; inf if it continues to the end of the route.
        lane_index: index into :attr:`RouteRoad.lane_ids` of the SUMO lane in the slot.
        d_lower_m: right border of the rightmost drivable lane [m], shape (n_s,).
        d_upper_m: left border of the leftmost drivable lane [m], shape (n_s,).
        divider_d_m: lane divider d [m] between slots k and k + 1 where both are drivable,
            shape (n_s, K - 1).
        speed_limit_mps: highest speed limit of the drivable lanes [m/s], shape (n_s,).
    """

    s_m: FloatArray
    center_d_m: FloatArray
    width_m: FloatArray
    drivable: np.ndarray
    on_route: np.ndarray
    dist_to_end_m: FloatArray
    lane_index: np.ndarray
    d_lower_m: FloatArray
    d_upper_m: FloatArray
    divider_d_m: FloatArray
    speed_limit_mps: FloatArray

    @property
    def n_slots(self) -> int:
        """K, the number of lane slots."""
        return int(self.center_d_m.shape[1])


@dataclass(eq=False)
class Lane:
    """One lane of the route (a route edge's lane or a junction lane between two of them).

    The first eight fields are the input (SUMO's lane data); the build fills in the rest on its
    own copy: the lane's samples projected onto the reference (s, d [m]), whether the route
    continues from it and where it ends or stops continuing the route along s [m].

    Attributes:
        lane_id: SUMO lane id.
        edge_pos: index of the route edge; junction lanes after route edge i get i.
        internal: a junction (internal) lane.
        lane_index: SUMO index within its edge (0 = rightmost).
        width_m: lane width [m].
        speed_mps: speed limit [m/s].
        drivable: the lane allows the vehicle class.
        shape: lane centre line (n, 2) [m], world frame, in driving direction.
    """

    lane_id: str
    edge_pos: int
    internal: bool
    lane_index: int
    width_m: float
    speed_mps: float
    drivable: bool
    shape: FloatArray
    s_m: FloatArray = field(default_factory=lambda: np.empty(0))
    d_m: FloatArray = field(default_factory=lambda: np.empty(0))
    on_route: bool = False
    end_s_m: float = -math.inf

    @property
    def has_extent(self) -> bool:
        return self.s_m.size >= 2 and self.s_m[-1] - self.s_m[0] > _MIN_LANE_LENGTH_M

    @property
    def own_end_s_m(self) -> float:
        return float(self.s_m[-1]) if self.s_m.size else -math.inf


@dataclass(frozen=True)
class Connection:
    """A SUMO connection from a lane of one route edge to a lane of the next, via the
    junction lanes ``via_ids`` (in driving order; empty when the edges meet without one)."""

    from_id: str
    via_ids: tuple[str, ...]
    to_id: str


@dataclass(frozen=True)
class LaneJump:
    """A connection through a junction whose lanes move sideways further than a car can
    follow: SUMO's drivers follow the junction lane, the ego's dynamics cannot. netconvert
    draws one where lanes are connected across a lane drop or addition without being
    aligned (its lanes sit right of the edge line, so two lanes dropped on the left move the
    two kept ones 6.4 m sideways within the junction)."""

    from_id: str
    to_id: str
    #: [m] sideways offset of the outgoing lane's start from the incoming lane's end,
    #: across their mean heading
    sideways_m: float
    #: [m] the distance from the incoming lane's end to the outgoing lane's start
    length_m: float
    #: [m] where the incoming lane ends, along the route's reference (road-frame s)
    s_m: float = math.nan


#: a connection is a :class:`LaneJump` if its lanes move at least this far sideways [m]...
JUMP_MIN_M = 1.0
#: ...and by at least this share of the distance they do it over (a ramp joining at an angle
#: moves along its mean heading: about 0)
JUMP_MIN_SLOPE = 0.25


def lane_jumps(
    lanes: Mapping[str, Lane], connections: Sequence[Sequence[Connection]]
) -> tuple[LaneJump, ...]:
    """The route's connections between drivable lanes that are :class:`LaneJump` s."""
    out = []
    for conn in itertools.chain.from_iterable(connections):
        a, b = lanes.get(conn.from_id), lanes.get(conn.to_id)
        if a is None or b is None or not (a.drivable and b.drivable):
            continue
        pa, pb = _dedupe(a.shape), _dedupe(b.shape)
        if pa.shape[0] < 2 or pb.shape[0] < 2:
            continue
        ta, tb = pa[-1] - pa[-2], pb[1] - pb[0]
        mean = ta / np.hypot(*ta) + tb / np.hypot(*tb)
        norm = float(np.hypot(*mean))
        if norm < 1e-6:  # a U-turn: no sideways direction
            continue
        gap = pb[0] - pa[-1]
        side, length = abs(_cross(mean / norm, gap)), float(np.hypot(*gap))
        if side >= JUMP_MIN_M and side >= JUMP_MIN_SLOPE * length:
            out.append(LaneJump(conn.from_id, conn.to_id, side, length))
    return tuple(out)


# ------------------------------------------------------------------ polyline helpers
def _dedupe(pts: FloatArray, tol_m: float = 1e-6) -> FloatArray:
    """Drop points closer than ``tol_m`` [m] to their predecessor."""
    if pts.shape[0] < 2:
        return pts
    step = np.hypot(*np.diff(pts, axis=0).T)
    return pts[np.concatenate(([True], step > tol_m))]


def _densify(pts: FloatArray, step_m: float) -> FloatArray:
    """Insert points so that consecutive points are at most ``step_m`` apart (vertices kept)."""
    pts = _dedupe(pts)
    if pts.shape[0] < 2:
        return pts
    out = [pts[:1]]
    for a, b in itertools.pairwise(pts):
        n = max(1, math.ceil(math.dist(a, b) / step_m))
        t = np.arange(1, n + 1)[:, None] / n
        out.append(a + t * (b - a))
    return np.concatenate(out)


def _resample(pts: FloatArray, step_m: float) -> FloatArray:
    """Points at equal arc-length spacing of about ``step_m`` [m], both ends kept."""
    pts = _dedupe(pts)
    s = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))))
    n = max(2, math.ceil(s[-1] / step_m) + 1)
    s_new = np.linspace(0.0, s[-1], n)
    return np.column_stack((np.interp(s_new, s, pts[:, 0]), np.interp(s_new, s, pts[:, 1])))


def _point_normals(pts: FloatArray) -> FloatArray:
    """Unit left normals at the points of a polyline (central differences)."""
    tan = np.gradient(pts, axis=0)
    tan /= np.hypot(tan[:, 0], tan[:, 1])[:, None]
    return np.column_stack((-tan[:, 1], tan[:, 0]))


def _offset_polyline(pts: FloatArray, dist_m: float) -> FloatArray:
    """The polyline shifted ``dist_m`` [m] to its left, with mitred vertices."""
    pts = _dedupe(pts)
    seg = np.diff(pts, axis=0)
    seg /= np.hypot(seg[:, 0], seg[:, 1])[:, None]
    nrm = np.column_stack((-seg[:, 1], seg[:, 0]))
    vtx = np.empty_like(pts)
    vtx[0], vtx[-1] = nrm[0], nrm[-1]
    if pts.shape[0] > 2:
        bis = nrm[:-1] + nrm[1:]
        vtx[1:-1] = bis / (1.0 + np.sum(nrm[:-1] * nrm[1:], axis=1))[:, None]
    return pts + dist_m * vtx


def _gaussian_smooth(pts: FloatArray, step_m: float, sigma_m: float) -> FloatArray:
    """Gaussian filter of equally spaced points; odd reflection keeps the ends fixed."""
    if sigma_m <= 0.0 or pts.shape[0] < 3:
        return pts.copy()
    half = math.ceil(4.0 * sigma_m / step_m)
    k = np.arange(-half, half + 1) * step_m
    w = np.exp(-0.5 * (k / sigma_m) ** 2)
    w /= w.sum()
    padded = np.pad(pts, ((half, half), (0, 0)), mode="reflect", reflect_type="odd")
    out = np.column_stack([np.convolve(padded[:, j], w, mode="valid") for j in (0, 1)])
    out[0], out[-1] = pts[0], pts[-1]
    return out


def _cross(a: FloatArray, b: FloatArray) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


# ------------------------------------------------------------------ the road model
class RouteRoad:
    """Road model of a route: smooth reference line plus a per-s lane cross-section.

    Build with :meth:`from_lanes` (from a SUMO network:
    :meth:`oapp_sumo.sim.road_model.RouteRoad.from_net`). Queries are vectorised numpy
    look-ups on a precomputed s-grid (lane centres, widths, borders, dividers and speed
    interpolated linearly between grid points that hold the same slots at nearly the same
    place, with equal widths, permissions and speed limits; the nearest grid point otherwise
    and always for masks, lane indices and lane ends, the next one at exactly half-way).
    """

    def __init__(
        self,
        *,
        reference: Centerline,
        route_edges: tuple[str, ...],
        depart_lane: int,
        lane_ids: tuple[str, ...],
        grid_s_m: FloatArray,
        floats: FloatArray,
        end_s_m: FloatArray,
        ints: np.ndarray,
        blend_next: np.ndarray,
        n_slots: int,
    ) -> None:
        self.reference = reference
        self.route_edges = route_edges
        self.depart_lane = depart_lane
        self.lane_ids = lane_ids
        #: the route's connections whose lanes jump sideways (:func:`lane_jumps`)
        self.lane_jumps: tuple[LaneJump, ...] = ()
        self._grid = grid_s_m
        self._ds = float(grid_s_m[1] - grid_s_m[0])
        self._s_max = float(grid_s_m[-1])
        self._n = int(grid_s_m.shape[0])
        # the tables as the kernel takes them (C order; float64, int64 and bool)
        self._floats = np.ascontiguousarray(floats, dtype=float)
        self._end_s = np.ascontiguousarray(end_s_m, dtype=float)
        self._ints = np.ascontiguousarray(ints, dtype=np.int64)
        self._blend = np.ascontiguousarray(blend_next, dtype=bool)
        self._k = n_slots
        #: contiguous copies of float columns, made when first asked for (_float_columns)
        self._columns: dict[int, FloatArray] = {}

    # ------------------------------------------------------------------ properties
    @property
    def length_m(self) -> float:
        """Length of the reference line, i.e. of the route, along s [m]."""
        return self.reference.length_m

    @property
    def max_slots(self) -> int:
        """K: the largest number of lanes side by side anywhere on the route."""
        return self._k

    @property
    def grid_s_m(self) -> FloatArray:
        """The s-grid [m] on which the cross-section is precomputed (a copy)."""
        return self._grid.copy()

    # ------------------------------------------------------------------ queries
    def cross_section(self, s_m: FloatArray) -> CrossSection:
        """Cross-section at the positions ``s_m`` [m] (flattened to 1-D; clamped to [0, length])."""
        s = np.asarray(s_m, dtype=float).reshape(-1)
        rows = self._rows(s)
        if rows is None:
            return self._cross_section_reference(s)
        return self._assemble(*rows[:4])

    def _cross_section(self, s_m: FloatArray) -> tuple[CrossSection, np.ndarray]:
        """:meth:`cross_section` at 1-D ``s_m`` [m] and :func:`_same_as_previous` of it (which
        route_view needs; the kernel gives it at no cost, the reference computes it)."""
        rows = self._rows(s_m)
        if rows is None:
            cs = self._cross_section_reference(s_m)
            return cs, _same_as_previous(cs)
        return self._assemble(*rows[:4]), rows[4]

    def _rows(self, s_m: FloatArray) -> tuple[FloatArray, ...] | None:
        """(s clamped, float columns, int columns, distances to the lane ends, same as the
        previous row) of 1-D ``s_m`` by the kernel; None without it or for a non-finite s."""
        fast = kernels.compiled
        if fast is None:
            return None
        n = s_m.shape[0]
        s = np.empty(n)
        vals = np.empty((n, self._floats.shape[1]))
        ints = np.empty((n, self._ints.shape[1]), np.int64)
        dist = np.empty((n, self._k))
        same = np.empty(n, bool)
        tables = (self._floats, self._ints, self._blend, self._end_s)
        s_in = np.ascontiguousarray(s_m, dtype=float)  # a strided view is copied
        if not fast.road_rows(s, vals, ints, dist, same, s_in, *tables, self._s_max, self._ds):
            return None
        return s, vals, ints, dist, same

    def _cross_section_reference(self, s_m: FloatArray) -> CrossSection:
        """:meth:`cross_section` in numpy (``s_m`` 1-D)."""
        s = np.clip(s_m, 0.0, self._grid[-1])
        u = s / self._ds
        i0 = np.minimum(u.astype(np.intp), self._n - 2)
        f = u - i0
        i1 = i0 + 1
        near = np.where(f < 0.5, i0, i1)
        a = self._floats[i0]
        b = self._floats[i1]
        same = self._blend[i0]
        vals = np.where(same[:, None], a + f[:, None] * (b - a), self._floats[near])
        return self._assemble(s, vals, self._ints[near], self._end_s[near] - s[:, None])

    def _assemble(
        self, s: FloatArray, vals: FloatArray, ints: np.ndarray, dist: FloatArray
    ) -> CrossSection:
        k = self._k
        return CrossSection(
            s_m=s,
            center_d_m=vals[:, 0:k],
            width_m=vals[:, k : 2 * k],
            drivable=ints[:, k : 2 * k] != 0,
            on_route=ints[:, 2 * k : 3 * k] != 0,
            dist_to_end_m=dist,
            lane_index=ints[:, 0:k],
            d_lower_m=vals[:, 2 * k],
            d_upper_m=vals[:, 2 * k + 1],
            divider_d_m=vals[:, 2 * k + 3 : 3 * k + 2],
            speed_limit_mps=vals[:, 2 * k + 2],
        )

    def _float_columns(self, s_m: FloatArray, cols: list[int]) -> FloatArray:
        """(n, len(cols)): the float columns ``cols`` of :meth:`cross_section` at ``s_m`` [m]
        (1-D), computed element for element as it computes them, without the other columns."""
        rows = self._rows(s_m)
        if rows is not None:
            return rows[1][:, cols]
        s = np.clip(s_m, 0.0, self._grid[-1])
        u = s / self._ds
        i0 = np.minimum(u.astype(np.intp), self._n - 2)
        f = u - i0
        i1 = i0 + 1
        near = np.where(f < 0.5, i0, i1)
        same = self._blend.take(i0)
        out = np.empty((s.shape[0], len(cols)))
        for j, col in enumerate(cols):
            v = self._columns.get(col)
            if v is None:
                v = self._columns[col] = np.ascontiguousarray(self._floats[:, col])
            a = v.take(i0)
            out[:, j] = np.where(same, a + f * (v.take(i1) - a), v.take(near))
        return out

    def d_bounds_m(self, s_m: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The drivable edges (d_lower, d_upper) [m] at ``s_m`` [m] (flattened to 1-D): the
        :meth:`cross_section` columns of the same names, bit for bit."""
        k = self._k
        vals = self._float_columns(np.asarray(s_m, dtype=float).reshape(-1), [2 * k, 2 * k + 1])
        return vals[:, 0], vals[:, 1]

    def _row(self, s_m: float) -> tuple[FloatArray, np.ndarray]:
        """The float and int rows of :meth:`cross_section` at one s [m], computed as it
        computes them (the same values, without its per-call array overhead)."""
        s = min(max(float(s_m), 0.0), self._s_max)
        u = s / self._ds
        i0 = min(int(u), self._n - 2)
        f = u - i0
        near = i0 if f < 0.5 else i0 + 1
        if self._blend[i0]:
            a = self._floats[i0]
            return a + f * (self._floats[i0 + 1] - a), self._ints[near]
        return self._floats[near], self._ints[near]

    def locate(self, x_m, y_m):
        """World (x, y) [m] → road frame (s [m], d [m, left +]); scalars or arrays."""
        s, d, _ = self.reference.to_frenet(x_m, y_m)
        return s, d

    def lane_at(self, s_m: float, d_m: float) -> int | None:
        """Slot of the drivable lane containing road-frame (s [m], d [m]), or None."""
        vals, ints = self._row(s_m)
        k = self._k
        d = float(d_m)
        # Python floats over the K slots (a handful): the same comparisons as array code.
        best, best_off = None, math.inf
        drivable = ints[k : 2 * k].tolist()
        for j, (c, w) in enumerate(zip(vals[0:k].tolist(), vals[k : 2 * k].tolist(), strict=True)):
            off = abs(d - c)
            # inside the lane; of overlapping lanes (e.g. in a merge) the closest centre, the
            # first of equals (NaN slots are never inside)
            if drivable[j] != 0 and off <= 0.5 * w and off < best_off:
                best, best_off = j, off
        return best

    def speed_limit_mps(self, s_m):
        """Speed limit [m/s] at s [m]: float for a scalar, array for an array."""
        if isinstance(s_m, (int, float)):
            return float(self._row(s_m)[0][2 * self._k + 2])
        s = np.asarray(s_m, dtype=float)
        return self._float_columns(s.reshape(-1), [2 * self._k + 2])[:, 0].reshape(s.shape)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_lanes(
        cls,
        lanes: Mapping[str, Lane],
        pieces: Sequence[Sequence[str]],
        connections: Sequence[Sequence[Connection]],
        route_edges: Sequence[str],
        depart_lane: int,
        *,
        step_m: float = 1.0,
        smoothing_sigma_m: float = 10.0,
        grid_step_m: float = 1.0,
    ) -> RouteRoad:
        """Road model of a route from its lanes (plain data, world frame [m]).

        Args:
            lanes: every lane of the route edges and of the junction lanes between them, by id.
            pieces: lane ids in driving order, one list per piece: the lanes of route edge 0
                (SUMO index order), then the junction lanes after it (one list per level of
                internal lanes), then route edge 1, and so on.
            connections: per pair of consecutive route edges, the lane-to-lane connections
                between them (``len(route_edges) - 1`` lists).
            route_edges: the route's edge ids in driving order.
            depart_lane: SUMO lane index on the first edge whose centre is d = 0.
            step_m: sampling step [m] of the raw reference and of the projected lanes.
            smoothing_sigma_m: standard deviation [m] of the Gaussian smoothing.
            grid_step_m: spacing [m] of the precomputed cross-section grid.
        """
        road = _build(
            lanes,
            pieces,
            connections,
            tuple(route_edges),
            depart_lane,
            step_m=step_m,
            sigma_m=smoothing_sigma_m,
            grid_step_m=grid_step_m,
            cls=cls,
        )
        road.lane_jumps = tuple(
            dataclasses.replace(
                j, s_m=float(road.reference.to_frenet(*lanes[j.from_id].shape[-1])[0])
            )
            for j in lane_jumps(lanes, connections)
        )
        return road


# ------------------------------------------------------------------ builder
def _lane_length(lane: Lane) -> float:
    pts = _dedupe(lane.shape)
    return float(np.sum(np.hypot(*np.diff(pts, axis=0).T))) if pts.shape[0] > 1 else 0.0


def _raw_reference(lanes, pieces, step_m: float) -> FloatArray:
    """Left border of the leftmost drivable lane of each piece, sideways jumps taken out.

    Where the border of a piece starts beside the end of the previous one (a lane added or
    dropped on the left, a route leaving to a ramp), that piece and all after it are offset
    sideways by the jump, so the raw line is continuous and a lane that continues through
    the junction keeps its d.
    """
    out: list[FloatArray] = []
    shift_m = 0.0  # accumulated sideways shift [m], positive to the right
    for ids in pieces:
        cand = [lanes[i] for i in ids if _lane_length(lanes[i]) > _MIN_LANE_LENGTH_M]
        if not cand:
            continue
        drivable = [ln for ln in cand if ln.drivable] or cand
        if not out:
            chosen = max(drivable, key=lambda ln: ln.lane_index)
            border = _offset_polyline(chosen.shape, 0.5 * chosen.width_m)
        else:
            last = out[-1]
            p_end = last[-1]
            t_prev = (last[-1] - last[-2]) / np.linalg.norm(last[-1] - last[-2])

            def start_of(ln: Lane, shift: float) -> FloatArray:
                return _offset_polyline(ln.shape[:2], 0.5 * ln.width_m - shift)[0]

            chosen = max(
                drivable,
                key=lambda ln, p_end=p_end, t_prev=t_prev: _cross(
                    t_prev, start_of(ln, 0.0) - p_end
                ),
            )
            shift_m += _cross(t_prev, start_of(chosen, shift_m) - p_end)
            border = _offset_polyline(chosen.shape, 0.5 * chosen.width_m - shift_m)
            ahead = (border - p_end) @ t_prev
            if not np.any(ahead > 1e-3):
                continue
            border = np.vstack((p_end, border[int(np.argmax(ahead > 1e-3)) :]))
        border = _densify(border, step_m)
        if border.shape[0] >= 2:
            out.append(border)
    if not out:
        raise ValueError("the route has no lane geometry")
    raw = _dedupe(np.vstack([out[0], *[o[1:] for o in out[1:]]]))
    if raw.shape[0] < 2:
        raise ValueError("the route's lane geometry is shorter than a millimetre")
    return raw


def _project(
    reference: Centerline,
    ref_s: FloatArray,
    pts: FloatArray,
    margin_m: float,
    windows: dict[tuple[int, int], Centerline] | None = None,
):
    """(s, d) [m] of points on the reference, solved on a local window of the polyline.

    ``windows`` keeps the windows built so far by their vertex range: parallel lanes ask for
    the same ones, and the same vertices make the same polyline (the same answers)."""
    if windows is None:
        windows = {}
    ref_pts = reference.points_xy
    s_a = reference.to_frenet(float(pts[0, 0]), float(pts[0, 1]))[0]
    s_b = reference.to_frenet(float(pts[-1, 0]), float(pts[-1, 1]))[0]
    lo, hi = min(s_a, s_b) - margin_m, max(s_a, s_b) + margin_m
    i0 = max(0, int(np.searchsorted(ref_s, lo)) - 1)
    i1 = min(ref_pts.shape[0] - 1, int(np.searchsorted(ref_s, hi)) + 1)
    if i1 - i0 < 2:
        i0, i1 = max(0, i1 - 2), min(ref_pts.shape[0] - 1, i0 + 2)
    if i0 == 0 and i1 == ref_pts.shape[0] - 1:
        window, s0 = reference, 0.0
    else:
        window = windows.get((i0, i1))
        if window is None:
            window = windows[(i0, i1)] = Centerline(ref_pts[i0 : i1 + 1])
        s0 = float(ref_s[i0])
    s, d, _ = window.to_frenet(pts[:, 0], pts[:, 1])
    return np.asarray(s) + s0, np.asarray(d)


def _chain_ends(lanes, n_edges: int, conns) -> None:
    """on_route and end_s_m of every lane, from the last route edge backwards."""
    last = n_edges - 1
    for ln in lanes.values():
        if ln.edge_pos == last and not ln.internal:
            ln.on_route = True
            ln.end_s_m = math.inf
    for i in range(last - 1, -1, -1):
        group: dict[str, list[Connection]] = {}
        for c in conns[i]:
            group.setdefault(c.to_id, []).append(c)
        primary: set[Connection] = set()
        for to_id, cs in group.items():
            to = lanes[to_id]
            d_to = float(to.d_m[0]) if to.d_m.size else 0.0

            def misalign(c: Connection, d_to=d_to) -> float:
                fr = lanes[c.from_id]
                return abs(float(fr.d_m[-1]) - d_to) if fr.d_m.size else math.inf

            primary.add(min(cs, key=misalign))
        for ln in lanes.values():
            if ln.edge_pos != i or ln.internal:
                continue
            mine = [c for c in conns[i] if c.from_id == ln.lane_id]
            ln.on_route = bool(mine)
            ends = [lanes[c.to_id].end_s_m for c in mine if c in primary]
            ln.end_s_m = max(ends) if ends else ln.own_end_s_m
        for c in conns[i]:
            for via in c.via_ids:
                vl = lanes[via]
                vl.on_route = True
                end = lanes[c.to_id].end_s_m if c in primary else vl.own_end_s_m
                vl.end_s_m = max(vl.end_s_m, end)


def _grid_rows(lanes: list[Lane], grid: FloatArray, ds: float):
    """Per grid row: the lanes present, right to left, overlapping pieces merged."""
    tol = 0.5 * ds
    rows, who, dval, inside = [], [], [], []
    for m, ln in enumerate(lanes):
        g0 = max(0, math.ceil((ln.s_m[0] - tol) / ds - 1e-9))
        g1 = min(grid.shape[0] - 1, math.floor((ln.s_m[-1] + tol) / ds + 1e-9))
        if g1 < g0:
            continue
        r = np.arange(g0, g1 + 1)
        sg = grid[r]
        rows.append(r)
        who.append(np.full(r.shape, m))
        dval.append(np.interp(sg, ln.s_m, ln.d_m))
        inside.append((sg >= ln.s_m[0] - 1e-9) & (sg <= ln.s_m[-1] + 1e-9))
    per_row: list[list[tuple[int, float]]] = [[] for _ in range(grid.shape[0])]
    if not rows:
        return per_row
    r_all = np.concatenate(rows)
    w_all = np.concatenate(who)
    d_all = np.concatenate(dval)
    in_all = np.concatenate(inside)
    order = np.lexsort((d_all, r_all))
    for r, m, d, ins in zip(
        r_all[order].tolist(),
        w_all[order].tolist(),
        d_all[order].tolist(),
        in_all[order].tolist(),
        strict=True,
    ):
        cur = per_row[r]
        ln = lanes[m]
        key = (ins, ln.end_s_m)
        if cur:
            pm, pd, pkey = cur[-1]
            if d - pd < 0.5 * min(ln.width_m, lanes[pm].width_m):
                if key > pkey:
                    cur[-1] = (m, d, key)
                continue
        cur.append((m, d, key))
    return [[(m, d) for m, d, _ in cur] for cur in per_row]


def _build(
    lanes_in: Mapping[str, Lane],
    pieces: Sequence[Sequence[str]],
    conns: Sequence[Sequence[Connection]],
    route_edges: tuple[str, ...],
    depart_lane: int,
    *,
    step_m: float,
    sigma_m: float,
    grid_step_m: float,
    cls: type[RouteRoad],
) -> RouteRoad:
    if not route_edges:
        raise ValueError("route_edges is empty")
    for name, value in (("step_m", step_m), ("grid_step_m", grid_step_m)):
        if not value > 0.0:
            raise ValueError(f"{name} must be positive, got {value!r}")
    if len(conns) != len(route_edges) - 1:
        raise ValueError(
            f"connections must have one list per pair of route edges ({len(route_edges) - 1}), "
            f"got {len(conns)}"
        )
    # The caller's lanes stay as they are: the build fills in their projection.
    lanes = {i: dataclasses.replace(ln) for i, ln in lanes_in.items()}
    first_ids = (
        [i for i in pieces[0] if lanes[i].edge_pos == 0 and not lanes[i].internal] if pieces else []
    )
    first_ids = [i for i in first_ids if lanes[i].lane_index == depart_lane]
    if not first_ids:
        raise ValueError(f"depart_lane {depart_lane} is not a lane of the first route edge")

    # Reference: raw left border → resample → smooth → resample → offset to the depart lane.
    base = _resample(
        _gaussian_smooth(_resample(_raw_reference(lanes, pieces, step_m), step_m), step_m, sigma_m),
        step_m,
    )
    base_line = Centerline(base)
    dep = lanes[first_ids[0]]
    dep_pts = _densify(dep.shape, step_m)

    def depart_d(line: Centerline) -> float:
        s, d, _ = line.to_frenet(
            dep_pts[: min(dep_pts.shape[0], 50), 0], dep_pts[: min(dep_pts.shape[0], 50), 1]
        )
        return float(np.interp(0.0, s, d)) if np.all(np.diff(s) > 0) else float(d[0])

    normals = _point_normals(base)
    offset = depart_d(base_line)
    reference = Centerline(base + offset * normals)
    residual = depart_d(reference)
    if abs(residual) > 1e-9:
        reference = Centerline(base + (offset + residual) * normals)

    # Project every lane onto the reference.
    ref_pts = reference.points_xy
    ref_s = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(ref_pts, axis=0).T))))
    # Lanes are projected in chunks of ~64 samples, each on a window of the reference a
    # little longer than the chunk (the cost grows with samples x window segments).
    margin = 10.0 + 2.0 * step_m
    windows: dict[tuple[int, int], Centerline] = {}
    for ln in lanes.values():
        pts = _densify(ln.shape, step_m)
        if pts.shape[0] == 0:
            continue
        parts = [
            _project(reference, ref_s, pts[i : i + 64], margin, windows)
            for i in range(0, pts.shape[0], 64)
        ]
        s = np.concatenate([p[0] for p in parts])
        d = np.concatenate([p[1] for p in parts])
        keep = np.concatenate(([True], s[1:] > np.maximum.accumulate(s)[:-1]))
        ln.s_m, ln.d_m = s[keep], d[keep]
    _chain_ends(lanes, len(route_edges), conns)

    # Cross-section grid.
    length = reference.length_m
    n = max(2, math.ceil(length / grid_step_m) + 1)
    grid = np.linspace(0.0, length, n)
    ds = float(grid[1] - grid[0])
    order = sorted(lanes)
    glanes = [lanes[i] for i in order if lanes[i].has_extent]
    per_row = _grid_rows(glanes, grid, ds)
    k = max(1, max(len(r) for r in per_row))
    lane_ids = tuple(ln.lane_id for ln in glanes)

    center = np.full((n, k), np.nan)
    width = np.full((n, k), np.nan)
    end_s = np.full((n, k), np.nan)
    lidx = np.full((n, k), -1, dtype=np.int64)
    drv = np.zeros((n, k), dtype=np.int64)
    onr = np.zeros((n, k), dtype=np.int64)
    speed = np.full(n, np.nan)
    for r, cur in enumerate(per_row):
        for j, (m, d) in enumerate(cur):
            ln = glanes[m]
            center[r, j] = d
            width[r, j] = ln.width_m
            end_s[r, j] = ln.end_s_m
            lidx[r, j] = m
            drv[r, j] = ln.drivable
            onr[r, j] = ln.on_route
        speeds = [glanes[m].speed_mps for m, _ in cur if glanes[m].drivable] or [
            glanes[m].speed_mps for m, _ in cur
        ]
        if speeds:
            speed[r] = max(speeds)

    drivable = drv != 0
    with np.errstate(invalid="ignore"):
        lower = np.where(drivable, center - 0.5 * width, np.inf).min(axis=1)
        upper = np.where(drivable, center + 0.5 * width, -np.inf).max(axis=1)
    lower[~np.isfinite(lower)] = np.nan
    upper[~np.isfinite(upper)] = np.nan
    both = drivable[:, :-1] & drivable[:, 1:]
    mid = 0.5 * (center[:, :-1] + 0.5 * width[:, :-1] + center[:, 1:] - 0.5 * width[:, 1:])
    divider = np.where(both, mid, np.nan)

    # Rows r and r + 1 may be blended linearly if they hold the same kind of lanes in the
    # same slots at nearly the same place (an edge lane and the junction lane after it).
    present = lidx >= 0
    with np.errstate(invalid="ignore"):
        close = np.abs(center[1:] - center[:-1]) < 0.5 * np.fmin(width[1:], width[:-1])
    both_present = present[1:] & present[:-1]
    slot_ok = (present[1:] == present[:-1]) & (
        ~both_present | ((drv[1:] == drv[:-1]) & (width[1:] == width[:-1]) & close)
    )
    blend_next = np.concatenate((np.all(slot_ok, axis=1), [False]))
    speed_same = speed[1:] == speed[:-1]
    blend_next[:-1] &= speed_same

    floats = np.column_stack((center, width, lower, upper, speed, divider)).astype(float)
    ints = np.column_stack((lidx, drv, onr))
    return cls(
        reference=reference,
        route_edges=route_edges,
        depart_lane=depart_lane,
        lane_ids=lane_ids,
        grid_s_m=grid,
        floats=floats,
        end_s_m=end_s,
        ints=ints,
        blend_next=blend_next,
        n_slots=k,
    )


# ------------------------------------------------------------------ the planner's view
#: [s] and [m]: the route starts to pull the ego towards a lane that continues the route
#: when the end of its own lane is ``PREPARE_S * v + PREPARE_M`` ahead, at full strength from
#: ``URGENT_S * v + URGENT_M`` on (v the ego's speed).
PREPARE_S, PREPARE_M = 12.0, 60.0
URGENT_S, URGENT_M = 5.0, 25.0
#: [m] spacing of the cross-sections along the local path
CORRIDOR_STEP_M = 2.0


@dataclass(frozen=True)
class RouteView:
    """What the planner needs of the road at one step (road frame, metres).

    ``here`` is the cross-section at the ego; ``corridor`` the cross-sections ahead;
    ``ego_slot`` the ego's lane (None: on no drivable lane); ``lane_end_m`` how far ahead the
    ego's lane ends or stops leading along the route (None: it continues to the route's end);
    ``target_d_m`` the centre of the lane the route pulls towards (None: no pull).
    """

    here: RoadGeometry
    corridor: RoadCorridor
    ego_slot: int | None
    lane_end_m: float | None
    target_d_m: float | None


#: what :func:`_section` found before: the lanes of a row by its bytes (centres, widths,
#: permissions, speed limit), and the geometry by the row and the other arguments; each
#: emptied at :data:`_MEMO_MAX` entries. The same inputs give the same (frozen) objects.
_LANES_MEMO: dict[bytes, tuple[tuple[float, ...], np.ndarray, float, float]] = {}
_GEOMETRY_MEMO: dict[tuple, RoadGeometry] = {}
_MEMO_MAX = 4096


def _float_key(x: float | None) -> bytes | None:
    """A float's bits (-0.0 is not 0.0), or None."""
    return None if x is None else struct.pack("<d", x)


def _lanes(cs: CrossSection, i: int) -> tuple[tuple[float, ...], np.ndarray, float, float]:
    """Row ``i``'s lane boundaries (rounded to 0.1 mm, edges included) [m], interior
    boundaries [m] (unrounded), narrowest lane width [m] and speed limit [m/s]."""
    ok = cs.drivable[i] & np.isfinite(cs.center_d_m[i])
    c, w = cs.center_d_m[i][ok], cs.width_m[i][ok]
    order = np.argsort(c)
    c, w = c[order], w[order]
    keep = [0]
    for j in range(1, len(c)):  # overlapping lanes of a junction count once
        if c[j] - c[keep[-1]] > 0.5 * min(w[j], w[keep[-1]]):
            keep.append(j)
    c, w = c[keep], w[keep]
    inner = 0.5 * ((c[:-1] + 0.5 * w[:-1]) + (c[1:] - 0.5 * w[1:]))
    bounds = tuple(
        round(float(b), 4) for b in (c[0] - 0.5 * w[0], *inner.tolist(), c[-1] + 0.5 * w[-1])
    )
    return bounds, inner, float(np.min(w)), float(cs.speed_limit_mps[i])


def _section(
    cs: CrossSection,
    i: int,
    curvature_1pm: float,
    target: float | None,
    pull: float,
    d_e: float,
    cache: tuple[tuple[float, ...] | None, float] | None = None,
) -> RoadGeometry | None:
    """Row ``i`` of a cross-section as the potential field's :class:`RoadGeometry`; None if
    its lane boundaries and speed limit equal ``cache`` (the previous row's)."""
    row = (
        cs.center_d_m[i].tobytes()
        + cs.width_m[i].tobytes()
        + cs.drivable[i].tobytes()
        + cs.speed_limit_mps[i : i + 1].tobytes()
    )
    lanes = _LANES_MEMO.get(row)
    if lanes is None:
        if len(_LANES_MEMO) >= _MEMO_MAX:
            _LANES_MEMO.clear()
        lanes = _LANES_MEMO[row] = _lanes(cs, i)
    bounds, inner, lane_width, speed_limit = lanes
    if cache is not None and cache == (bounds, speed_limit):
        return None
    opened: tuple[int, ...] = ()
    if target is not None and pull > 0.0:
        lo, hi = min(d_e, target), max(d_e, target)
        opened = tuple(int(j) for j in np.flatnonzero((inner > lo) & (inner < hi)))
    key = (row, _float_key(curvature_1pm), _float_key(target), _float_key(pull), opened)
    geometry = _GEOMETRY_MEMO.get(key)
    if geometry is None:
        if len(_GEOMETRY_MEMO) >= _MEMO_MAX:
            _GEOMETRY_MEMO.clear()
        geometry = _GEOMETRY_MEMO[key] = RoadGeometry(
            y_lower_m=float(bounds[0]),
            y_upper_m=float(bounds[-1]),
            lane_width_m=lane_width,
            speed_limit_mps=speed_limit,
            curvature_1pm=curvature_1pm,
            boundaries_y_m=bounds,
            open_boundaries=opened,
            target_y_m=target if pull > 0.0 else None,
            route_pull=pull,
        )
    return geometry


def _same_as_previous(cs: CrossSection) -> np.ndarray:
    """(n_s,) bool: row i holds the same lanes as row i - 1 (centres, widths, permissions,
    speed limit; empty slots alike), so its :func:`_section` is the previous row's."""
    same = np.zeros(cs.s_m.shape[0], bool)

    def equal(a: np.ndarray) -> np.ndarray:
        b, c = a[1:], a[:-1]
        eq = (b == c) | (np.isnan(b) & np.isnan(c)) if a.dtype.kind == "f" else b == c
        return eq.all(axis=1) if eq.ndim == 2 else eq

    same[1:] = (
        equal(cs.center_d_m) & equal(cs.width_m) & equal(cs.drivable) & equal(cs.speed_limit_mps)
    )
    return same


def route_view(
    road: RouteRoad, s_m: float, d_m: float, speed_mps: float, ahead_m: float
) -> RouteView:
    """The road at the ego (s, d [m]) and ``ahead_m`` [m] ahead of it, with the route's pull.

    The ego's lane continues the route: no pull. Otherwise the nearest drivable lane from
    which the route continues further is the target; the pull grows linearly from 0 at
    ``PREPARE_S * v + PREPARE_M`` before the end of the ego's lane to 1 at
    ``URGENT_S * v + URGENT_M``, and the dividers between the ego and the target open.
    """
    s_rows = s_m + np.arange(0.0, max(ahead_m, 0.0) + CORRIDOR_STEP_M, CORRIDOR_STEP_M)
    cs, same = road._cross_section(s_rows)
    ego_slot = road.lane_at(s_m, d_m)
    lane_end: float | None = None
    target: float | None = None
    pull = 0.0
    if ego_slot is not None:
        end = float(cs.dist_to_end_m[0, ego_slot])
        if not (cs.on_route[0, ego_slot] and math.isinf(end)):
            lane_end = max(end, 0.0)
            ok = cs.drivable[0] & cs.on_route[0] & (cs.dist_to_end_m[0] > end + 1.0)
            ok &= np.isfinite(cs.center_d_m[0])
            cand = np.flatnonzero(ok)
            if cand.size:
                best = cand[np.argmin(np.abs(cand - ego_slot))]
                target = float(cs.center_d_m[0, best])
                v = max(speed_mps, 0.0)
                lanes = abs(int(best) - ego_slot)  # each lane to cross needs its own stretch
                prepare = lanes * (PREPARE_S * v + PREPARE_M)
                urgent = lanes * (URGENT_S * v + URGENT_M)
                pull = float(np.clip((prepare - lane_end) / (prepare - urgent), 0.0, 1.0))
    here = _section(cs, 0, float(road.reference.curvature_at(s_m)), target, pull, d_m)
    # Consecutive rows with the same lanes share one section (the path's field does not use
    # the curvature, only the speed reference at the ego does).
    xs, sections = [float(s_rows[0])], [here]
    last = here.boundaries_y_m, here.speed_limit_mps
    for i in np.flatnonzero(~same).tolist():
        if i == 0:
            continue
        sec = _section(cs, i, here.curvature_1pm, target, pull, d_m, cache=last)
        if sec is not None:
            xs.append(float(s_rows[i]))
            sections.append(sec)
            last = sec.boundaries_y_m, sec.speed_limit_mps
    return RouteView(
        here=here,
        corridor=RoadCorridor(tuple(xs), tuple(sections)),
        ego_slot=ego_slot,
        lane_end_m=lane_end,
        target_d_m=target if pull > 0.0 else None,
    )


def speed_ahead_mps(
    road: RouteRoad,
    s_m: float,
    speed_factor: float,
    lat_accel_mps2: float,
    decel_mps2: float,
    ahead_m: float,
    step_m: float = 5.0,
) -> float:
    """The highest speed [m/s] at s from which the ego can slow, at ``decel_mps2``, to what the
    road allows everywhere ``ahead_m`` ahead: the speed limit times ``speed_factor`` and the
    curve speed ``sqrt(lat_accel / |kappa|)`` of the reference line.

    ``min_i sqrt(v_i^2 + 2 b (s_i - s))`` over points ``step_m`` apart.
    """
    s = s_m + np.arange(0.0, max(ahead_m, step_m) + step_m, step_m)
    limit = road.speed_limit_mps(s) * speed_factor
    fast = kernels.compiled
    if fast is not None:  # the rest by _kernels.speed_ahead, bit for bit
        xp, fp = road.reference.curvature_vertices
        args = (road.length_m, lat_accel_mps2, decel_mps2, s_m)
        return fast.speed_ahead(s, np.ascontiguousarray(limit), xp, fp, *args)
    kappa = np.abs(np.asarray(road.reference.curvature_at(np.clip(s, 0.0, road.length_m))))
    curve = np.sqrt(lat_accel_mps2 / np.maximum(kappa, 1e-9))
    allowed = np.minimum(limit, curve)
    return float(np.min(np.sqrt(allowed**2 + 2.0 * decel_mps2 * (s - s_m))))


def lane_problem(road: RouteRoad, s_m: float, d_m: float, margin_m: float) -> str | None:
    """Why the ego cannot be placed at (s, d) [m]: ``disallowed_lane`` (inside a lane its
    class may not use), ``left_road`` (more than ``margin_m`` beyond every drivable lane),
    or None."""
    if road.lane_at(s_m, d_m) is not None:
        return None
    cs = road.cross_section(np.array([float(s_m)]))
    inside = np.abs(float(d_m) - cs.center_d_m[0]) <= 0.5 * cs.width_m[0]
    if np.any(inside & ~cs.drivable[0]):
        return "disallowed_lane"
    if cs.d_lower_m[0] - margin_m <= d_m <= cs.d_upper_m[0] + margin_m:
        return None
    return "left_road"
