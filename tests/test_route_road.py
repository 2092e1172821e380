"""The pure road model (oapp_sumo.core.route_road) on hand-made lane data: no SUMO, no files.

Roads here are straight along +x unless said otherwise, built from plain :class:`Lane` rows.
Their lanes are laid out as SUMO lays them out: right of the edge line, lane 0 the rightmost,
so lane k of an n-lane edge of width w is centred at y = -(n - k - 0.5) w below the edge line.
Every expected number follows from that layout by hand (comments give the arithmetic).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from oapp_sumo.core import route_road as rr
from oapp_sumo.core.frames import Centerline
from oapp_sumo.core.route_road import Connection, Lane, RouteRoad

W = 3.5


def lane(edge: str, k: int, n: int, x0: float, x1: float, *, pos: int, **kw) -> Lane:
    """Lane k of an n-lane straight edge from x0 to x1 (edge line y = 0), as SUMO places it."""
    width = kw.pop("width_m", W)
    y = kw.pop("y_m", -(n - k - 0.5) * W)
    return Lane(
        lane_id=f"{edge}_{k}",
        edge_pos=pos,
        internal=kw.pop("internal", False),
        lane_index=k,
        width_m=width,
        speed_mps=kw.pop("speed_mps", 30.0),
        drivable=kw.pop("drivable", True),
        shape=np.array([[x0, y], [x1, y]]),
    )


def edge(name: str, n: int, x0: float, x1: float, pos: int, **kw) -> list[Lane]:
    return [lane(name, k, n, x0, x1, pos=pos, **kw) for k in range(n)]


def road_of(edges: list[list[Lane]], conns: list[list[Connection]], depart: int = 0, **kw):
    lanes = {ln.lane_id: ln for e in edges for ln in e}
    pieces = [[ln.lane_id for ln in e] for e in edges]
    names = tuple(e[0].lane_id.split("_")[0] for e in edges)
    return RouteRoad.from_lanes(lanes, pieces, conns, names, depart, **kw)


def straight(n: int = 3, length: float = 200.0, **kw) -> RouteRoad:
    return road_of([edge("E", n, 0.0, length, 0)], [], **kw)


def drop_road() -> RouteRoad:
    """A: 3 lanes on x in [0, 100]; B: 2 lanes on [100, 200], continuing A_1 and A_2. A_0
    has no connection: it ends at x = 100. Departing in A_1 (y = -5.25) puts d = 0 there."""
    a = edge("A", 3, 0.0, 100.0, 0)
    b = edge("B", 2, 100.0, 200.0, 1)
    conns = [[Connection("A_1", (), "B_0"), Connection("A_2", (), "B_1")]]
    return road_of([a, b], conns, depart=1)


# ------------------------------------------------------------------ polyline helpers
def test_dedupe_drops_points_within_the_tolerance_of_their_predecessor() -> None:
    pts = np.array([[0.0, 0.0], [0.0, 5e-7], [1.0, 0.0], [1.0, 0.0], [1.5, 0.0], [2.0, 0.0]])
    np.testing.assert_array_equal(rr._dedupe(pts), [[0, 0], [1, 0], [1.5, 0], [2, 0]])
    # exactly the tolerance from the point before it (in the input): dropped
    np.testing.assert_array_equal(rr._dedupe(pts, tol_m=0.5), [[0, 0], [1, 0]])
    np.testing.assert_array_equal(rr._dedupe(np.array([[1.0, 1.0], [1.0, 1.0]])), [[1.0, 1.0]])
    one = np.array([[3.0, 4.0]])
    assert rr._dedupe(one) is one


def test_densify_splits_every_segment_evenly_and_keeps_the_vertices() -> None:
    pts = np.array([[0.0, 0.0], [2.5, 0.0], [2.5, 1.0], [2.5, 1.0]])
    got = rr._densify(pts, 1.0)
    # 2.5 m -> ceil(2.5) = 3 pieces of 5/6 m; 1 m -> one piece; the repeated point dropped
    np.testing.assert_allclose(
        got, [[0, 0], [2.5 / 3, 0], [5 / 3, 0], [2.5, 0], [2.5, 1.0]], atol=1e-15
    )
    np.testing.assert_array_equal(rr._densify(np.array([[1.0, 1.0]]), 1.0), [[1.0, 1.0]])


def test_resample_spaces_points_evenly_along_the_arc() -> None:
    # 2 m around a corner at step 0.5: ceil(2 / 0.5) + 1 = 5 points, the corner among them
    got = rr._resample(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]), 0.5)
    np.testing.assert_allclose(got, [[0, 0], [0.5, 0], [1, 0], [1, 0.5], [1, 1]], atol=1e-15)
    # 5 m at step 2: ceil(2.5) + 1 = 4 points 5/3 m apart
    got = rr._resample(np.array([[0.0, 0.0], [3.0, 4.0]]), 2.0)
    np.testing.assert_allclose(got, np.outer([0, 1 / 3, 2 / 3, 1], [3.0, 4.0]), atol=1e-15)
    # shorter than one step: both ends
    np.testing.assert_allclose(
        rr._resample(np.array([[0.0, 0], [0.3, 0]]), 1.0), [[0, 0], [0.3, 0]]
    )


def test_point_normals_are_unit_left_normals_of_central_differences() -> None:
    got = rr._point_normals(np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 1.0]]))
    # tangents (1, 0), ((2, 1) - (0, 0)) / 2 = (1, 0.5), (1, 1); left normal (-ty, tx)
    want = [[0, 1], [-0.5 / math.sqrt(1.25), 1 / math.sqrt(1.25)], [-1 / 2**0.5, 1 / 2**0.5]]
    np.testing.assert_allclose(got, want, atol=1e-15)


def test_offset_polyline_is_mitred() -> None:
    # east 2 m, then north 2 m (a left turn), shifted 1 m to the left: the inner corner (1, 1)
    got = rr._offset_polyline(np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]]), 1.0)
    np.testing.assert_allclose(got, [[0, 1], [1, 1], [1, 2]], atol=1e-15)
    # to the right (negative distance) around the outside: the mitre corner (3, -1)
    got = rr._offset_polyline(np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 0.0], [2.0, 2.0]]), -1.0)
    np.testing.assert_allclose(got, [[0, -1], [3, -1], [3, 2]], atol=1e-15)
    # a straight two-point line
    got = rr._offset_polyline(np.array([[0.0, 0.0], [0.0, 5.0]]), 2.0)
    np.testing.assert_allclose(got, [[-2, 0], [-2, 5]], atol=1e-15)


def test_gaussian_smooth_of_a_v_and_its_ends() -> None:
    """y = |x| at x = -20..20 (step 1), sigma 1 m: the filter runs over ceil(4 sigma / step)
    = 4 points each side with weights exp(-k^2 / 2) / sum, so the apex becomes
    sum_k w_k |k|; 5 m away from the apex the line is straight again and left as it is."""
    x = np.arange(-20.0, 21.0)
    pts = np.column_stack((x, np.abs(x)))
    got = rr._gaussian_smooth(pts, 1.0, 1.0)
    k = np.arange(-4, 5)
    w = np.exp(-0.5 * k**2.0)
    w /= w.sum()
    assert got[20, 1] == pytest.approx(float(np.sum(w * np.abs(k))), rel=1e-12)
    assert got[20, 0] == pytest.approx(0.0, abs=1e-12)
    assert got[21, 1] == pytest.approx(float(np.sum(w * np.abs(k + 1))), rel=1e-12)
    np.testing.assert_allclose(got[25:], pts[25:], atol=1e-12)
    np.testing.assert_allclose(got[:16], pts[:16], atol=1e-12)
    # the odd reflection keeps a straight line straight up to its ends, the ends exactly
    line = np.column_stack((np.arange(0.0, 10.0), 0.5 * np.arange(0.0, 10.0)))
    smooth = rr._gaussian_smooth(line, 1.0, 3.0)
    np.testing.assert_allclose(smooth, line, atol=1e-12)
    assert smooth[0].tolist() == line[0].tolist() and smooth[-1].tolist() == line[-1].tolist()


def test_gaussian_smooth_without_smoothing_returns_a_copy() -> None:
    pts = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]])
    for sigma, p in ((0.0, pts), (-1.0, pts), (5.0, pts[:2])):
        got = rr._gaussian_smooth(p, 1.0, sigma)
        np.testing.assert_array_equal(got, p)
        got[0, 0] = 99.0
        assert p[0, 0] == 0.0
    # a small positive sigma does smooth
    assert rr._gaussian_smooth(pts, 1.0, 0.5)[1, 1] < 1.0


def test_lane_length_and_cross() -> None:
    ln = lane("E", 0, 1, 0.0, 3.0, pos=0)
    ln = Lane(**{**ln.__dict__, "shape": np.array([[0.0, 0.0], [3.0, 4.0], [3.0, 4.0], [3.0, 5]])})
    assert rr._lane_length(ln) == pytest.approx(6.0)
    assert rr._lane_length(Lane(**{**ln.__dict__, "shape": np.array([[1.0, 1.0]])})) == 0.0
    assert rr._cross(np.array([1.0, 2.0]), np.array([3.0, 5.0])) == -1.0


# ------------------------------------------------------------------ raw reference
def test_raw_reference_is_the_left_border_of_the_leftmost_drivable_lane() -> None:
    lanes = {ln.lane_id: ln for ln in edge("E", 3, 0.0, 4.0, 0)}
    lanes["E_2"] = lane("E", 2, 3, 0.0, 4.0, pos=0, drivable=False, width_m=2.0, y_m=-0.5)
    # E_1 (centre y = -5.25) is the leftmost drivable lane: its left border is y = -3.5
    raw = rr._raw_reference(lanes, [["E_0", "E_1", "E_2"]], 1.0)
    np.testing.assert_allclose(raw, [[0, -3.5], [1, -3.5], [2, -3.5], [3, -3.5], [4, -3.5]])
    # no lane drivable: the leftmost of all
    for k in lanes:
        lanes[k] = Lane(**{**lanes[k].__dict__, "drivable": False})
    raw = rr._raw_reference(lanes, [["E_0", "E_1", "E_2"]], 2.0)
    np.testing.assert_allclose(raw, [[0, 0.5], [2, 0.5], [4, 0.5]])


def test_raw_reference_takes_sideways_jumps_out() -> None:
    """A: 2 lanes, left border y = 0; B: 3 lanes with a lane added on the left, its left
    border y = +3.5 (lanes at y = -5.25, -1.75, 1.75): the raw line stays at y = 0, and goes
    on straight. A third piece whose border starts behind the end is cut to what lies ahead."""
    a = edge("A", 2, 0.0, 2.0, 0)
    b = [lane("B", k, 3, 2.0, 4.0, pos=1, y_m=y) for k, y in enumerate((-5.25, -1.75, 1.75))]
    c = [lane("C", k, 3, 3.0, 6.0, pos=2, y_m=y) for k, y in enumerate((-5.25, -1.75, 1.75))]
    lanes = {ln.lane_id: ln for ln in (*a, *b, *c)}
    pieces = [[ln.lane_id for ln in p] for p in (a, b, c)]
    raw = rr._raw_reference(lanes, pieces, 1.0)
    np.testing.assert_allclose(raw, [[x, 0.0] for x in range(7)], atol=1e-12)
    # a lane dropped on the left (border y = +3.5 -> 0): the jump -3.5 is taken out too
    raw = rr._raw_reference(lanes, [pieces[1], pieces[0]], 1.0)
    np.testing.assert_allclose(raw[:3], [[2, 3.5], [3, 3.5], [4, 3.5]], atol=1e-12)


def test_raw_reference_skips_a_piece_behind_the_end_and_goes_on() -> None:
    """A (x in [0, 2]), then B lying wholly behind A's end (x in [0.5, 1.5], in line): B
    adds nothing, and C (x in [2, 5]) still continues the line: y = 0 for x = 0, 1, ..., 5."""
    a = edge("A", 2, 0.0, 2.0, 0)
    b = edge("B", 2, 0.5, 1.5, 1)
    c = edge("C", 2, 2.0, 5.0, 2)
    lanes = {ln.lane_id: ln for ln in (*a, *b, *c)}
    pieces = [[ln.lane_id for ln in p] for p in (a, b, c)]
    raw = rr._raw_reference(lanes, pieces, 1.0)
    np.testing.assert_allclose(raw, [[x, 0.0] for x in range(6)], atol=1e-12)


def test_raw_reference_joins_at_the_last_point_what_lies_more_than_a_millimetre_ahead() -> None:
    """In-line pieces, step 1 m, y = 0 throughout. (1) A [0, 2], B [2, 4], then C with
    vertices at x = 3, 4.5, 6: C is joined at B's end x = 4 from its first vertex ahead of
    it (4.5; 4.5 -> 6 densified in two): x = 0, 1, 2, 3, 4, 4.5, 5.25, 6. (2) A [0, 2], a
    short B with vertices 2, 2.5, 2.8 (reaching only 0.8 m ahead, still kept), then C
    [2.8, 5] joined at 2.8 (2.2 m densified in three): x = 0, 1, 2, 2.5, 2.8, 3.53, 4.27, 5."""
    a = edge("A", 2, 0.0, 2.0, 0)
    b = edge("B", 2, 2.0, 4.0, 1)
    c = edge("C", 2, 3.0, 6.0, 2)
    for ln in c:
        ln.shape = np.array([[3.0, ln.shape[0, 1]], [4.5, ln.shape[0, 1]], [6.0, ln.shape[0, 1]]])
    lanes = {ln.lane_id: ln for ln in (*a, *b, *c)}
    raw = rr._raw_reference(lanes, [[ln.lane_id for ln in p] for p in (a, b, c)], 1.0)
    np.testing.assert_allclose(raw[:, 0], [0, 1, 2, 3, 4, 4.5, 5.25, 6], atol=1e-12)
    np.testing.assert_allclose(raw[:, 1], 0.0, atol=1e-12)
    b = edge("B", 2, 2.0, 2.8, 1)
    for ln in b:
        ln.shape = np.array([[2.0, ln.shape[0, 1]], [2.5, ln.shape[0, 1]], [2.8, ln.shape[0, 1]]])
    c = edge("C", 2, 2.8, 5.0, 2)
    lanes = {ln.lane_id: ln for ln in (*a, *b, *c)}
    raw = rr._raw_reference(lanes, [[ln.lane_id for ln in p] for p in (a, b, c)], 1.0)
    want = [0, 1, 2, 2.5, 2.8, 2.8 + 2.2 / 3, 2.8 + 4.4 / 3, 5]
    np.testing.assert_allclose(raw[:, 0], want, atol=1e-12)
    np.testing.assert_allclose(raw[:, 1], 0.0, atol=1e-12)


def test_raw_reference_errors() -> None:
    tiny = lane("E", 0, 1, 0.0, 0.04, pos=0)
    with pytest.raises(ValueError, match=r"^the route has no lane geometry$"):
        rr._raw_reference({"E_0": tiny}, [["E_0"]], 1.0)
    with pytest.raises(ValueError, match=r"^the route has no lane geometry$"):
        rr._raw_reference({}, [[]], 1.0)


# ------------------------------------------------------------------ building
def test_straight_road_cross_section_by_hand() -> None:
    road = straight(3, 200.0)
    assert road.length_m == pytest.approx(200.0, abs=1e-9)
    assert road.max_slots == 3 and road.route_edges == ("E",) and road.depart_lane == 0
    assert road.lane_ids == ("E_0", "E_1", "E_2")
    np.testing.assert_allclose(road.grid_s_m, np.linspace(0.0, 200.0, 201), atol=1e-9)
    cs = road.cross_section(np.array([-5.0, 0.0, 37.3, 200.0, 250.0]))
    np.testing.assert_allclose(cs.s_m, [0.0, 0.0, 37.3, 200.0, 200.0], atol=1e-9)
    np.testing.assert_allclose(cs.center_d_m, [[0.0, W, 2 * W]] * 5, atol=1e-9)
    np.testing.assert_allclose(cs.width_m, W)
    np.testing.assert_allclose(cs.d_lower_m, -W / 2, atol=1e-9)
    np.testing.assert_allclose(cs.d_upper_m, 2.5 * W, atol=1e-9)
    np.testing.assert_allclose(cs.divider_d_m, [[W / 2, 1.5 * W]] * 5, atol=1e-9)
    np.testing.assert_allclose(cs.speed_limit_mps, 30.0)
    assert cs.drivable.all() and cs.on_route.all() and np.isinf(cs.dist_to_end_m).all()
    assert cs.lane_index.tolist() == [[0, 1, 2]] * 5 and cs.n_slots == 3
    # the frame: lane 0's centre (y = -8.75) is d = 0, s = x
    s, d = road.locate(np.array([12.0, 150.0]), np.array([-8.75, 0.0]))
    np.testing.assert_allclose(s, [12.0, 150.0], atol=1e-9)
    np.testing.assert_allclose(d, [0.0, 8.75], atol=1e-9)
    grid = road.grid_s_m
    grid[0] = 5.0
    assert road.grid_s_m[0] == 0.0  # a copy


def test_depart_lane_and_grid_step() -> None:
    road = straight(3, 100.0, depart=2, grid_step_m=4.0)
    assert road.depart_lane == 2
    np.testing.assert_allclose(road.grid_s_m, np.arange(0.0, 101.0, 4.0), atol=1e-9)
    np.testing.assert_allclose(
        road.cross_section(np.array([50.0])).center_d_m, [[-2 * W, -W, 0.0]], atol=1e-9
    )
    # 10 m at a 3 m step: ceil(10 / 3) + 1 = 5 grid points 2.5 m apart
    np.testing.assert_allclose(straight(1, 10.0, grid_step_m=3.0).grid_s_m, [0, 2.5, 5, 7.5, 10])


def test_lanes_passed_in_are_not_changed() -> None:
    lanes = edge("E", 2, 0.0, 50.0, 0)
    road_of([lanes], [])
    assert lanes[0].s_m.size == 0 and lanes[0].end_s_m == -math.inf and not lanes[0].on_route


def test_build_errors_name_the_argument() -> None:
    e = edge("E", 2, 0.0, 50.0, 0)
    lanes = {ln.lane_id: ln for ln in e}
    with pytest.raises(ValueError, match=r"^route_edges is empty$"):
        RouteRoad.from_lanes(lanes, [["E_0", "E_1"]], [], (), 0)
    for key in ("step_m", "grid_step_m"):
        for bad in (0.0, -1.0, math.nan):
            with pytest.raises(ValueError, match=f"^{key} must be positive, got {bad!r}$"):
                RouteRoad.from_lanes(lanes, [["E_0", "E_1"]], [], ("E",), 0, **{key: bad})
    with pytest.raises(ValueError, match=r"^connections must have one list per pair of route "):
        RouteRoad.from_lanes(lanes, [["E_0", "E_1"]], [[]], ("E",), 0)
    with pytest.raises(ValueError, match=r"^connections .*\(1\), got 0$"):
        road_of([e, edge("F", 2, 50.0, 90.0, 1)], [])
    with pytest.raises(ValueError, match=r"^depart_lane 2 is not a lane of the first route edge$"):
        RouteRoad.from_lanes(lanes, [["E_0", "E_1"]], [], ("E",), 2)
    with pytest.raises(ValueError, match=r"^depart_lane 0 is not a lane of the first route edge$"):
        RouteRoad.from_lanes(lanes, [], [], ("E",), 0)
    # a lane of the first piece that is a junction lane, or of another edge, is not a depart lane
    j = Lane(**{**e[0].__dict__, "internal": True})
    with pytest.raises(ValueError, match=r"^depart_lane 0 is not"):
        RouteRoad.from_lanes({"E_0": j, "E_1": e[1]}, [["E_0", "E_1"]], [], ("E",), 0)
    f = Lane(**{**e[0].__dict__, "edge_pos": 1})
    with pytest.raises(ValueError, match=r"^depart_lane 0 is not"):
        RouteRoad.from_lanes({"E_0": f, "E_1": e[1]}, [["E_0", "E_1"]], [], ("E",), 0)


def test_lane_drop_on_the_right() -> None:
    road = drop_road()
    assert road.length_m == pytest.approx(200.0, abs=1e-9) and road.max_slots == 3
    cs = road.cross_section(np.array([20.0, 60.0, 99.0]))
    np.testing.assert_allclose(cs.center_d_m, [[-W, 0.0, W]] * 3, atol=1e-9)
    assert cs.on_route.tolist() == [[False, True, True]] * 3
    # A_0 ends with its own lane at s = 100; A_1 and A_2 go on to the route's end
    np.testing.assert_allclose(cs.dist_to_end_m[:, 0], [80.0, 40.0, 1.0], atol=1e-9)
    assert np.isinf(cs.dist_to_end_m[:, 1:]).all()
    np.testing.assert_allclose(cs.d_lower_m, -1.5 * W, atol=1e-9)
    after = road.cross_section(np.array([101.0, 150.0, 200.0]))
    np.testing.assert_allclose(after.center_d_m[:, :2], [[0.0, W]] * 3, atol=1e-9)
    assert np.isnan(after.center_d_m[:, 2]).all() and (after.lane_index[:, 2] == -1).all()
    assert not after.drivable[:, 2].any() and not after.on_route[:, 2].any()
    assert [road.lane_ids[i] for i in after.lane_index[1, :2]] == ["B_0", "B_1"]
    np.testing.assert_allclose(after.d_lower_m, -W / 2, atol=1e-9)
    np.testing.assert_allclose(after.d_upper_m, 1.5 * W, atol=1e-9)
    np.testing.assert_allclose(after.divider_d_m[:, 0], W / 2, atol=1e-9)
    assert np.isnan(after.divider_d_m[:, 1]).all()
    assert after.on_route[:, :2].all() and np.isinf(after.dist_to_end_m[:, :2]).all()


def _merge_road(depart: int, *, reverse_connections: bool = False):
    """Three lanes B (d = 0, 3.5, 7) merging into two lanes C at d = 3.5 and 7: B_0 and B_1
    both connect to C_0, B_2 to C_1 (listed the other way round if ``reverse_connections``);
    the ego departs in lane ``depart``."""
    a = edge("B", 3, 0.0, 60.0, 0)
    c = [lane("C", k, 2, 60.0, 120.0, pos=1, y_m=y) for k, y in enumerate((-5.25, -1.75))]
    conns = [
        [
            Connection("B_0", (), "C_0"),
            Connection("B_1", (), "C_0"),
            Connection("B_2", (), "C_1"),
        ]
    ]
    if reverse_connections:
        conns = [conns[0][::-1]]
    return road_of([a, c], conns, depart=depart)


def test_merge_only_the_lane_lined_up_continues() -> None:
    """B_0 and B_1 both connect to C_0. B_1 ends 0 m beside C_0 (C_0 continues its d), B_0
    3.5 m beside it: B_0 stays on route (it has a connection) but ends with its own lane."""
    road = _merge_road(depart=1)
    cs = road.cross_section(np.array([30.0]))
    assert cs.on_route.tolist() == [[True, True, True]]
    assert cs.dist_to_end_m[0, 0] == pytest.approx(30.0, abs=1e-9)
    assert np.isinf(cs.dist_to_end_m[0, 1:]).all()
    # the same with the connections listed the other way round
    road = _merge_road(depart=1, reverse_connections=True)
    assert road.cross_section(np.array([30.0])).dist_to_end_m[0, 0] == pytest.approx(30.0)


def test_junction_lanes_carry_the_connection() -> None:
    """A (2 lanes, x in [0, 50]) -> junction lanes on [50, 60] -> B (2 lanes, [60, 110]).
    Only A_1 -> B_1 is connected: A_0 ends at s = 50 off the route; the junction lane :j_1
    continues the route and :j_0, of a connection off the route, does not exist here."""
    a = edge("A", 2, 0.0, 50.0, 0)
    j = lane(":j", 1, 2, 50.0, 60.0, pos=0, internal=True)
    b = edge("B", 2, 60.0, 110.0, 1)
    lanes = {ln.lane_id: ln for ln in (*a, j, *b)}
    pieces = [["A_0", "A_1"], [":j_1"], ["B_0", "B_1"]]
    conns = [[Connection("A_1", (":j_1",), "B_1")]]
    road = RouteRoad.from_lanes(lanes, pieces, conns, ("A", "B"), 1)
    cs = road.cross_section(np.array([25.0, 55.0, 80.0]))
    # d = 0 at A_1; A_0 is at d = -3.5
    np.testing.assert_allclose(cs.center_d_m[0, :2], [-W, 0.0], atol=1e-9)
    assert cs.on_route[0].tolist() == [False, True]
    assert cs.dist_to_end_m[0, 0] == pytest.approx(25.0, abs=1e-9)
    assert math.isinf(cs.dist_to_end_m[0, 1])
    # in the junction only :j_1 (at d = 0) is there
    assert road.lane_ids[cs.lane_index[1, 0]] == ":j_1"
    assert cs.center_d_m[1, 0] == pytest.approx(0.0, abs=1e-9) and cs.lane_index[1, 1] == -1
    assert cs.on_route[1, 0] and math.isinf(cs.dist_to_end_m[1, 0])
    # B_0 has no connection onwards but B is the last edge: on route to the end
    assert cs.on_route[2].tolist() == [True, True]
    assert np.isinf(cs.dist_to_end_m[2]).all()


def test_junction_lane_of_a_non_primary_connection_ends_with_itself() -> None:
    """A_0 and A_1 both reach B_0, A_0 through junction lane :j_0 (ending 3.5 m right of
    B_0), A_1 through :j_1 (lined up with B_0): only A_1's connection continues; A_0 ends
    with its own lane (s = 50), :j_0 with itself (s = 60)."""
    a = edge("A", 2, 0.0, 50.0, 0)
    j0 = lane(":j", 0, 2, 50.0, 60.0, pos=0, internal=True)
    j1 = lane(":j", 1, 2, 50.0, 60.0, pos=0, internal=True)
    b = [lane("B", 0, 1, 60.0, 100.0, pos=1, y_m=-1.75)]
    lanes = {ln.lane_id: ln for ln in (*a, j0, j1, *b)}
    pieces = [["A_0", "A_1"], [":j_0", ":j_1"], ["B_0"]]
    conns = [[Connection("A_0", (":j_0",), "B_0"), Connection("A_1", (":j_1",), "B_0")]]
    road = RouteRoad.from_lanes(lanes, pieces, conns, ("A", "B"), 1)
    cs = road.cross_section(np.array([20.0, 55.0]))
    assert cs.on_route.tolist() == [[True, True], [True, True]]
    np.testing.assert_allclose(cs.dist_to_end_m[:, 0], [30.0, 5.0], atol=1e-9)
    assert np.isinf(cs.dist_to_end_m[:, 1]).all()


def test_overlapping_pieces_count_once_and_the_covering_lane_is_kept() -> None:
    """Two pieces in line overlap 4 m (A_0 on [0, 52], B_0 on [48, 100]): one slot. A_0 has
    no connection (it ends at s = 52): where both are there B_0, which goes on further, is
    kept. Connected (both go on to the end), a row where only one of them covers the row's
    s keeps that one (A_0 on [0, 51.7] and B_0 on [48.3, 100] both reach rows 48 and 52 by
    the grid's half-step tolerance)."""
    a = [lane("A", 0, 1, 0.0, 52.0, pos=0)]
    b = [lane("B", 0, 1, 48.0, 100.0, pos=1)]
    road = road_of([a, b], [[]])
    assert road.max_slots == 1
    cs = road.cross_section(np.array([10.0, 49.0, 51.0, 90.0]))
    assert [road.lane_ids[i] for i in cs.lane_index[:, 0]] == ["A_0", "B_0", "B_0", "B_0"]
    assert cs.dist_to_end_m[0, 0] == pytest.approx(42.0) and not cs.on_route[0, 0]
    a = [lane("A", 0, 1, 0.0, 51.7, pos=0)]
    b = [lane("B", 0, 1, 48.3, 100.0, pos=1)]
    road = road_of([a, b], [[Connection("A_0", (), "B_0")]])
    cs = road.cross_section(np.array([48.0, 52.0]))
    assert [road.lane_ids[i] for i in cs.lane_index[:, 0]] == ["A_0", "B_0"]
    # beside each other (3.5 m apart, more than half a lane width): two slots
    b2 = [lane("B", 0, 1, 48.0, 100.0, pos=1, y_m=-1.75 - W)]
    road = road_of([a, b2], [[Connection("A_0", (), "B_0")]])
    assert road.max_slots == 2
    cs = road.cross_section(np.array([50.0]))
    assert [road.lane_ids[i] for i in cs.lane_index[0]] == ["B_0", "A_0"]


def test_cross_section_blends_only_like_rows() -> None:
    """Speed limit 30 m/s on A (x < 100), 20 m/s on B, grid rows 10 m apart: row s = 100
    holds A's lane (both pieces reach it; in line, the first listed is kept), row 110 B's.
    Between rows with the same lanes values are interpolated; across the change the nearest
    row is taken, so the limit drops half-way, at s = 105."""
    a = edge("A", 1, 0.0, 100.0, 0, speed_mps=30.0)
    b = edge("B", 1, 100.0, 200.0, 1, speed_mps=20.0)
    road = road_of([a, b], [[Connection("A_0", (), "B_0")]], grid_step_m=10.0)
    lim = road.speed_limit_mps(np.array([50.0, 94.0, 96.0, 104.0, 105.0, 106.0, 150.0]))
    np.testing.assert_allclose(lim, [30.0, 30.0, 30.0, 30.0, 20.0, 20.0, 20.0])  # 105: the next
    assert isinstance(road.speed_limit_mps(50.0), float) and road.speed_limit_mps(50) == 30.0
    assert road.speed_limit_mps(np.array([[10.0], [150.0]])).tolist() == [[30.0], [20.0]]
    # widths 3.5 -> 3.0 m: the centre (d = 0) stays, the borders are the nearest grid row's
    a = edge("A", 1, 0.0, 100.0, 0)
    b = edge("B", 1, 100.0, 200.0, 1, width_m=3.0, y_m=-1.75)
    road = road_of([a, b], [[Connection("A_0", (), "B_0")]], grid_step_m=10.0)
    cs = road.cross_section(np.array([50.0, 94.0, 96.0, 104.0, 106.0]))
    np.testing.assert_allclose(cs.d_lower_m, [-1.75, -1.75, -1.75, -1.75, -1.5], atol=1e-9)
    np.testing.assert_allclose(cs.width_m[:, 0], [3.5, 3.5, 3.5, 3.5, 3.0])


def test_cross_section_does_not_blend_across_a_lane_jumping_sideways() -> None:
    """Lane 1 straight (the reference along its left border), lane 0 (the first lane id)
    jumping 3.5 m to the right between x = 50 and 51 (departing in it: d = 0 to -3.5, lane 1
    at d = 3.5). Grid rows 10 m apart: rows 50 and 60 hold the same two lanes, but lane 0
    moved by a whole width (not within half a width), so between them the nearest row is
    taken, not a blend (which would give -1.4 at s = 54 and -2.1 at 56)."""
    e0 = lane("E", 0, 2, 0.0, 100.0, pos=0)
    jump = [[0.0, -5.25], [50.0, -5.25], [51.0, -8.75], [100.0, -8.75]]
    e0 = Lane(**{**e0.__dict__, "shape": np.array(jump)})
    e1 = lane("E", 1, 2, 0.0, 100.0, pos=0)
    road = RouteRoad.from_lanes(
        {"E_0": e0, "E_1": e1}, [["E_0", "E_1"]], [], ("E",), 0, grid_step_m=10.0
    )
    cs = road.cross_section(np.array([40.0, 50.0, 54.0, 56.0, 60.0]))
    np.testing.assert_allclose(cs.center_d_m[:, 0], [0.0, 0.0, 0.0, -W, -W], atol=1e-9)
    np.testing.assert_allclose(cs.center_d_m[:, 1], W, atol=1e-9)


def test_cross_section_does_not_blend_across_a_speed_limit_change_back() -> None:
    """Limits 30, 20, 30 m/s on A, B, C (100 m each), grid rows 10 m apart: at each change
    the limit steps half-way between the rows (s = 105 and 205), also where it goes back
    to the first edge's value."""
    a = edge("A", 1, 0.0, 100.0, 0, speed_mps=30.0)
    b = edge("B", 1, 100.0, 200.0, 1, speed_mps=20.0)
    c = edge("C", 1, 200.0, 300.0, 2, speed_mps=30.0)
    conns = [[Connection("A_0", (), "B_0")], [Connection("B_0", (), "C_0")]]
    road = road_of([a, b, c], conns, grid_step_m=10.0)
    lim = road.speed_limit_mps(np.array([104.0, 106.0, 150.0, 204.0, 206.0, 250.0]))
    np.testing.assert_allclose(lim, [30.0, 20.0, 20.0, 20.0, 30.0, 30.0])


def test_cross_section_blend_checks_compare_each_row_with_the_one_before() -> None:
    """Two roads, grid rows 10 m apart, where row 0 differs from the rows being compared.
    (1) A (x < 100): a 2 m wide A_0 beside A_1; B: B_1 straight (d = 0, departing in A_1),
    B_0 (3.5 m wide) drifting right by 1.5 m per 10 m (d = -3.5 - 0.15 (s - 100)). Rows 150
    and 160 move B_0 by 1.5 m, within half of B_0's own width (1.75 m; half of A_0's 2 m
    would not be): blended, exact for a straight drift, -11.45 at s = 153.
    (2) A: 2 lanes; B: 3, the third (left) one a non-drivable 3.5 m lane at d = 3.5 that
    jumps to 7 between x = 150 and 151. That slot is empty in row 0 but present in rows
    150 and 160, which are not blended across the jump: 3.5 at s = 154, 7 at s = 156."""
    a = [
        lane("A", 0, 2, 0.0, 100.0, pos=0, width_m=2.0, y_m=-4.5),
        lane("A", 1, 2, 0.0, 100.0, pos=0),
    ]
    b = edge("B", 2, 100.0, 200.0, 1)
    b[0].shape = np.array([[100.0, -5.25], [200.0, -20.25]])
    conns = [[Connection("A_0", (), "B_0"), Connection("A_1", (), "B_1")]]
    cs = road_of([a, b], conns, depart=1, grid_step_m=10.0).cross_section(np.array([153.0]))
    np.testing.assert_allclose(cs.center_d_m[0], [-11.45, 0.0], atol=1e-9)
    a = edge("A", 2, 0.0, 100.0, 0)
    b = edge("B", 3, 100.0, 200.0, 1, y_m=0.0)
    for k, y in enumerate((-5.25, -1.75)):
        b[k].shape = np.array([[100.0, y], [200.0, y]])
    b[2].drivable = False
    jump = [[100.0, 1.75], [150.0, 1.75], [151.0, 5.25], [200.0, 5.25]]
    b[2].shape = np.array(jump)
    conns = [[Connection("A_0", (), "B_0"), Connection("A_1", (), "B_1")]]
    cs = road_of([a, b], conns, depart=1, grid_step_m=10.0).cross_section(np.array([154.0, 156.0]))
    np.testing.assert_allclose(cs.center_d_m[:, 2], [W, 2 * W], atol=1e-9)


def test_a_lane_going_backwards_keeps_only_its_samples_beyond_the_furthest_so_far() -> None:
    """Lane 1 straight (d = 0, departing in it); lane 0 (d = -3.5) runs to x = 50, goes
    back to x = 45 while stepping 1 m right, then on to x = 100 at d = -4.5. Only samples
    beyond the furthest s so far are kept: lane 0 is at -3.5 up to s = 50, then its next
    kept sample is (51, -4.5); its backward part and the re-run of x in (45, 50] are
    dropped. Grid rows 1 m apart."""
    e0 = lane("E", 0, 2, 0.0, 100.0, pos=0)
    back = [[0.0, -5.25], [50.0, -5.25], [45.0, -6.25], [100.0, -6.25]]
    e0 = Lane(**{**e0.__dict__, "shape": np.array(back)})
    e1 = lane("E", 1, 2, 0.0, 100.0, pos=0)
    road = RouteRoad.from_lanes({"E_0": e0, "E_1": e1}, [["E_0", "E_1"]], [], ("E",), 1)
    s = np.array([30.0, 46.0, 48.0, 49.0, 50.0, 50.5, 51.0, 60.0])
    want = [-3.5, -3.5, -3.5, -3.5, -3.5, -4.0, -4.5, -4.5]
    np.testing.assert_allclose(road.cross_section(s).center_d_m[:, 0], want, atol=1e-9)


def test_every_sample_of_a_lane_is_projected_also_at_a_chunk_boundary() -> None:
    """Lanes are projected in chunks of 64 samples. Lane 1 straight (d = 0, departing in
    it); lane 0 (d = -3.5) runs straight to x = 64, its 65th sample (1 m steps), then turns
    0.7 m right within 0.6 m and goes on at d = -4.2. With that sample projected, lane 0 is
    at -3.5 at s = 64 (grid rows 1 m apart), not at -3.94 on the chord from 63 to 64.6."""
    e0 = lane("E", 0, 2, 0.0, 100.0, pos=0)
    e0.shape = np.array([[0.0, -5.25], [64.0, -5.25], [64.6, -5.95], [100.0, -5.95]])
    e1 = lane("E", 1, 2, 0.0, 100.0, pos=0)
    road = RouteRoad.from_lanes({"E_0": e0, "E_1": e1}, [["E_0", "E_1"]], [], ("E",), 1)
    cs = road.cross_section(np.array([63.0, 64.0, 66.0]))
    np.testing.assert_allclose(cs.center_d_m[:, 0], [-3.5, -3.5, -4.2], atol=1e-9)


def test_cross_section_interpolates_a_lane_moving_sideways() -> None:
    """Lane 1 straight (y = -1.75, the reference along its left border), lane 0 drifting
    from y = -5.25 to y = -6.25 over x in [0, 100]: lane 0's centre is d = -s / 100, and
    between grid points 10 m apart it is interpolated linearly (exact for a straight drift)."""
    e0 = lane("E", 0, 2, 0.0, 100.0, pos=0)
    e0 = Lane(**{**e0.__dict__, "shape": np.array([[0.0, -5.25], [100.0, -6.25]])})
    e1 = lane("E", 1, 2, 0.0, 100.0, pos=0)
    road = RouteRoad.from_lanes(
        {"E_0": e0, "E_1": e1}, [["E_0", "E_1"]], [], ("E",), 0, grid_step_m=10.0
    )
    s = np.array([12.5, 25.0, 57.0])
    cs = road.cross_section(s)
    np.testing.assert_allclose(cs.center_d_m[:, 0], -s / 100.0, atol=1e-9)
    np.testing.assert_allclose(cs.center_d_m[:, 1], W, atol=1e-9)
    np.testing.assert_allclose(cs.d_lower_m, -s / 100.0 - 1.75, atol=1e-9)
    np.testing.assert_allclose(cs.divider_d_m[:, 0], 0.5 * (-s / 100.0 + W), atol=1e-9)


def test_lane_at() -> None:
    road = straight(3, 100.0)
    assert road.lane_at(50.0, 0.0) == 0
    assert road.lane_at(50.0, 1.75) == 0  # on the divider: the lower slot (both contain it)
    assert road.lane_at(50.0, 1.76) == 1
    assert road.lane_at(50.0, 8.75) == 2  # the left border is inside
    assert road.lane_at(50.0, 8.76) is None
    assert road.lane_at(50.0, -1.75) == 0 and road.lane_at(50.0, -1.76) is None
    # a lane the vehicle may not use is not a lane for it
    e = edge("E", 2, 0.0, 100.0, 0)
    e[1] = lane("E", 1, 2, 0.0, 100.0, pos=0, drivable=False)
    road = road_of([e], [])
    assert road.lane_at(50.0, 3.5) is None and road.lane_at(50.0, 1.0) == 0


def test_lane_at_in_overlapping_lanes_takes_the_closest_centre() -> None:
    """Two lanes 2.5 m apart (more than half a 3.5 m width: two slots) overlap 1 m: between
    their borders the closer centre wins."""
    e0 = lane("E", 0, 2, 0.0, 100.0, pos=0, y_m=-4.25)
    e1 = lane("E", 1, 2, 0.0, 100.0, pos=0, y_m=-1.75)
    road = road_of([[e0, e1]], [])
    assert road.max_slots == 2
    assert road.lane_at(50.0, 1.2) == 0  # 1.2 from 0, 1.3 from 2.5
    assert road.lane_at(50.0, 1.3) == 1
    assert road.lane_at(50.0, 0.5) == 0 and road.lane_at(50.0, 2.0) == 1


# ------------------------------------------------------------------ the planner's view
def test_route_view_on_a_lane_that_continues() -> None:
    road = straight(3, 200.0)
    v = rr.route_view(road, 50.0, 0.2, 20.0, 10.0)
    assert v.ego_slot == 0 and v.lane_end_m is None and v.target_d_m is None
    assert v.here.boundaries_y_m == (-1.75, 1.75, 5.25, 8.75)
    assert v.here.y_lower_m == -1.75 and v.here.y_upper_m == 8.75
    assert v.here.lane_width_m == W and v.here.speed_limit_mps == 30.0
    assert v.here.route_pull == 0.0 and v.here.open_boundaries == () and v.here.target_y_m is None
    assert v.here.curvature_1pm == pytest.approx(0.0, abs=1e-12)
    # nothing changes ahead: one section
    assert v.corridor.x_m == (50.0,) and len(v.corridor.sections) == 1
    # off every lane
    assert rr.route_view(road, 50.0, -3.0, 20.0, 0.0).ego_slot is None


def test_route_view_pulls_towards_the_lane_that_continues() -> None:
    """Ego in A_0 at s = 20 of the lane drop (A_0 ends at s = 100: 80 m ahead) at 10 m/s:
    prepare = 12 * 10 + 60 = 180 m, urgent = 5 * 10 + 25 = 75 m, so the pull is
    (180 - 80) / (180 - 75) = 0.952; the target is A_1's centre, d = 0, and the divider
    between (d = -1.75, inner divider 0 of the boundaries -5.25, -1.75, 1.75, 5.25) opens."""
    road = drop_road()
    v = rr.route_view(road, 20.0, -3.5, 10.0, 100.0)
    assert v.ego_slot == 0
    assert v.lane_end_m == pytest.approx(80.0, abs=1e-9)
    assert v.target_d_m == pytest.approx(0.0, abs=1e-9)
    assert v.here.route_pull == pytest.approx(100.0 / 105.0, rel=1e-12)
    assert v.here.open_boundaries == (0,)
    assert v.here.boundaries_y_m == (-5.25, -1.75, 1.75, 5.25)
    assert v.here.target_y_m == pytest.approx(0.0, abs=1e-9)
    # rows 2 m apart from s = 20 to 120: the lane ends between s = 100 and 102, one new section
    assert len(v.corridor.sections) == 2
    assert v.corridor.x_m[0] == 20.0 and 98.0 <= v.corridor.x_m[1] <= 102.0
    assert v.corridor.sections[1].boundaries_y_m == (-1.75, 1.75, 5.25)
    # far from the end: no pull yet (prepare 180 m < 199 m... the lane ends 99 m ahead at s=1)
    far = rr.route_view(road, 1.0, -3.5, 0.0, 0.0)  # prepare = 60 m < 99 m
    assert far.lane_end_m == pytest.approx(99.0) and far.here.route_pull == 0.0
    assert far.target_d_m is None and far.here.target_y_m is None
    assert far.here.open_boundaries == ()
    # close to the end: full pull (urgent 25 m at v = 0; 5 m left)
    near = rr.route_view(road, 95.0, -3.5, 0.0, 0.0)
    assert near.here.route_pull == 1.0 and near.lane_end_m == pytest.approx(5.0)
    # a negative speed counts as 0; beyond the lane's end the distance left is 0
    assert rr.route_view(road, 95.0, -3.5, -5.0, 0.0).here.route_pull == 1.0


def test_route_view_needs_a_lane_per_lane_change() -> None:
    """Three lanes, only the leftmost continues: from lane 0 the target is two lanes away,
    so prepare and urgent double: 2 * (12 * 10 + 60) = 360 m, 2 * 75 = 150 m; 80 m left
    gives (360 - 80) / 210 = 4 / 3, clipped to 1; with 200 m left: 160 / 210."""
    a = edge("A", 3, 0.0, 300.0, 0)
    b = [lane("B", 0, 1, 300.0, 400.0, pos=1, y_m=-1.75)]
    road = road_of([a, b], [[Connection("A_2", (), "B_0")]])
    v = rr.route_view(road, 220.0, 0.0, 10.0, 0.0)
    assert v.target_d_m == pytest.approx(2 * W) and v.here.route_pull == 1.0
    assert v.here.open_boundaries == (0, 1)
    v = rr.route_view(road, 100.0, 0.0, 10.0, 0.0)
    assert v.here.route_pull == pytest.approx(160.0 / 210.0, rel=1e-12)
    # from lane 1 one lane away: 180 m, 75 m; 200 m left: no pull
    v = rr.route_view(road, 100.0, W, 10.0, 0.0)
    assert v.here.route_pull == 0.0 and v.target_d_m is None and v.lane_end_m == 200.0


def test_route_view_without_a_lane_to_go_to() -> None:
    """The ego's lane A_0 ends at s = 100; the only lane that goes on, A_1, is one the
    vehicle may not use: no target, no pull."""
    a = edge("A", 2, 0.0, 100.0, 0)
    a[1] = lane("A", 1, 2, 0.0, 100.0, pos=0, drivable=False)
    b = [lane("B", 0, 1, 100.0, 200.0, pos=1, y_m=-1.75)]
    road = road_of([a, b], [[Connection("A_1", (), "B_0")]])
    v = rr.route_view(road, 50.0, 0.0, 10.0, 0.0)
    assert v.ego_slot == 0 and v.lane_end_m == pytest.approx(50.0)
    assert v.target_d_m is None and v.here.route_pull == 0.0


def test_section_merges_overlapping_lanes_and_skips_repeats() -> None:
    cs = rr.CrossSection(
        s_m=np.array([0.0, 2.0, 4.0]),
        center_d_m=np.array([[0.0, 1.0, 3.5], [0.0, 1.0, 3.5], [0.0, np.nan, 3.5]]),
        width_m=np.array([[3.5, 3.5, 3.0], [3.5, 3.5, 3.0], [3.5, np.nan, 3.0]]),
        drivable=np.array([[True, True, True], [True, True, True], [True, False, True]]),
        on_route=np.ones((3, 3), bool),
        dist_to_end_m=np.full((3, 3), np.inf),
        lane_index=np.array([[0, 1, 2], [0, 1, 2], [0, -1, 2]]),
        d_lower_m=np.full(3, -1.75),
        d_upper_m=np.full(3, 5.0),
        divider_d_m=np.full((3, 2), np.nan),
        speed_limit_mps=np.array([30.0, 30.0, 25.0]),
    )
    # 1.0 - 0.0 <= 1.75: the lane at d = 1 is the one at d = 0; borders -1.75, 5.0 and the
    # divider 0.5 * ((0 + 1.75) + (3.5 - 1.5)) = 1.875; the narrower width is the lane width
    g = rr._section(cs, 0, 0.01, None, 0.0, 0.0)
    assert g.boundaries_y_m == (-1.75, 1.875, 5.0) and g.lane_width_m == 3.0
    assert g.curvature_1pm == 0.01 and g.speed_limit_mps == 30.0
    assert rr._section(cs, 1, 0.0, None, 0.0, 0.0, cache=(g.boundaries_y_m, 30.0)) is None
    assert rr._section(cs, 1, 0.0, None, 0.0, 0.0, cache=(g.boundaries_y_m, 25.0)) is not None
    assert rr._same_as_previous(cs).tolist() == [False, True, False]
    # a target but no pull opens nothing and names no target
    g = rr._section(cs, 0, 0.0, 3.5, 0.0, 0.0)
    assert g.open_boundaries == () and g.target_y_m is None and g.route_pull == 0.0
    g = rr._section(cs, 0, 0.0, 3.5, 0.5, 0.0)
    assert g.open_boundaries == (0,) and g.target_y_m == 3.5 and g.route_pull == 0.5
    g = rr._section(cs, 0, 0.0, -1.0, 0.5, 3.5)  # target to the right: the same divider
    assert g.open_boundaries == (0,)
    assert rr._section(cs, 0, 0.0, 1.875, 0.5, 3.5).open_boundaries == ()  # strictly between


def test_same_as_previous_compares_every_field_it_names() -> None:
    base = {
        "s_m": np.array([0.0, 2.0]),
        "center_d_m": np.array([[0.0, np.nan], [0.0, np.nan]]),
        "width_m": np.array([[3.5, np.nan], [3.5, np.nan]]),
        "drivable": np.array([[True, False], [True, False]]),
        "on_route": np.ones((2, 2), bool),
        "dist_to_end_m": np.full((2, 2), np.inf),
        "lane_index": np.array([[0, -1], [0, -1]]),
        "d_lower_m": np.full(2, -1.75),
        "d_upper_m": np.full(2, 1.75),
        "divider_d_m": np.full((2, 1), np.nan),
        "speed_limit_mps": np.array([30.0, 30.0]),
    }
    assert rr._same_as_previous(rr.CrossSection(**base)).tolist() == [False, True]
    for key, row in (
        ("center_d_m", [0.1, np.nan]),
        ("width_m", [3.0, np.nan]),
        ("drivable", [False, False]),
        ("speed_limit_mps", None),
    ):
        changed = {k: v.copy() for k, v in base.items()}
        if row is None:
            changed[key][1] = 20.0
        else:
            changed[key][1] = row
        assert rr._same_as_previous(rr.CrossSection(**changed)).tolist() == [False, False], key


def test_speed_ahead_slows_for_a_lower_limit_ahead() -> None:
    """30 m/s on A (x < 100), 20 m/s on B: the grid row s = 100 holds A's lane (in line,
    the first listed is kept), so 20 m/s holds from s = 100.5 on. From s = 0 with
    b = 2 m/s^2 the limit ahead is reachable if v^2 <= 20^2 + 2 * 2 * s_B, s_B = 105 the
    first point of the 5 m steps at 20 m/s: sqrt(400 + 420) = 28.64 m/s. The speed factor
    scales every limit."""
    a = edge("A", 1, 0.0, 100.0, 0, speed_mps=30.0)
    b = edge("B", 1, 100.0, 300.0, 1, speed_mps=20.0)
    road = road_of([a, b], [[Connection("A_0", (), "B_0")]])
    v = rr.speed_ahead_mps(road, 0.0, 1.0, 3.0, 2.0, 150.0)
    assert v == pytest.approx(math.sqrt(400.0 + 4.0 * 105.0), rel=1e-12)
    # not looking far enough: the limit here
    assert rr.speed_ahead_mps(road, 0.0, 1.0, 3.0, 2.0, 50.0) == pytest.approx(30.0)
    # the speed factor: 0.5 * 20 = 10 m/s at s = 105, 15 m/s here: sqrt(100 + 420) > 15
    assert rr.speed_ahead_mps(road, 0.0, 0.5, 3.0, 2.0, 150.0) == pytest.approx(15.0)
    # ahead_m below one step still looks one step ahead: s = 96 and 101 (at 20 m/s)
    assert rr.speed_ahead_mps(road, 96.0, 1.0, 3.0, 2.0, 0.0) == pytest.approx(
        math.sqrt(400.0 + 4.0 * 5.0), rel=1e-12
    )
    assert rr.speed_ahead_mps(road, 95.0, 1.0, 3.0, 2.0, 0.0) == 30.0  # s = 95 and 100
    # steps of 2 m: from s = 99, 99 and 101; from 97, 97 and 99 (both at 30 m/s)
    assert rr.speed_ahead_mps(road, 99.0, 1.0, 3.0, 2.0, 0.0, step_m=2.0) == pytest.approx(
        math.sqrt(400.0 + 4.0 * 2.0), rel=1e-12
    )
    assert rr.speed_ahead_mps(road, 97.0, 1.0, 3.0, 2.0, 0.0, step_m=2.0) == 30.0


def test_speed_ahead_on_a_curve() -> None:
    """A polyline on a circle of radius 100 m: the curve speed sqrt(a_lat / kappa) =
    sqrt(2 * 100) = 14.1 m/s is below the 30 m/s limit."""
    ang = np.linspace(0.0, 1.5, 301)
    r = 100.0 + 1.75  # lane centre; the reference (left border) has radius 100 m
    shape = np.column_stack((r * np.sin(ang), 100.0 - r * np.cos(ang)))
    ln = Lane("E_0", 0, False, 0, W, 30.0, True, shape)
    road = RouteRoad.from_lanes({"E_0": ln}, [["E_0"]], [], ("E",), 0, smoothing_sigma_m=0.0)
    v = rr.speed_ahead_mps(road, 50.0, 1.0, 2.0, 1.0, 20.0)
    # the reference is the lane centre after the offset: radius 101.75 m
    assert v == pytest.approx(math.sqrt(2.0 * r), rel=2e-3)


def test_speed_ahead_reads_the_curvature_at_the_ego_on_a_road_bending_at_its_start() -> None:
    """A 10.5 m lane bending left by 2 m from x = 2.2 (no smoothing): the reference's
    vertices are about 0.94 m apart and its curvature changes between the first and the
    third (0.008 1/m at s = 0, twice that at s = 1). At s = 0 with a hard 1000 m/s² decel
    the bound is the curve speed there, sqrt(a_lat / |kappa(0)|) (15.6 m/s), below the
    30 m/s limit. (The expectation reads kappa from the reference itself: the curvature of
    a resampled, offset polyline has no simple hand value.)"""
    shape = np.array([[0.0, -1.75], [2.2, -1.75], [10.5, 0.25]])
    ln = Lane("E_0", 0, False, 0, W, 30.0, True, shape)
    road = RouteRoad.from_lanes({"E_0": ln}, [["E_0"]], [], ("E",), 0, smoothing_sigma_m=0.0)
    k0 = abs(road.reference.curvature_at(0.0))
    assert abs(road.reference.curvature_at(1.0)) > 1.5 * k0 > 0.0
    v = rr.speed_ahead_mps(road, 0.0, 1.0, 2.0, 1000.0, 0.0)
    assert v == pytest.approx(math.sqrt(2.0 / k0), rel=1e-12)
    assert v < 20.0


def test_lane_problem() -> None:
    e = edge("E", 3, 0.0, 100.0, 0)
    e[2] = lane("E", 2, 3, 0.0, 100.0, pos=0, drivable=False)
    road = road_of([e], [])  # drivable d in [-1.75, 5.25]; E_2 at d in [5.25, 8.75]
    assert rr.lane_problem(road, 50.0, 0.0, 0.5) is None
    assert rr.lane_problem(road, 50.0, 6.0, 0.5) == "disallowed_lane"
    assert rr.lane_problem(road, 50.0, 5.25, 0.5) is None  # the border belongs to E_1
    assert rr.lane_problem(road, 50.0, -2.25, 0.5) is None  # within the margin
    assert rr.lane_problem(road, 50.0, -2.26, 0.5) == "left_road"
    assert rr.lane_problem(road, 50.0, 9.0, 0.5) == "left_road"
    road = straight(2, 100.0)  # d in [-1.75, 5.25]
    assert rr.lane_problem(road, 50.0, 5.75, 0.5) is None
    assert rr.lane_problem(road, 50.0, 5.76, 0.5) == "left_road"


# ------------------------------------------- gaps found by mutation testing (docs/testing.md)
def _cs(center, width, drivable, speed=None) -> rr.CrossSection:
    """A CrossSection with the fields _section and _same_as_previous read."""
    center = np.asarray(center, float)
    n, k = center.shape
    return rr.CrossSection(
        s_m=np.arange(n) * 2.0,
        center_d_m=center,
        width_m=np.asarray(width, float),
        drivable=np.asarray(drivable, bool),
        on_route=np.ones((n, k), bool),
        dist_to_end_m=np.full((n, k), np.inf),
        lane_index=np.tile(np.arange(k), (n, 1)),
        d_lower_m=np.zeros(n),
        d_upper_m=np.zeros(n),
        divider_d_m=np.full((n, k - 1), np.nan),
        speed_limit_mps=np.full(n, 30.0) if speed is None else np.asarray(speed, float),
    )


def test_section_hand_values() -> None:
    # a lane the vehicle may not use is left out even where its centre is known
    g = rr._section(_cs([[0.0, 3.5]], [[3.5, 3.5]], [[True, False]]), 0, 0.0, None, 0.0, 0.0)
    assert g.boundaries_y_m == (-1.75, 1.75)
    # exactly half a width apart (1.75 of 3.5) counts as the same lane; more is another one
    g = rr._section(_cs([[0.0, 1.75]], [[3.5, 3.5]], [[True, True]]), 0, 0.0, None, 0.0, 0.0)
    assert g.boundaries_y_m == (-1.75, 1.75)
    g = rr._section(_cs([[0.0, 1.76]], [[3.5, 3.5]], [[True, True]]), 0, 0.0, None, 0.0, 0.0)
    assert g.boundaries_y_m == (-1.75, 0.88, 3.51)  # 0.5 * ((0 + 1.75) + (1.76 - 1.75))
    # three widths: dividers half-way between neighbouring borders,
    # 0.5 * ((0 + 1.75) + (3.25 - 1.5)) = 1.75 and 0.5 * ((3.25 + 1.5) + (6.5 - 1.625)) = 4.8125
    cs = _cs([[0.0, 3.25, 6.5]], [[3.5, 3.0, 3.25]], [[True, True, True]])
    g = rr._section(cs, 0, 0.0, None, 0.0, 0.0)
    assert g.boundaries_y_m == (-1.75, 1.75, 4.8125, 8.125) and g.lane_width_m == 3.0
    # boundaries are rounded to 0.1 mm
    g = rr._section(_cs([[0.00004, 3.5]], [[3.5, 3.5]], [[True, True]]), 0, 0.0, None, 0.0, 0.0)
    assert g.boundaries_y_m == (-1.75, 1.75, 5.25)
    # the ego exactly on the divider: it is not strictly between the ego and the target
    cs = _cs([[0.0, 3.5]], [[3.5, 3.5]], [[True, True]])
    assert rr._section(cs, 0, 0.0, 0.0, 0.5, 1.75).open_boundaries == ()
    assert rr._section(cs, 0, 0.0, 3.5, 0.5, 1.75).open_boundaries == ()
    assert rr._section(cs, 0, 0.0, 3.5, 0.5, 1.7).open_boundaries == (0,)


def test_same_as_previous_compares_each_row_with_the_one_before() -> None:
    a, b = [0.0, 3.5], [0.0, 4.0]
    cs = _cs([a, b, b, a], [[3.5, 3.5]] * 4, [[True, True]] * 4)
    assert rr._same_as_previous(cs).tolist() == [False, False, True, False]
    # a lane appearing (NaN -> a number) is a change, NaN in both rows is not
    nan = [0.0, np.nan]
    cs = _cs([nan, a, a, nan, nan], [[3.5, 3.5]] * 5, [[True, True]] * 5)
    assert rr._same_as_previous(cs).tolist() == [False, False, True, False, True]


def test_route_view_corridor_rows_are_2_m_apart_and_start_at_the_ego() -> None:
    """Lane drop road: A_0 is in the grid row s = 100 and gone from s = 101 on. Rows every
    CORRIDOR_STEP_M = 2 m from s = 20: the change shows at s = 102. From s = 99 the first
    row after the ego's (101) already has it; with ahead_m = 0 the ego's row is the only one."""
    road = drop_road()
    assert rr.CORRIDOR_STEP_M == 2.0
    assert rr.route_view(road, 20.0, 0.0, 10.0, 100.0).corridor.x_m == (20.0, 102.0)
    assert rr.route_view(road, 99.0, 0.0, 10.0, 10.0).corridor.x_m == (99.0, 101.0)
    assert rr.route_view(road, 99.0, 0.0, 10.0, 0.0).corridor.x_m == (99.0,)
    assert rr.route_view(road, 99.0, 0.0, 10.0, -5.0).corridor.x_m == (99.0,)


def test_route_view_pull_reaches_the_later_sections() -> None:
    road = drop_road()
    v = rr.route_view(road, 20.0, -3.5, 10.0, 100.0)
    later = v.corridor.sections[1]
    assert later.target_y_m == pytest.approx(0.0, abs=1e-9)
    assert later.route_pull == pytest.approx(100.0 / 105.0, rel=1e-12)
    assert later.open_boundaries == ()  # -3.5 -> 0 crosses no divider of (-1.75, 1.75, 5.25)


def test_route_view_at_and_beyond_the_end_of_the_lane() -> None:
    """A_0 ends at s = 100: 0.5 m before it 0.5 m are left; 0.3 m beyond (the grid row
    s = 100 still holds it) the distance left is 0, not negative."""
    road = drop_road()
    assert rr.route_view(road, 99.5, -3.5, 0.0, 0.0).lane_end_m == pytest.approx(0.5)
    assert rr.route_view(road, 100.3, -3.5, 0.0, 0.0).lane_end_m == 0.0


def test_route_view_pull_at_standstill() -> None:
    """v = 0 (or below): prepare 60 m, urgent 25 m; 40 m left: (60 - 40) / 35 = 4 / 7."""
    road = drop_road()
    for v in (0.0, -5.0):
        assert rr.route_view(road, 60.0, -3.5, v, 0.0).here.route_pull == pytest.approx(4 / 7)


def _ending_lanes_road(a1_end_m: float) -> RouteRoad:
    """A: three lanes on x in [0, 100] (A_1 to ``a1_end_m``); B: one lane in line with A_2.
    A_0 has no connection (ends at 100). A_1 and A_2 both feed B_0; A_2 is lined up with
    it, so A_1 stays on route but ends with its own lane."""
    a = edge("A", 3, 0.0, 100.0, 0)
    a[1] = lane("A", 1, 3, 0.0, a1_end_m, pos=0)
    b = [lane("B", 0, 1, 100.0, 200.0, pos=1, y_m=-1.75)]
    return road_of([a, b], [[Connection("A_1", (), "B_0"), Connection("A_2", (), "B_0")]])


@pytest.mark.parametrize(("a1_end_m", "target_d_m"), [(99.5, 2 * W), (101.0, 2 * W), (101.5, W)])
def test_route_view_target_must_go_more_than_1_m_further(a1_end_m, target_d_m) -> None:
    """From A_0 (80 m left at s = 20) A_1 counts as a lane to go to only if it goes on more
    than 1 m further than A_0 (81.5 m left: yes; 81 m: no; 79.5 m: no); else A_2, which goes
    on to the route's end."""
    road = _ending_lanes_road(a1_end_m)
    cs = road.cross_section(np.array([20.0]))
    assert cs.on_route[0].tolist() == [False, True, True]
    assert cs.dist_to_end_m[0, 1] == a1_end_m - 20.0
    v = rr.route_view(road, 20.0, 0.0, 10.0, 0.0)
    assert v.ego_slot == 0 and v.target_d_m == pytest.approx(target_d_m)


def test_route_view_on_a_lane_that_is_on_route_but_ends() -> None:
    """From A_1 of the road above (on route, ending at s = 100): 80 m left at s = 20, and
    A_2, next to it, is the target."""
    road = _ending_lanes_road(100.0)
    v = rr.route_view(road, 20.0, W, 10.0, 0.0)
    assert v.ego_slot == 1 and v.lane_end_m == pytest.approx(80.0)
    assert v.target_d_m == pytest.approx(2 * W) and v.here.route_pull > 0.0


def test_route_view_targets_the_nearest_lane_that_goes_on() -> None:
    """The leftmost of three lanes ends (A_2 has no connection): the nearest lane that goes
    on is A_1, not A_0."""
    a = edge("A", 3, 0.0, 100.0, 0)
    b = [lane("B", k, 2, 100.0, 200.0, pos=1, y_m=y) for k, y in enumerate((-8.75, -5.25))]
    road = road_of([a, b], [[Connection("A_0", (), "B_0"), Connection("A_1", (), "B_1")]])
    v = rr.route_view(road, 50.0, 2 * W, 10.0, 0.0)
    assert v.ego_slot == 2 and v.target_d_m == pytest.approx(W)


def test_route_view_skips_rows_whose_section_does_not_change() -> None:
    """A shoulder (a lane the vehicle may not use) right of A_0 from s = 60 to 140 changes the
    cross-section's rows at 60 and 140 but not the section (drivable lanes only); the lane
    drop at s = 100 does. From s = 20, 200 m ahead: sections at 20 and 102 only."""
    a = edge("A", 3, 0.0, 100.0, 0)
    shoulder = Lane(
        "A_s", 0, False, 9, 2.5, 30.0, False, np.array([[60.0, -11.75], [140.0, -11.75]])
    )
    b = edge("B", 2, 100.0, 200.0, 1)
    lanes = {ln.lane_id: ln for ln in (*a, shoulder, *b)}
    pieces = [["A_0", "A_1", "A_2", "A_s"], ["B_0", "B_1"]]
    conns = [[Connection("A_1", (), "B_0"), Connection("A_2", (), "B_1")]]
    road = RouteRoad.from_lanes(lanes, pieces, conns, ("A", "B"), 1)
    cs = road.cross_section(np.array([50.0, 70.0]))
    assert not rr._same_as_previous(cs)[1]
    v = rr.route_view(road, 20.0, 0.0, 10.0, 200.0)
    assert v.corridor.x_m == (20.0, 102.0)
    assert v.corridor.sections[1].boundaries_y_m == (-1.75, 1.75, 5.25)


def test_lane_problem_on_the_outer_border_of_a_lane_it_may_not_use() -> None:
    """E_2 (not drivable) spans d in [5.25, 8.75]: its outer border is inside it."""
    e = edge("E", 3, 0.0, 100.0, 0)
    e[2] = lane("E", 2, 3, 0.0, 100.0, pos=0, drivable=False)
    road = road_of([e], [])
    cs = road.cross_section(np.array([50.0]))
    assert cs.center_d_m[0, 2] + 0.5 * cs.width_m[0, 2] == 8.75
    assert rr.lane_problem(road, 50.0, 8.75, 0.5) == "disallowed_lane"


def test_cross_section_flattens_its_input() -> None:
    road = straight(2, 100.0)
    for s in (50.0, np.array(50.0), np.array([[50.0], [60.0]])):
        cs = road.cross_section(s)
        n = np.size(s)
        assert cs.s_m.shape == (n,) and cs.center_d_m.shape == (n, 2)
        assert cs.d_upper_m.shape == (n,) and cs.divider_d_m.shape == (n, 1)


def test_cross_section_in_the_last_grid_interval() -> None:
    """E_0 ends 0.8 m before the route's end (x = 99.2 of 100; the route follows E_1): the
    grid row s = 99 holds it, the last row, s = 100, does not; s = 99.6 and 100 read that
    last row."""
    e = edge("E", 2, 0.0, 100.0, 0)
    e[0] = lane("E", 0, 2, 0.0, 99.2, pos=0)
    road = road_of([e], [])
    assert road.length_m == pytest.approx(100.0)
    cs = road.cross_section(np.array([99.0, 99.4, 99.6, 100.0]))
    assert (cs.lane_index >= 0).sum(axis=1).tolist() == [2, 2, 1, 1]
    assert cs.lane_index[:, 0].tolist() == [0, 0, 1, 1]  # slot 0: the rightmost lane there
    assert np.isinf(cs.dist_to_end_m[:2, 0]).all()  # on the last edge: on route to the end


def test_project_on_a_window_agrees_with_the_whole_reference() -> None:
    """_project solves on a window of the reference around the chunk (margin_m beyond its
    ends); with a small margin the window is tight, yet every point gets the s and d of the
    whole reference: inside, before the start and beyond the end of a circular arc (where
    a window missing the right segments would project onto the wrong piece of the arc)."""
    ang = np.linspace(0.0, 2.0, 101)  # radius 50 m, 1 m apart
    line = Centerline(np.column_stack((50.0 * np.sin(ang), 50.0 - 50.0 * np.cos(ang))))
    pts_xy = line.points_xy
    ref_s = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(pts_xy, axis=0).T))))
    for s_lo, s_hi in ((30.0, 36.0), (0.0, 3.0), (95.0, 100.0), (-8.0, -5.0), (104.0, 109.0)):
        s = np.linspace(s_lo, s_hi, 7)
        for d in (-2.0, 1.5):
            x, y, _ = line.to_world(s, np.full_like(s, d))
            pts = np.column_stack((x, y))
            got_s, got_d = rr._project(line, ref_s, pts, 0.1)
            # a window kept from an earlier call (a parallel lane's) gives the same bits
            windows: dict = {}
            rr._project(line, ref_s, pts, 0.1, windows)
            assert len(windows) == 1  # a window, not the whole reference
            (kept,) = windows.values()
            again_s, again_d = rr._project(line, ref_s, pts, 0.1, windows)
            assert list(windows.values()) == [kept]
            assert again_s.tobytes() == got_s.tobytes() and again_d.tobytes() == got_d.tobytes()
            want_s, want_d, _ = line.to_frenet(x, y)
            np.testing.assert_allclose(got_s, want_s, atol=1e-9, err_msg=f"{s_lo} {d}")
            np.testing.assert_allclose(got_d, want_d, atol=1e-9, err_msg=f"{s_lo} {d}")
    # a reference of two points: the window is the whole of it
    short = Centerline(np.array([[0.0, 0.0], [1.0, 0.0]]))
    got = rr._project(short, np.array([0.0, 1.0]), np.array([[0.5, 1.0], [3.0, -1.0]]), 0.1)
    np.testing.assert_allclose(got[0], [0.5, 3.0], atol=1e-12)
    np.testing.assert_allclose(got[1], [1.0, -1.0], atol=1e-12)


