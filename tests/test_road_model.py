"""RouteRoad on small networks built with netconvert from plain XML (committed in
``tests/data/road_nets``; ``build.py`` there rebuilds them)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import sumolib

from oapp_sumo.sim.road_model import CrossSection, RouteRoad

W = 3.5  # our lane width [m]


def _dist_to_polyline(p: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Distance [m] of each point of p (n, 2) to the polyline poly (m, 2)."""
    a = poly[:-1][None]
    ab = (poly[1:] - poly[:-1])[None]
    ap = p[:, None] - a
    t = np.clip(np.sum(ap * ab, axis=2) / np.sum(ab * ab, axis=2), 0.0, 1.0)
    r = ap - t[..., None] * ab
    return np.hypot(r[..., 0], r[..., 1]).min(axis=1)


def _check_against_sumolib(net_file: Path, road: RouteRoad, cs: CrossSection) -> None:
    """Widths, permissions and lane ids of the cross-section agree with sumolib."""
    net = sumolib.net.readNet(str(net_file), withInternal=True)
    present = cs.lane_index >= 0
    assert np.all(np.isnan(cs.center_d_m[~present]))
    for r, k in zip(*np.nonzero(present), strict=True):
        lane = net.getLane(road.lane_ids[cs.lane_index[r, k]])
        assert cs.width_m[r, k] == pytest.approx(lane.getWidth())
        assert bool(cs.drivable[r, k]) == lane.allows("passenger")
    # slots are ordered right to left
    with np.errstate(invalid="ignore"):
        assert not np.any(np.diff(cs.center_d_m, axis=1) < 0.0)


# ------------------------------------------------------------------ networks
#: small networks built once with netconvert and committed; their plain XML and the command
#: that rebuilds them are in build.py beside them
NETS = Path(__file__).resolve().parent / "data" / "road_nets"


@pytest.fixture(scope="module")
def nets() -> dict[str, Path]:
    out = {p.name.removesuffix(".net.xml"): p for p in sorted(NETS.glob("*.net.xml"))}
    assert len(out) == 15, sorted(out)
    return out


# ------------------------------------------------------------------ straight roads
def test_straight_three_lanes_reproduces_todays_frame(nets):
    road = RouteRoad.from_net(nets["straight"], ["E1", "E2"])
    assert road.length_m == pytest.approx(1200.0, abs=1e-6)
    assert road.max_slots == 3
    s = np.linspace(0.0, road.length_m, 2401)
    cs = road.cross_section(s)
    np.testing.assert_allclose(cs.center_d_m, np.tile([0.0, W, 2 * W], (s.size, 1)), atol=1e-6)
    np.testing.assert_allclose(cs.d_lower_m, -1.75, atol=1e-6)
    np.testing.assert_allclose(cs.d_upper_m, 8.75, atol=1e-6)
    np.testing.assert_allclose(cs.divider_d_m, np.tile([1.75, 5.25], (s.size, 1)), atol=1e-6)
    assert cs.drivable.all() and cs.on_route.all()
    assert np.all(np.isinf(cs.dist_to_end_m))
    np.testing.assert_allclose(cs.speed_limit_mps[[0, -1]], 33.33)
    assert road.speed_limit_mps(100.0) == pytest.approx(33.33)
    _check_against_sumolib(nets["straight"], road, cs)
    # the frame: lane 0's centre line is y = -8.75 (SUMO spreads lanes right of the edge)
    s0, d0 = road.locate(123.0, -8.75 + 2.0)
    assert (s0, d0) == pytest.approx((123.0, 2.0), abs=1e-9)
    ss, dd = road.locate(np.array([10.0, 700.0]), np.array([-8.75, 0.0]))
    np.testing.assert_allclose(ss, [10.0, 700.0], atol=1e-9)
    np.testing.assert_allclose(dd, [0.0, 8.75], atol=1e-9)
    assert road.lane_at(50.0, 0.1) == 0
    assert road.lane_at(650.0, 3.6) == 1
    assert road.lane_at(650.0, 8.7) == 2
    assert road.lane_at(650.0, 8.8) is None
    assert road.lane_at(650.0, -1.8) is None