def test_every_edge_of_a_longer_route_is_on_route() -> None:
    """Four edges in line, one lane each: every lane continues the route to its end."""
    edges = [edge(name, 1, 50.0 * i, 50.0 * (i + 1), i) for i, name in enumerate("ABCD")]
    conns = [[Connection(f"{a}_0", (), f"{b}_0")] for a, b in zip("ABC", "BCD", strict=True)]
    road = road_of(edges, conns)
    cs = road.cross_section(np.array([10.0, 60.0, 110.0, 160.0]))
    assert cs.on_route[:, 0].all() and np.isinf(cs.dist_to_end_m[:, 0]).all()
    assert [road.lane_ids[i] for i in cs.lane_index[:, 0]] == ["A_0", "B_0", "C_0", "D_0"]


def test_merge_is_decided_by_the_lined_up_lane_not_by_d_zero() -> None:
    """The merge road departing in B_0 (d = 0): C_0 is at d = 3.5, in line with B_1, so B_1
    continues and B_0, though at d = 0, ends with its own lane."""
    road = _merge_road(depart=0)
    cs = road.cross_section(np.array([30.0]))
    np.testing.assert_allclose(cs.center_d_m[0], [0.0, W, 2 * W], atol=1e-9)
    assert cs.dist_to_end_m[0, 0] == pytest.approx(30.0, abs=1e-9)
    assert np.isinf(cs.dist_to_end_m[0, 1:]).all()


def test_merge_is_decided_by_the_first_and_last_samples_only() -> None:
    """B_0 (d = -3.5) and B_1 (d = 0) both connect to C_0, which starts at d = -1.5
    (y = -6.75): B_1 is 1.5 m off it, B_0 2 m, so B_1 continues and B_0 ends at x = 60
    (30 m ahead of s = 30). Side steps of 0.6 m over 0.7 m (shorter than the 1 m sample
    step, so the step's vertex is the next sample) sit next to the ends the decision reads:
    B_1 is at d = +0.6 at its second and its second-last sample (2.1 m off C_0's start,
    more than B_0's 2 m), C_0 at d = -2.1 at its second sample (B_0 1.4 m off it, B_1
    2.1 m). Read at any of those samples instead, B_0 would be the lane that continues."""
    b = edge("B", 3, 0.0, 60.0, 0)
    steps = [[0, -5.25], [0.7, -4.65], [1.4, -5.25], [58.6, -5.25], [59.3, -4.65], [60, -5.25]]
    b[1].shape = np.array(steps)
    c = [lane("C", k, 2, 60.0, 120.0, pos=1, y_m=y) for k, y in enumerate((-6.75, -1.75))]
    c[0].shape = np.array([[60, -6.75], [60.7, -7.35], [61.4, -6.75], [120, -6.75]])
    conns = [
        [
            Connection("B_0", (), "C_0"),
            Connection("B_1", (), "C_0"),
            Connection("B_2", (), "C_1"),
        ]
    ]
    cs = road_of([b, c], conns, depart=1).cross_section(np.array([30.0]))
    assert cs.on_route.tolist() == [[True, True, True]]
    assert cs.dist_to_end_m[0, 0] == pytest.approx(30.0, abs=1e-9)
    assert np.isinf(cs.dist_to_end_m[0, 1:]).all()