def test_depart_lane_moves_d_zero(nets):
    road = RouteRoad.from_net(nets["straight"], ["E1", "E2"], depart_lane=2)
    cs = road.cross_section(np.array([5.0, 900.0]))
    np.testing.assert_allclose(cs.center_d_m, [[-2 * W, -W, 0.0]] * 2, atol=1e-6)
    with pytest.raises(
        ValueError, match=r"^depart_lane 3 out of range for edge 'E1' with 3 lanes$"
    ):
        RouteRoad.from_net(nets["straight"], ["E1"], depart_lane=3)
    with pytest.raises(ValueError, match=r"^depart_lane -1 out of range for edge 'E1' "):
        RouteRoad.from_net(nets["straight"], ["E1"], depart_lane=-1)


def test_default_sumo_lane_width(nets):
    net = sumolib.net.readNet(str(nets["default_width"]))
    w = net.getLane("E_0").getWidth()
    assert w == pytest.approx(3.2)
    road = RouteRoad.from_net(nets["default_width"], ["E"])
    cs = road.cross_section(np.linspace(0.0, road.length_m, 50))
    np.testing.assert_allclose(cs.center_d_m, [[0.0, w]] * 50, atol=1e-6)
    np.testing.assert_allclose(cs.d_lower_m, -w / 2, atol=1e-6)
    np.testing.assert_allclose(cs.d_upper_m, 1.5 * w, atol=1e-6)
    np.testing.assert_allclose(cs.speed_limit_mps, 27.78)
    _check_against_sumolib(nets["default_width"], road, cs)


def test_bad_routes_rejected(nets):
    with pytest.raises(ValueError, match=r"^route edge 'nope' is not in the network$"):
        RouteRoad.from_net(nets["straight"], ["E1", "nope"])
    with pytest.raises(ValueError, match=r"^route edge 'E1' is not connected from 'E2'$"):
        RouteRoad.from_net(nets["straight"], ["E2", "E1"])
    with pytest.raises(ValueError, match=r"^route_edges is empty$"):
        RouteRoad.from_net(nets["straight"], [])
    with pytest.raises(ValueError, match=r"^route edge ':b_0' is an internal \(junction\) edge$"):
        RouteRoad.from_net(nets["straight"], ["E1", ":b_0", "E2"])
    missing = nets["straight"].with_name("missing.net.xml")
    with pytest.raises(FileNotFoundError, match=r"^SUMO network not found: .*missing\.net\.xml$"):
        RouteRoad.from_net(missing, ["E1"])
    with pytest.raises(ValueError, match=r"^no lane of edge 'F' allows vClass 'passenger'$"):
        RouteRoad.from_net(nets["bus_lane"], ["F"])


def test_from_net_passes_its_parameters_on(nets):
    """The defaults are step 1 m, sigma 10 m, grid 1 m; other values reach the build: a 2 m
    grid, a reference resampled every 2 m, no smoothing (the 35 degree kinks then stay
    corners, curvature 2 sin(35 deg) / 2 m = 0.57 1/m at a vertex, against < 0.04 smoothed)."""
    net = nets["kinks"]
    default = RouteRoad.from_net(net, ["K"])
    same = RouteRoad.from_net(net, ["K"], step_m=1.0, smoothing_sigma_m=10.0, grid_step_m=1.0)
    assert default.reference.points_xy.tolist() == same.reference.points_xy.tolist()
    n = math.ceil(default.length_m / 2.0) + 1
    coarse = RouteRoad.from_net(net, ["K"], grid_step_m=2.0)
    np.testing.assert_allclose(coarse.grid_s_m, np.linspace(0.0, coarse.length_m, n))
    spacing = np.diff(RouteRoad.from_net(net, ["K"], step_m=2.0).reference.points_xy, axis=0)
    assert 1.9 < np.hypot(*spacing.T).mean() <= 2.0
    sharp = RouteRoad.from_net(net, ["K"], smoothing_sigma_m=0.0)
    s = np.arange(0.0, sharp.length_m, 0.25)
    assert np.abs(sharp.reference.curvature_at(s)).max() > 0.3
    assert np.abs(default.reference.curvature_at(s)).max() < 0.04


def test_bus_lane_and_its_junction_lane_are_not_drivable(nets):
    """Lane 0 is bus-only on both edges, and so is its junction lane at the kinked node: no
    slot of the cross-section there is drivable for a car, and d = 0 is lane 1."""
    road = RouteRoad.from_net(nets["bus_lane"], ["E1", "E2"])
    assert road.depart_lane == 1
    grid = road.cross_section(road.grid_s_m)
    _check_against_sumolib(nets["bus_lane"], road, grid)
    junction = road.lane_ids.index(":b_0_0")
    rows = np.any(grid.lane_index == junction, axis=1)
    assert rows.sum() >= 2
    assert not grid.drivable[grid.lane_index == junction].any()
    assert grid.drivable[rows].sum(axis=1).tolist() == [2] * int(rows.sum())