def test_gaussian_smooth_with_a_half_metre_step() -> None:
    """y = |x| every 0.5 m, sigma 1 m: ceil(4 / 0.5) = 8 points each side, weights
    exp(-(0.5 k)^2 / 2): the apex becomes sum_k w_k |0.5 k|."""
    x = np.arange(-10.0, 10.5, 0.5)
    pts = np.column_stack((x, np.abs(x)))
    got = rr._gaussian_smooth(pts, 0.5, 1.0)
    k = np.arange(-8, 9)
    w = np.exp(-0.5 * (0.5 * k) ** 2.0)
    w /= w.sum()
    assert got[20, 1] == pytest.approx(float(np.sum(w * np.abs(0.5 * k))), rel=1e-12)
    np.testing.assert_allclose(got[29:], pts[29:], atol=1e-12)  # 4.5 m from the apex on


def test_from_lanes_defaults() -> None:
    """1 m steps, sigma 10 m and a 1 m grid, as the docstring says."""
    e = edge("E", 1, 0.0, 60.0, 0)
    e[0] = Lane(**{**e[0].__dict__, "shape": np.array([[0.0, -1.75], [30.0, -1.75], [60.0, 5.0]])})
    lanes, pieces = {"E_0": e[0]}, [["E_0"]]
    default = RouteRoad.from_lanes(lanes, pieces, [], ("E",), 0)
    same = RouteRoad.from_lanes(
        lanes, pieces, [], ("E",), 0, step_m=1.0, smoothing_sigma_m=10.0, grid_step_m=1.0
    )
    assert default.reference.points_xy.tolist() == same.reference.points_xy.tolist()
    assert default.grid_s_m.tolist() == same.grid_s_m.tolist()


@pytest.mark.parametrize(("offset_m", "slots"), [(1.0, 1), (1.75, 2), (2.0, 2)])
def test_pieces_overlapping_by_more_than_half_a_width_count_once(offset_m, slots) -> None:
    """A_0 on [0, 52] and B_0 on [48, 100], B_0 offset_m to the right: lanes 3.5 m wide
    overlap laterally by 3.5 - offset_m, which is more than half a width (one lane) only for
    an offset below 1.75 m (module docstring)."""
    a = [lane("A", 0, 1, 0.0, 52.0, pos=0)]
    b = [lane("B", 0, 1, 48.0, 100.0, pos=1, y_m=-1.75 - offset_m)]
    road = road_of([a, b], [[Connection("A_0", (), "B_0")]])
    assert road.max_slots == slots
    cs = road.cross_section(np.array([50.0]))
    assert int((cs.lane_index[0] >= 0).sum()) == slots


@pytest.mark.parametrize("radius_m", [20.0, 50.0])
@pytest.mark.parametrize("sigma_m", [0.0, 10.0])
def test_depart_lane_is_d_zero_on_a_road_starting_in_a_bend(radius_m, sigma_m) -> None:
    """Two lanes on an arc (left border radius R, 1.5 rad): the reference is the left border
    smoothed and offset by the depart lane's d, which on a bend needs the second correction
    (the first offset is off by 0.2 to 3 mm here); d = 0 at the depart lane's start, to 1e-5 m."""
    ang = np.linspace(0.0, 1.5, 61)
    lanes = {}
    for k in range(2):
        r = radius_m + 1.75 + 3.5 * (1 - k)
        shape = np.column_stack((r * np.sin(ang), radius_m - r * np.cos(ang)))
        lanes[f"E_{k}"] = Lane(f"E_{k}", 0, False, k, W, 30.0, True, shape)
    road = RouteRoad.from_lanes(lanes, [["E_0", "E_1"]], [], ("E",), 0, smoothing_sigma_m=sigma_m)
    assert road.cross_section(np.array([0.0])).center_d_m[0, 0] == pytest.approx(0.0, abs=1e-5)