def test_left_turn_with_a_junction_lane_split_in_two(nets):
    """WC -> CN turns 45 degrees left across the oncoming EC -> CW: SUMO's connection goes
    through two junction lanes (:c_2_0, 1.8 m, then :c_3_0, 12.3 m). Both are part of the
    road, which has its lane at every grid point of the route."""
    road = RouteRoad.from_net(nets["left_turn"], ["WC", "CN"])
    assert {":c_2_0", ":c_3_0"} <= set(road.lane_ids)
    grid = road.cross_section(road.grid_s_m)
    assert np.all(np.isfinite(grid.d_lower_m)) and grid.drivable.any(axis=1).all()
    assert grid.on_route[grid.lane_index >= 0].all()
    in_junction = np.isin(grid.lane_index, [road.lane_ids.index(i) for i in (":c_2_0", ":c_3_0")])
    assert in_junction.sum() >= 10  # about 14 m of junction at a 1 m grid
    _check_against_sumolib(nets["left_turn"], road, grid)


# ------------------------------------------------------------------ lane counts changing
def test_acceleration_lane(nets):
    road = RouteRoad.from_net(nets["accel"], ["A", "B", "C"])
    assert road.max_slots == 3
    net = sumolib.net.readNet(str(nets["accel"]))
    b0 = net.getLane("B_0")
    b0_end_x = b0.getShape()[-1][0]
    cs = road.cross_section(np.array([100.0, 450.0, 800.0]))
    # before and after: two lanes at 0 and 3.5; on B the added lane lies right of lane 0
    np.testing.assert_allclose(cs.center_d_m[0, :2], [0.0, W], atol=1e-6)
    np.testing.assert_allclose(cs.center_d_m[1], [-W, 0.0, W], atol=1e-6)
    np.testing.assert_allclose(cs.center_d_m[2, :2], [0.0, W], atol=1e-6)
    assert np.isnan(cs.center_d_m[0, 2]) and np.isnan(cs.center_d_m[2, 2])
    np.testing.assert_allclose(cs.d_lower_m, [-1.75, -1.75 - W, -1.75], atol=1e-6)
    np.testing.assert_allclose(cs.d_upper_m, 1.75 + W, atol=1e-6)
    assert road.lane_ids[cs.lane_index[1, 0]] == "B_0"
    # B_0 has no connection to C: off-route, ends with its lane
    assert cs.on_route[1].tolist() == [False, True, True]
    assert cs.dist_to_end_m[1, 0] == pytest.approx(b0_end_x - 450.0, abs=0.05)
    assert np.isinf(cs.dist_to_end_m[1, 1:]).all()
    assert road.lane_at(450.0, -W) == 0
    assert road.lane_at(450.0, 0.0) == 1
    _check_against_sumolib(nets["accel"], road, road.cross_section(road.grid_s_m))


def test_merging_lane_ends_at_the_merge(nets):
    road = RouteRoad.from_net(nets["merge"], ["A", "B", "C"])
    net = sumolib.net.readNet(str(nets["merge"]))
    assert net.getLane("B_0").getConnection(net.getLane("C_0")) is not None
    b0_end_x = net.getLane("B_0").getShape()[-1][0]
    cs = road.cross_section(np.array([450.0]))
    # B_0 and B_1 both feed C_0: B_0 can continue the route, but B_1 is the one lined up
    assert cs.on_route[0].tolist() == [True, True, True]
    assert cs.dist_to_end_m[0, 0] == pytest.approx(b0_end_x - 450.0, abs=0.05)
    assert np.isinf(cs.dist_to_end_m[0, 1:]).all()