def test_a_lane_is_in_the_grid_rows_within_half_a_step_of_it() -> None:
    """Grid rows 10 m apart on a 200 m road (the route along E_1); E_0 on [15, 105] is in the
    rows from 10 to 110 (15 - 5 and 105 + 5: half a step, inclusive), covering their s from
    20 to 100; a 4 m lane on [47, 51] is in row 50 only; a right lane running 3 m past the
    route's end is in the last row."""
    e1 = lane("E", 1, 2, 0.0, 200.0, pos=0)
    e0 = lane("E", 0, 2, 15.0, 105.0, pos=0)
    road = road_of([[e0, e1]], [], depart=1, grid_step_m=10.0)
    cs = road.cross_section(road.grid_s_m)
    present = (cs.lane_index >= 0).sum(axis=1)
    assert np.flatnonzero(present == 2).tolist() == list(range(1, 12))
    short = lane("E", 0, 2, 47.0, 51.0, pos=0)
    road = road_of([[short, e1]], [], depart=1, grid_step_m=10.0)
    assert np.flatnonzero(
        (road.cross_section(road.grid_s_m).lane_index >= 0).sum(axis=1) == 2
    ).tolist() == [5]
    long = lane("E", 0, 2, 0.0, 203.0, pos=0)
    road = road_of([[long, e1]], [], depart=1)
    assert road.length_m == pytest.approx(200.0)
    assert (road.cross_section(np.array([200.0])).lane_index >= 0).sum() == 2


def test_pieces_in_line_the_row_goes_to_the_piece_covering_it() -> None:
    """A_0 on [0, 50] (no connection: it ends there) and B_0 from a grid row, s = 50, on:
    row 50 is B_0's (both cover it, B_0 goes on). A_0 on [0, 51] and B_0 from 50.5: row 50
    is covered by A_0 only (B_0 is there by the half-step tolerance), row 51 by both."""
    for a_end, b_start, rows in (
        (50.0, 50.0, ["A_0", "B_0", "B_0"]),
        (51.0, 50.5, ["A_0", "A_0", "B_0"]),
    ):
        a = [lane("A", 0, 1, 0.0, a_end, pos=0)]
        b = [lane("B", 0, 1, b_start, 100.0, pos=1)]
        road = road_of([a, b], [[]])
        cs = road.cross_section(np.array([49.0, 50.0, 51.0]))
        assert [road.lane_ids[i] for i in cs.lane_index[:, 0]] == rows, (a_end, b_start)


def test_blending_follows_a_drifting_lane_after_the_lanes_change() -> None:
    """10 m grid. The route follows E_1 (straight, y = -1.75); E_0 drifts from y = -5.25 to
    y = -9.25 over x in [0, 200], so d = -3.5 - s / 50 (0.2 m per grid step); a 3 m lane E_x
    right of it that the vehicle may not use (limit 40 m/s) exists on [0, 30] only. Where
    consecutive rows hold the same lanes (all rows from s = 40 on, unlike row 0) E_0's centre
    is interpolated between the rows, also where it has moved more than half a width away
    from its place at s = 0. The speed limit is that of the drivable lanes only."""
    e1 = lane("E", 1, 2, 0.0, 200.0, pos=0)
    e0 = lane("E", 0, 2, 0.0, 200.0, pos=0)
    e0 = Lane(**{**e0.__dict__, "shape": np.array([[0.0, -5.25], [200.0, -9.25]])})
    ex = Lane("E_x", 0, False, -1, 3.0, 40.0, False, np.array([[0.0, -8.75], [30.0, -8.75]]))
    road = RouteRoad.from_lanes(
        {"E_0": e0, "E_1": e1, "E_x": ex},
        [["E_x", "E_0", "E_1"]],
        [],
        ("E",),
        1,
        grid_step_m=10.0,
    )
    s = np.array([57.0, 123.0, 187.0])
    cs = road.cross_section(s)
    assert [road.lane_ids[i] for i in cs.lane_index[:, 0]] == ["E_0"] * 3
    np.testing.assert_allclose(cs.center_d_m[:, 0], -W - s / 50.0, atol=1e-9)
    np.testing.assert_allclose(cs.divider_d_m[:, 0], 0.5 * (-W - s / 50.0), atol=1e-9)
    start = road.cross_section(np.array([10.0]))
    assert road.lane_ids[start.lane_index[0, 0]] == "E_x" and not start.drivable[0, 0]
    assert road.speed_limit_mps(10.0) == 30.0