def test_lane_drop(nets):
    road = RouteRoad.from_net(nets["drop"], ["A", "B"], depart_lane=1)
    net = sumolib.net.readNet(str(nets["drop"]))
    a = net.getEdge("A")
    b = net.getEdge("B")
    assert not a.getLane(0).getOutgoing() and a.getLane(1).getConnection(b.getLane(0))
    a0_end_x = a.getLane(0).getShape()[-1][0]
    s = np.array([0.0, 100.0, 400.0, 490.0])
    cs = road.cross_section(s)
    np.testing.assert_allclose(cs.center_d_m, [[-W, 0.0, W]] * 4, atol=1e-6)
    np.testing.assert_allclose(cs.dist_to_end_m[:, 0], a0_end_x - s, atol=0.05)
    assert not cs.on_route[:, 0].any() and cs.on_route[:, 1:].all()
    after = road.cross_section(np.array([700.0]))
    assert np.sum(after.lane_index >= 0) == 2
    np.testing.assert_allclose(after.center_d_m[0, :2], [0.0, W], atol=1e-6)
    np.testing.assert_allclose([after.d_lower_m[0], after.d_upper_m[0]], [-1.75, 1.75 + W])
    # s behind the end of the dropped lane: only two lanes, no gap anywhere on the route
    grid = road.cross_section(road.grid_s_m)
    assert np.all(np.isfinite(grid.d_lower_m)) and np.all(np.isfinite(grid.d_upper_m))
    _check_against_sumolib(nets["drop"], road, grid)


@pytest.mark.parametrize(
    ("route", "expected"), [(["A", "R"], [True, False, False]), (["A", "M"], [False, True, True])]
)
def test_off_ramp_on_route_mask(nets, route, expected):
    road = RouteRoad.from_net(nets["diverge"], route)
    net = sumolib.net.readNet(str(nets["diverge"]))
    a, nxt = net.getEdge("A"), net.getEdge(route[1])
    by_sumolib = [
        bool(lane.getOutgoingLanes() and a.getConnections(nxt))
        and any(c.getTo() is nxt for c in lane.getOutgoing())
        for lane in a.getLanes()
    ]
    assert by_sumolib == expected
    cs = road.cross_section(np.array([200.0]))
    assert cs.on_route[0].tolist() == expected
    for k, ok in enumerate(expected):
        if ok:
            assert math.isinf(cs.dist_to_end_m[0, k])
        else:
            # ends with its lane: at the s of the lane's end point
            end_s, _ = road.locate(*a.getLane(k).getShape()[-1])
            assert cs.dist_to_end_m[0, k] == pytest.approx(end_s - 200.0, abs=0.02)
    # the lane the route continues on keeps its d along the ramp
    if route[1] == "R":
        _, d_end = road.locate(*net.getLane("R_0").getShape()[-1])
        assert d_end == pytest.approx(0.0, abs=0.02)
    # the reference follows the route smoothly through the diverge
    s = np.arange(0.0, road.length_m, 0.5)
    h = np.unwrap(road.reference.heading_at(s))
    assert np.max(np.abs(np.diff(h))) / 0.5 < 0.05
    # the road continues without gaps, and the ego's lane is always there
    grid = road.cross_section(road.grid_s_m)
    assert np.all(np.isfinite(grid.d_lower_m))
    _check_against_sumolib(nets["diverge"], road, grid)


def test_route_from_on_ramp_keeps_the_ego_lane_at_d_zero(nets):
    road = RouteRoad.from_net(nets["onramp"], ["O", "H2", "H3"])
    net = sumolib.net.readNet(str(nets["onramp"]))
    h2_0 = net.getLane("H2_0")
    end_s, end_d = road.locate(*h2_0.getShape()[-1])
    assert end_d == pytest.approx(0.0, abs=0.02)
    s_on_h2 = road.locate(650.0, h2_0.getShape()[0][1])[0]
    cs = road.cross_section(np.array([s_on_h2, road.length_m - 1.0]))
    # on H2 the ramp lane continues as the acceleration lane at d = 0, the highway beside it
    np.testing.assert_allclose(cs.center_d_m[0], [0.0, W, 2 * W], atol=0.02)
    assert cs.on_route[0].tolist() == [False, True, True]
    assert cs.dist_to_end_m[0, 0] == pytest.approx(end_s - s_on_h2, abs=0.02)
    np.testing.assert_allclose(cs.center_d_m[1, :2], [W, 2 * W], atol=0.02)
    s = np.arange(0.0, road.length_m, 0.5)
    assert np.max(np.abs(np.diff(np.unwrap(road.reference.heading_at(s))))) / 0.5 < 0.05
    _check_against_sumolib(nets["onramp"], road, road.cross_section(road.grid_s_m))


def test_median_lane_is_not_drivable(nets):
    road = RouteRoad.from_net(nets["median"], ["E"])
    cs = road.cross_section(np.array([10.0, 400.0, 790.0]))
    assert road.max_slots == 4
    assert cs.drivable.tolist() == [[True, True, True, False]] * 3
    np.testing.assert_allclose(cs.center_d_m, [[0.0, W, 2 * W, 2.5 * W + 1.0]] * 3, atol=1e-6)
    np.testing.assert_allclose(cs.d_upper_m, 8.75, atol=1e-6)
    np.testing.assert_allclose(cs.d_lower_m, -1.75, atol=1e-6)
    assert np.isnan(cs.divider_d_m[:, 2]).all()
    assert road.lane_at(400.0, 9.5) is None
    _check_against_sumolib(nets["median"], road, cs)


def test_default_depart_lane_is_rightmost_drivable(nets):
    road = RouteRoad.from_net(nets["shoulder"], ["E"])
    assert road.depart_lane == 1
    cs = road.cross_section(np.array([400.0]))
    np.testing.assert_allclose(cs.center_d_m[0], [-1.75 - 1.25, 0.0, W], atol=1e-6)
    assert cs.drivable[0].tolist() == [False, True, True]
    assert cs.d_lower_m[0] == pytest.approx(-1.75, abs=1e-6)
    assert road.lane_at(400.0, -2.5) is None


# ------------------------------------------------------------------ curved roads
def _lane_errors(net_file: Path, road: RouteRoad, s: np.ndarray) -> np.ndarray:
    """Distance [m] of every queried lane centre to the nearest route lane shape, (n_s, K).

    Lanes are 3.5 m apart, so a centre put into the wrong lane would show as >= 1.75 m.
    """
    net = sumolib.net.readNet(str(net_file), withInternal=True)
    shapes = [np.asarray(net.getLane(i).getShape()) for i in road.lane_ids]
    cs = road.cross_section(s)
    err = np.full(cs.center_d_m.shape, np.nan)
    for k in range(cs.n_slots):
        ok = cs.lane_index[:, k] >= 0
        x, y, _ = road.reference.to_world(s[ok], cs.center_d_m[ok, k])
        pts = np.column_stack((x, y))
        err[ok, k] = np.min([_dist_to_polyline(pts, shape) for shape in shapes], axis=0)
    return err


@pytest.mark.parametrize(
    ("name", "route"), [("kinks", ["K"]), ("node_kinks", ["K0", "K1", "K2", "K3", "K4"])]
)
def test_kinks_smooth_reference_and_accurate_lanes(nets, name, route):
    road = RouteRoad.from_net(nets[name], route)
    s = np.arange(0.0, road.length_m, 0.25)
    h = np.unwrap(road.reference.heading_at(s))
    turn_per_m = np.abs(np.diff(h)) / 0.25
    kappa = np.abs(road.reference.curvature_at(s))
    # A 35 degree kink smoothed with sigma = 10 m: peak curvature of the smoothed left border
    # ~ 0.61 / (10 sqrt(2 pi)) = 0.024 1/m, ~0.034 1/m on lane 0's centre 8.75 m to its right
    # in the right-hand kinks (measured 0.034).
    assert turn_per_m.max() < 0.04
    assert kappa.max() < 0.04
    # the kinks lie near s = 250, 500, 750, 1000 (node junctions shorten the route a bit)
    kinks = np.array([250.0, 500.0, 750.0, 1000.0]) * road.length_m / 1250.0
    near = np.min(np.abs(s[:, None] - kinks[None]), axis=1) < 20.0
    err = _lane_errors(nets[name], road, s)
    assert np.isfinite(err).sum() >= 3 * s.size - 10
    far_err = np.nanmax(err[~near])
    near_err = np.nanmax(err[near])
    print(f"{name}: lane centre error {far_err:.4f} m (>20 m from a kink), {near_err:.4f} m near")
    # measured: 0.0018 / 0.0016 m away from the kinks, 0.099 / 0.132 m near them (1 m grid)
    assert far_err < 0.005, far_err
    assert near_err < 0.2, near_err
    # three lanes everywhere, lane widths in d stay close to 3.5 m
    cs = road.cross_section(s)
    assert np.all(np.sum(cs.lane_index >= 0, axis=1) == 3)
    # every lane of every edge continues the route to its end
    assert (
        cs.on_route[cs.lane_index >= 0].all()
        and np.isinf(cs.dist_to_end_m[cs.lane_index >= 0]).all()
    )
    gaps = np.diff(cs.center_d_m, axis=1)
    assert np.all(np.abs(gaps - W) < 0.25)
    # d = 0 is lane 0's centre at s = 0
    assert cs.center_d_m[0, 0] == pytest.approx(0.0, abs=1e-6)