def test_dividers_beside_a_shoulder() -> None:
    """A 2.5 m shoulder the vehicle may not use right of two 3.5 m lanes: no divider between
    the shoulder and lane 1, one between lanes 1 and 2, half-way between their borders."""
    e = edge("E", 3, 0.0, 100.0, 0)
    e[0] = lane("E", 0, 3, 0.0, 100.0, pos=0, drivable=False, width_m=2.5, y_m=-8.25)
    road = road_of([e], [], depart=1)
    cs = road.cross_section(np.array([50.0]))
    np.testing.assert_allclose(cs.center_d_m[0], [-3.0, 0.0, W], atol=1e-9)
    assert np.isnan(cs.divider_d_m[0, 0])
    assert cs.divider_d_m[0, 1] == pytest.approx(1.75, abs=1e-9)
    assert cs.d_lower_m[0] == pytest.approx(-1.75, abs=1e-9)


def test_a_road_shorter_than_one_grid_step() -> None:
    road = straight(1, 0.6)
    np.testing.assert_allclose(road.grid_s_m, [0.0, 0.6], atol=1e-9)


# ------------------------------------------------------------------ lane jumps
def _connected(a_shape, b_shape, **kw) -> tuple[rr.LaneJump, ...]:
    """The lane jumps of one connection from a lane of shape ``a_shape`` to one of
    ``b_shape``."""
    a = Lane("a_0", 0, False, 0, W, 30.0, kw.get("a_drivable", True), np.array(a_shape, float))
    b = Lane("b_0", 1, False, 0, W, 30.0, True, np.array(b_shape, float))
    return rr.lane_jumps({"a_0": a, "b_0": b}, [[Connection("a_0", (), "b_0")]])


def test_a_connection_that_moves_sideways_is_a_lane_jump():
    (jump,) = _connected([[0, 0], [100, 0]], [[108, 7], [300, 7]])
    assert (jump.from_id, jump.to_id) == ("a_0", "b_0")
    assert jump.sideways_m == pytest.approx(7.0)
    assert jump.length_m == pytest.approx(math.hypot(8.0, 7.0))
    # a lane that ends where the next starts, straight on or a little aside: none
    assert _connected([[0, 0], [100, 0]], [[108, 0], [300, 0]]) == ()
    assert _connected([[0, 0], [100, 0]], [[108, 0.9], [300, 0.9]]) == ()
    # a ramp joining at 15 degrees along an arc: its chord follows the mean heading
    a15 = math.radians(15.0)
    ramp_end = np.array([0.0, 0.0])
    ramp = [ramp_end - 100 * np.array([math.cos(a15), -math.sin(a15)]), ramp_end]
    chord = 20.0 * np.array([math.cos(a15 / 2), -math.sin(a15 / 2)])
    assert _connected(ramp, [ramp_end + chord, ramp_end + chord + [200.0, 0.0]]) == ()
    # the same offset spread over a long distance: a lane change a car can make
    assert _connected([[0, 0], [100, 0]], [[140, 7], [300, 7]]) == ()
    # a lane the vehicle may not use is no concern
    assert _connected([[0, 0], [100, 0]], [[108, 7], [300, 7]], a_drivable=False) == ()