def test_bend_curvature(nets):
    road = RouteRoad.from_net(nets["bend"], ["R"])
    arc_len = 250.0 * math.radians(80.0)
    mid = 200.0 + np.linspace(0.3, 0.7, 20) * arc_len
    np.testing.assert_allclose(road.reference.curvature_at(mid), 1.0 / 250.0, rtol=0.01)
    assert road.length_m == pytest.approx(400.0 + arc_len, rel=2e-3)
    cs = road.cross_section(np.linspace(0.0, road.length_m, 300))
    # Gaussian smoothing pulls the reference sigma^2 / (2 R) = 0.2 m into the bend; the lane
    # centre keeps its true place through the projection
    assert np.max(np.abs(cs.center_d_m[:, 0])) < 0.25
    s = np.linspace(0.0, road.length_m, 400)
    err = _lane_errors(nets["bend"], road, s)
    assert np.nanmax(err) < 0.01


# ------------------------------------------------------------------ speed
@pytest.mark.parametrize("name", ["accel", "merge", "drop", "straight"])
def test_scalar_queries_are_the_cross_section_bit_for_bit(nets, name):
    """lane_at and the scalar speed limit read one row (RouteRoad._row) instead of a
    one-point cross_section: the same values, bit for bit, at grid points, between them,
    at the blend boundaries and beyond both ends."""
    routes = {"accel": ["A", "B", "C"], "merge": ["A", "B", "C"], "drop": ["A", "B"]}
    road = RouteRoad.from_net(nets[name], routes.get(name, ["E1", "E2"]))
    rng = np.random.default_rng(5)
    grid = road.grid_s_m
    s_all = np.concatenate(
        [
            rng.uniform(-20.0, road.length_m + 20.0, 400),
            grid[::7],
            grid[:-1:5] + 0.5 * (grid[1] - grid[0]),  # f = 0.5 exactly: the nearest switches
            [0.0, road.length_m, grid[-1], -1.0, road.length_m + 1.0],
        ]
    )
    k = road.max_slots
    for s in s_all.tolist():
        cs = road.cross_section(np.array([s]))
        vals, ints = road._row(s)
        np.testing.assert_array_equal(vals[0:k], cs.center_d_m[0])
        np.testing.assert_array_equal(vals[k : 2 * k], cs.width_m[0])
        np.testing.assert_array_equal(ints[k : 2 * k] != 0, cs.drivable[0])
        assert road.speed_limit_mps(s) == float(cs.speed_limit_mps[0])
        for d in (rng.uniform(-8.0, 12.0), float(cs.center_d_m[0, 0])):
            half = 0.5 * cs.width_m[0]
            inside = cs.drivable[0] & (np.abs(d - cs.center_d_m[0]) <= half)
            hits = np.flatnonzero(inside)
            want = (
                None if not hits.size else int(hits[np.argmin(np.abs(d - cs.center_d_m[0, hits]))])
            )
            assert road.lane_at(s, d) == want, (s, d)


@pytest.mark.parametrize("name", ["straight", "bend", "accel", "merge", "drop", "bus_lane"])
def test_column_queries_are_the_cross_section_bit_for_bit(nets, name):
    """d_bounds_m and the array speed limit compute only their columns: the cross-section's
    values, bit for bit, at grid points, between them, at the blend boundaries, beyond both
    ends, in any order and on repeated calls (the cached columns)."""
    routes = {"accel": ["A", "B", "C"], "merge": ["A", "B", "C"], "drop": ["A", "B"], "bend": ["R"]}
    road = RouteRoad.from_net(nets[name], routes.get(name, ["E1", "E2"]))
    rng = np.random.default_rng(6)
    grid = road.grid_s_m
    s = np.concatenate(
        [
            rng.uniform(-20.0, road.length_m + 20.0, 400),
            grid[::7],
            grid[:-1:5] + 0.5 * (grid[1] - grid[0]),
            [0.0, road.length_m, grid[-1], -1.0, road.length_m + 1.0],
        ]
    )
    cs = road.cross_section(s)
    for _ in range(2):
        lo, hi = road.d_bounds_m(s)
        np.testing.assert_array_equal(lo, cs.d_lower_m)
        np.testing.assert_array_equal(hi, cs.d_upper_m)
        np.testing.assert_array_equal(road.speed_limit_mps(s), cs.speed_limit_mps)
    grid2 = s[:100].reshape(10, 10)
    np.testing.assert_array_equal(
        road.speed_limit_mps(grid2), cs.speed_limit_mps[:100].reshape(10, 10)
    )
    assert road.d_bounds_m(np.zeros(0))[0].shape == (0,)


# ------------------------------------------------------------------ the cache of built models
def _same_model(a: RouteRoad, b: RouteRoad) -> bool:
    """The two models hold the same values, bit for bit (their pickles are the same bytes)."""
    import pickle

    return pickle.dumps(a, protocol=5) == pickle.dumps(b, protocol=5)


def _kept(folder):
    return sorted(folder.glob("*.road.pickle"))


def test_a_cached_model_is_the_built_one_bit_for_bit(nets, tmp_path, monkeypatch):
    net = nets["kinks"]
    built = RouteRoad.from_net(net, ["K"])
    first = RouteRoad.from_net(net, ["K"], cache_dir=tmp_path)  # built and kept
    (kept,) = _kept(tmp_path)
    inode = kept.stat().st_ino
    with monkeypatch.context() as m:
        m.setattr(RouteRoad, "_build_from_net", classmethod(lambda *a, **k: 1 / 0))
        second = RouteRoad.from_net(net, ["K"], cache_dir=tmp_path)  # read, never built
    assert second is not first
    assert _same_model(built, first) and _same_model(built, second)
    x, y = built.reference.points_xy.T + 0.3  # beside the line: the same answers
    here, there = built.reference.to_frenet(x, y), second.reference.to_frenet(x, y)
    for a, b in zip(here, there, strict=True):
        assert np.asarray(a).tobytes() == np.asarray(b).tobytes()
    assert _kept(tmp_path) == [kept] and kept.stat().st_ino == inode  # read, not rewritten
    assert not list(tmp_path.glob(".*.tmp"))  # no temporary file left


def test_other_inputs_are_other_cache_files(nets, tmp_path):
    """The route, the arguments and the network's bytes are the key: none reads another's."""
    net, route = nets["straight"], ["E1", "E2"]
    RouteRoad.from_net(net, route, cache_dir=tmp_path)
    other_lane = RouteRoad.from_net(net, route, depart_lane=1, cache_dir=tmp_path)
    assert _same_model(other_lane, RouteRoad.from_net(net, route, depart_lane=1))
    RouteRoad.from_net(net, route[:1], cache_dir=tmp_path)
    copy = tmp_path / "copy" / net.name
    copy.parent.mkdir()
    copy.write_bytes(net.read_bytes())
    RouteRoad.from_net(copy, route, cache_dir=tmp_path)  # the same bytes: the same file
    assert len(_kept(tmp_path)) == 3
    copy.write_bytes(net.read_bytes().replace(b' speed="', b' speed="1'))  # faster lanes
    changed = RouteRoad.from_net(copy, route, cache_dir=tmp_path)
    assert len(_kept(tmp_path)) == 4
    assert not _same_model(changed, RouteRoad.from_net(net, route))


def test_a_damaged_or_unwritable_cache_is_built_around(nets, tmp_path, monkeypatch):
    import pickle

    net = nets["kinks"]
    built = RouteRoad.from_net(net, ["K"])
    RouteRoad.from_net(net, ["K"], cache_dir=tmp_path)
    (kept,) = _kept(tmp_path)
    kept.write_bytes(kept.read_bytes()[:1000])  # cut short (a full disk, a killed run)
    assert _same_model(built, RouteRoad.from_net(net, ["K"], cache_dir=tmp_path))
    assert _same_model(built, pickle.loads(kept.read_bytes()))  # written whole again
    blocked = tmp_path / "a-file"
    blocked.write_text("not a folder")
    assert _same_model(built, RouteRoad.from_net(net, ["K"], cache_dir=blocked))
    with pytest.raises(ValueError, match="not in the network"):  # bad input: never cached
        RouteRoad.from_net(net, ["nope"], cache_dir=tmp_path)
    assert _kept(tmp_path) == [kept]
    # a file that cannot be read (another user's) is a miss, and is not deleted
    from oapp_sumo.sim import road_model

    def unreadable(path, *a, **k):
        raise PermissionError(13, "Permission denied", str(path))

    with monkeypatch.context() as m:
        m.setattr(road_model.Path, "open", unreadable)
        assert road_model._load(kept) is None
    assert kept.is_file()


def test_the_cache_keeps_the_most_recently_used(nets, tmp_path, monkeypatch):
    import os

    from oapp_sumo.sim import road_model

    monkeypatch.setattr(road_model, "CACHE_KEEP", 2)
    net = nets["kinks"]
    names = {}
    for i, grid in enumerate((1.0, 2.0)):
        RouteRoad.from_net(net, ["K"], grid_step_m=grid, cache_dir=tmp_path)
        (names[grid],) = set(_kept(tmp_path)) - set(names.values())
        os.utime(names[grid], (1e9 + i, 1e9 + i))  # distinct times: file systems' are coarse
    # reading the older one makes it the most recently used ...
    with monkeypatch.context() as m:
        m.setattr(RouteRoad, "_build_from_net", classmethod(lambda *a, **k: 1 / 0))
        RouteRoad.from_net(net, ["K"], grid_step_m=1.0, cache_dir=tmp_path)
    # ... so a third one pushes out the other
    RouteRoad.from_net(net, ["K"], grid_step_m=3.0, cache_dir=tmp_path)
    kept = _kept(tmp_path)
    assert len(kept) == 2 and names[1.0] in kept and names[2.0] not in kept


def test_road_cache_dir_follows_the_environment(monkeypatch, tmp_path):
    from oapp_sumo.sim import road_model
    from oapp_sumo.sim.road_model import CACHE_ENV, road_cache_dir

    monkeypatch.setenv(CACHE_ENV, str(tmp_path))
    assert road_cache_dir() == tmp_path
    for off in ("off", "0", ""):
        monkeypatch.setenv(CACHE_ENV, off)
        assert road_cache_dir() is None
    monkeypatch.delenv(CACHE_ENV)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert road_cache_dir() == tmp_path / "oapp-sumo" / "roads"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setattr(road_model.Path, "home", classmethod(lambda cls: cls("~")))
    assert road_cache_dir() is None  # no home to keep it in: built every time


def test_lanes_kept_across_a_left_lane_drop_without_alignment_jump(nets):
    """netconvert places lanes right of the edge line: the two kept of four jump 2 W to the
    left within the junction (SUMO's drivers follow that, a car cannot); the road model
    names both connections and where they are."""
    road = RouteRoad.from_net(nets["left_drop"], ["A", "B"])
    jumps = sorted(road.lane_jumps, key=lambda j: j.from_id)
    assert [(j.from_id, j.to_id) for j in jumps] == [("A_0", "B_0"), ("A_1", "B_1")]
    for j in jumps:
        assert j.sideways_m == pytest.approx(2 * W)
        assert j.s_m == pytest.approx(596.0, abs=0.5)
    # networks whose lanes are aligned have none
    routes = {
        "straight": ["E1", "E2"],
        "drop": ["A", "B"],
        "kinks": ["K"],
        "node_kinks": ["K0", "K1", "K2", "K3", "K4"],
        "bend": ["R"],
    }
    for name, route in routes.items():
        assert RouteRoad.from_net(nets[name], route).lane_jumps == (), name


def test_the_cache_key_holds_the_machine_and_stray_temporary_files_go(nets, tmp_path, monkeypatch):
    import os
    import platform

    from oapp_sumo.sim import road_model

    net = nets["kinks"]
    RouteRoad.from_net(net, ["K"], cache_dir=tmp_path)
    (here,) = _kept(tmp_path)
    road_model._code_digest.cache_clear()
    monkeypatch.setattr(platform, "machine", lambda: "another-machine")
    try:
        stray = tmp_path / f".{here.name}.abc.tmp"  # a run killed while writing, long ago
        stray.write_bytes(b"half")
        os.utime(stray, (1e9, 1e9))
        fresh = tmp_path / f".{here.name}.def.tmp"  # one being written now
        fresh.write_bytes(b"half")
        RouteRoad.from_net(net, ["K"], cache_dir=tmp_path)  # another machine: its own file
        assert len(_kept(tmp_path)) == 2 and here in _kept(tmp_path)
        assert not stray.exists() and fresh.exists()
    finally:
        road_model._code_digest.cache_clear()
