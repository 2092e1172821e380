"""The compiled kernels (oapp_sumo/core/_kernels.c) give their Python references' floats,
bit for bit: the local path on random fields and roads, the projection onto road lines,
occlusion in road scenes, the bicycle model's step, the RSS state, the box collision test,
and whole runs (the same trace.csv bytes)."""

from __future__ import annotations

import collections
import copy
import dataclasses
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from oapp_sumo.core import kernels, potential
from oapp_sumo.core.frames import Centerline
from oapp_sumo.core.potential import FieldParams, Obstacles, RoadCorridor, RoadGeometry

ROOT = Path(__file__).resolve().parents[1]

needs_kernels = pytest.mark.skipif(
    kernels.compiled is None, reason="the compiled kernels are not loaded"
)


def test_the_kernels_were_built() -> None:
    """The install command of the README compiles them (a C compiler is on every machine
    the project supports); without them a step costs about 1.5x the CPU time."""
    if os.environ.get(kernels.KERNELS_ENV, "").strip().lower() == "python":
        pytest.skip("OAPP_SUMO_KERNELS=python: the references are asked for")
    assert kernels.compiled is not None, (
        "oapp_sumo/core/_kernels.c was not compiled: reinstall with `pip install -e .` on a "
        "machine with a C compiler and Python's headers, and read pip's output"
    )


def test_a_module_of_other_source_is_not_used(monkeypatch, tmp_path: Path) -> None:
    """An ABI of its own, a missing kernel or a source newer than the build: a warning, and
    the references run."""
    import types

    import oapp_sumo.core

    old = tmp_path / "_kernels.so"
    old.write_bytes(b"")
    os.utime(old, (1.0, 1.0))  # built before the source was last changed
    good = {name: (lambda *a: None) for name in kernels.FUNCTIONS}
    cases = {
        "its ABI is 1": dict(good, ABI=1),
        "it has no boxes_overlap": {
            **{k: v for k, v in good.items() if k != "boxes_overlap"},
            "ABI": kernels.ABI,
        },
        "is newer than": dict(good, ABI=kernels.ABI, __file__=str(old)),
    }
    for why, attrs in cases.items():
        fake = types.ModuleType("oapp_sumo.core._kernels")
        fake.__dict__.update(attrs)
        assert why in (kernels.stale_reason(fake) or "")
        monkeypatch.setattr(oapp_sumo.core, "_kernels", fake, raising=False)
        monkeypatch.setitem(sys.modules, "oapp_sumo.core._kernels", fake)
        monkeypatch.delenv(kernels.KERNELS_ENV, raising=False)
        with pytest.warns(RuntimeWarning, match=r"compiled kernels are not used .*pip install"):
            assert kernels._load() is None
        monkeypatch.undo()
    if kernels.compiled is not None:
        assert kernels.stale_reason(kernels.compiled) is None


def test_a_bad_kernels_setting_is_a_one_line_error(monkeypatch, capsys) -> None:
    from oapp_sumo.cli.main import main

    monkeypatch.setenv(kernels.KERNELS_ENV, "fast")
    with pytest.raises(SystemExit) as exit_:
        main(["--help"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err == (
        "oapp-sumo: error: environment OAPP_SUMO_KERNELS='fast': expected one of compiled, python"
    )
    for fine in ("python", "compiled", "", " Python "):
        monkeypatch.setenv(kernels.KERNELS_ENV, fine)
        assert kernels.env_error() is None


def _bits(a: np.ndarray) -> np.ndarray:
    """The floats' bits, every NaN as numpy's NaN: which NaN an operation on two NaNs gives
    (its sign, its payload) is the compiler's choice and not part of the promise."""
    a = np.array(a, dtype=float)
    a[np.isnan(a)] = np.nan
    return a.view(np.int64)


class _Spy:
    """The compiled module, counting the calls of each kernel (a test that compares a kernel
    with its reference must see the kernel run)."""

    def __init__(self, module) -> None:
        self._module = module
        self.calls: collections.Counter[str] = collections.Counter()

    def __getattr__(self, name: str):
        f = getattr(self._module, name)

        def counted(*args, **kwargs):
            self.calls[name] += 1
            return f(*args, **kwargs)

        return counted


@pytest.fixture
def spy(monkeypatch) -> _Spy:
    s = _Spy(kernels.compiled)
    monkeypatch.setattr(kernels, "compiled", s)
    return s


@needs_kernels
def test_numpy_sum_is_numpys_sum() -> None:
    """The kernel's sum of a zero-filled force array is np.sum's, signed zeros included."""
    rng = np.random.default_rng(3)
    for n in [*range(0, 300), 511, 1025]:
        for _ in range(8):
            a = np.zeros(n)
            if n:
                k = int(rng.integers(1, min(n, 12) + 1))
                a[rng.choice(n, k, replace=False)] = rng.normal(size=k) * 10.0 ** rng.integers(
                    -8, 8, size=k
                )
                if rng.random() < 0.3:
                    a[rng.integers(n)] = -0.0
            want, got = float(a.sum()), kernels.compiled.numpy_sum(a)
            assert _bits(np.array([got]))[0] == _bits(np.array([want]))[0], (n, a)


def _case(rng: np.random.Generator, n_obst: int, dense: bool):
    """A random field, road (or corridor) and start of a local path."""
    params = FieldParams(
        edge_cutoff_m=None if rng.random() < 0.3 else 0.8,
        route_force=0.0 if rng.random() < 0.4 else float(rng.uniform(0.1, 1.0)),
        edge_markings=bool(rng.random() < 0.7),
        heading_max_rad=float(rng.uniform(0.2, 0.6)),
    )
    lanes = int(rng.integers(1, 5))
    width = float(rng.choice([3.2, 3.5, 3.75]))

    def section() -> RoadGeometry:
        target = None if rng.random() < 0.5 else float(rng.uniform(0.0, lanes * width))
        return RoadGeometry(
            y_lower_m=-0.5 * width,
            y_upper_m=(lanes - 0.5) * width,
            lane_width_m=width,
            open_boundaries=(0,) if rng.random() < 0.3 else (),
            target_y_m=target,
            route_pull=0.0 if target is None else float(rng.uniform(0.0, 1.0)),
        )

    road = section()
    corridor = None
    if rng.random() < 0.6:
        xs = np.sort(rng.uniform(-5.0, 60.0, int(rng.integers(1, 5))))
        if np.unique(xs).size == xs.size:
            corridor = RoadCorridor(tuple(xs.tolist()), tuple(section() for _ in xs))
    spread = 25.0 if dense else 120.0
    ob = Obstacles(
        x_m=rng.uniform(-10.0, spread, n_obst),
        y_m=rng.uniform(-2.0, lanes * width, n_obst),
        a_x_m=rng.uniform(4.0, 40.0 if dense else 25.0, n_obst),
        a_y_m=rng.uniform(1.5, 5.0, n_obst),
        weight_x=rng.choice([1.0, 1.5, 2.0], n_obst),
        weight_y=rng.choice([1.0, 0.5, 0.2], n_obst),
    )
    n = int(rng.integers(2, 42))
    t = np.arange(n) * 0.1
    turn = math.inf if rng.random() < 0.4 else float(rng.uniform(0.001, 0.05))
    lo, hi = (-math.inf, math.inf) if rng.random() < 0.6 else (-0.1, float(rng.uniform(0, 0.2)))
    start = (0.0, float(rng.uniform(-1.0, lanes * width - 1.0)), float(rng.normal(0.0, 0.05)))
    step_m = float(rng.uniform(0.1, 4.0))
    vx, vy = rng.uniform(-5.0, 5.0, n_obst), rng.normal(0.0, 0.5, n_obst)
    field = potential.PathField(ob, vx, vy, t, 1.8, params)
    return field, (*start, step_m, turn, lo, hi, road, corridor)


@needs_kernels
@pytest.mark.parametrize("dense", [False, True])
def test_follow_is_the_reference_bit_for_bit(dense: bool, monkeypatch, spy) -> None:
    """400 random paths: corridors and single sections, open dividers, route pulls, edge
    cut-offs or none, clipped and free headings, 0-60 obstacles; in dense fields three or
    more obstacles act at a point (numpy's pairwise sum)."""
    rng = np.random.default_rng(11 if dense else 12)
    most = 0
    real_sums = potential.PathField._sums

    def counting(self, terms):
        nonlocal most
        most = max(most, len(terms))
        return real_sums(self, terms)

    monkeypatch.setattr(potential.PathField, "_sums", counting)
    for trial in range(200):
        n_obst = int(rng.integers(0, 61)) if trial % 10 else int(rng.integers(129, 200))
        field, args = _case(rng, n_obst, dense)
        want = field.follow_reference(*args)  # culled by its reach boxes
        whole = field.follow_reference(*args, cull=False)  # every obstacle at every point
        assert [a.tobytes() for a in whole] == [a.tobytes() for a in want]
        got = field.follow(*args)
        for w, g in zip(want, got, strict=True):
            np.testing.assert_array_equal(_bits(g), _bits(w))
    assert most >= (5 if dense else 2)
    assert spy.calls["follow"] == 200


@needs_kernels
def test_follow_takes_the_section_that_starts_at_the_point() -> None:
    """A point exactly at a section's start is on that section (bisect_right), as in
    RoadCorridor.at: point 1 lies at x = 0 + 2 cos(0) = 2.0 exactly."""
    narrow = RoadGeometry(y_lower_m=-1.75, y_upper_m=1.75)
    wide = RoadGeometry(y_lower_m=-5.25, y_upper_m=5.25, target_y_m=-3.5, route_pull=1.0)
    corridor = RoadCorridor((0.0, 2.0), (narrow, wide))
    field = potential.PathField(
        Obstacles.empty(),
        [],
        [],
        np.arange(3) * 0.1,
        1.8,
        FieldParams(route_force=0.5),
    )
    args = (0.0, 0.3, 0.0, 2.0, math.inf, -math.inf, math.inf, narrow, corridor)
    want = field.follow_reference(*args)
    assert corridor.at(2.0) is wide
    assert field.heading(1, 2.0, 0.3, wide) != field.heading(1, 2.0, 0.3, narrow)
    for w, g in zip(want, field.follow(*args), strict=True):
        np.testing.assert_array_equal(_bits(g), _bits(w))


@needs_kernels
def test_follow_where_the_reference_fails_or_broadcasts(spy) -> None:
    """A NaN start on a corridor (bisect_right puts it on the last section), an infinite
    heading with a turn limit (cos(inf): the reference raises), a zero semi-axis (a division
    by zero), times that are a strided view and scalar velocities: what the reference does."""
    corridor = RoadCorridor(
        (0.0, 2.0), (RoadGeometry(), RoadGeometry(y_lower_m=-5.25, y_upper_m=5.25))
    )
    t = (np.arange(40) * 0.1)[::2]  # a strided view
    assert not t.flags.c_contiguous
    ob = Obstacles(*(np.array([v]) for v in (30.0, 0.5, 20.0, 2.0, 1.0, 1.0)))
    field = potential.PathField(ob, 25.0, 0.0, t, 1.8, FieldParams())
    for start, kernel_runs in (((math.nan, 0.3, 0.0), 0), ((0.0, 0.3, 0.01), 1)):
        args = (*start, 2.0, math.inf, -math.inf, math.inf, RoadGeometry(), corridor)
        calls = spy.calls["follow"]
        want, got = field.follow_reference(*args), field.follow(*args)
        assert spy.calls["follow"] == calls + kernel_runs
        for w, g in zip(want, got, strict=True):
            np.testing.assert_array_equal(_bits(g), _bits(w))
    # a finite start whose heading the bounds send to inf: the kernel's NaNs, then the
    # reference's own error
    args = (0.0, 0.3, 0.0, 2.0, math.inf, math.inf, math.inf, RoadGeometry(), None)
    calls = spy.calls["follow"]
    with pytest.raises(ValueError, match="math domain error"):
        field.follow(*args)
    assert spy.calls["follow"] == calls + 1
    args = (0.0, 0.3, math.inf, 2.0, 0.01, -math.inf, math.inf, RoadGeometry(), None)
    with pytest.raises(ValueError, match="math domain error"):
        field.follow_reference(*args)
    with pytest.raises(ValueError, match="math domain error"):
        field.follow(*args)
    flat = Obstacles(*(np.array([v]) for v in (30.0, 0.3, 0.0, 2.0, 1.0, 1.0)))
    bad = potential.PathField(flat, 0.0, 0.0, t, 1.8, FieldParams())  # standing on the path
    args = (0.0, 0.3, 0.0, 2.0, math.inf, -math.inf, math.inf, RoadGeometry(), None)
    with pytest.raises(ZeroDivisionError):
        bad.follow_reference(*args)
    with pytest.raises(ZeroDivisionError):
        bad.follow(*args)
    # squares that underflow: a tiny semi-axis, a tiny d_min (the reference divides by them)
    tiny = Obstacles(*(np.array([v]) for v in (-1e-171, 0.3, 1e-170, 2.0, 1.0, 1.0)))
    near = potential.PathField(tiny, 0.0, 0.0, t, 1.8, FieldParams())
    args = (-2.0, 0.3, 0.0, 2.0, math.inf, -math.inf, math.inf, RoadGeometry(), None)
    with pytest.raises(ZeroDivisionError):
        near.follow_reference(*args)
    with pytest.raises(ZeroDivisionError):
        near.follow(*args)
    params = FieldParams(edge_min_clearance_m=1e-200)
    edge = potential.PathField(Obstacles.empty(), [], [], t, 1.8, params)
    args = (0.0, -1.85, 0.0, 2.0, math.inf, -math.inf, math.inf, RoadGeometry(), None)
    with pytest.raises(ZeroDivisionError):
        edge.follow_reference(*args)
    with pytest.raises(ZeroDivisionError):
        edge.follow(*args)


@needs_kernels
def test_follow_rejects_inconsistent_arrays() -> None:
    field, args = _case(np.random.default_rng(0), 5, True)
    x, y, h, step, turn, lo, hi, road, _ = args
    n, ob = field._t.shape[0], field._obstacles
    obst = np.stack(
        [ob.x_m, ob.y_m, field._vx, field._vy, ob.a_x_m, ob.a_y_m, ob.weight_x, ob.weight_y]
    )
    good = (
        np.empty((3, n)),
        field._t,
        obst,
        5,
        field._kernel_params,
        np.array([0.0]),
        np.array([[road.y_lower_m, road.y_upper_m, math.nan, 0.0, 0.0, 0.0]]),
        np.zeros(0),
        np.exp,
        *(x, y, h, step, turn, lo, hi),
    )
    kernels.compiled.follow(*good)
    for k, bad, err in (
        (0, np.empty((3, n + 1)), ValueError),  # a path of another length than t
        (4, np.zeros(3), ValueError),  # too few parameters
        (6, np.array([[0.0, 3.5, math.nan, 0.0, 0.0, 2.0]]), ValueError),  # no such markings
        (3, 6, ValueError),  # more obstacles than the table has
        (1, field._t.astype(np.float32), TypeError),  # not float64
        (2, np.ascontiguousarray(obst.T), ValueError),  # the table transposed
    ):
        args_bad = list(good)
        args_bad[k] = bad
        with pytest.raises(err):
            kernels.compiled.follow(*args_bad)


def _lines() -> dict[str, Centerline]:
    """Lines for the projection: a 5 km winding road of 1 m segments (pruned blocks, the
    last one short), a 40-segment bend with a node kink (every segment solved), a straight
    two-point line and an S of 300 uneven segments."""
    rng = np.random.default_rng(5)
    s = np.arange(0.0, 5003.0, 1.0)
    heading = 0.8 * np.sin(s / 300.0) + 0.3 * np.sin(s / 47.0)
    winding = np.column_stack(
        (
            np.concatenate(([0.0], np.cumsum(np.cos(heading[:-1])))),
            np.concatenate(([0.0], np.cumsum(np.sin(heading[:-1])))),
        )
    )
    a = np.linspace(0.0, 0.9, 41)
    bend = np.column_stack((300.0 * np.sin(a), 300.0 * (1.0 - np.cos(a))))
    bend[20:] += [0.0, 0.6]  # a kink where two edges meet
    steps = rng.uniform(0.5, 30.0, 300)
    h = 0.6 * np.sin(np.cumsum(steps) / 800.0)
    s_line = np.column_stack(
        (
            np.concatenate(([0.0], np.cumsum(steps * np.cos(h)))),
            np.concatenate(([0.0], np.cumsum(steps * np.sin(h)))),
        )
    )
    return {
        "winding": Centerline(winding),
        "kinked-bend": Centerline(bend),
        "straight": Centerline([[0.0, 0.0], [500.0, 0.0]]),
        "s-uneven": Centerline(s_line),
    }


@needs_kernels
@pytest.mark.parametrize("name", ["winding", "kinked-bend", "straight", "s-uneven"])
def test_frenet_is_the_reference_bit_for_bit(name: str, spy) -> None:
    """Points on the road, far from it, beyond both ends, on vertices and exactly on the
    line's axis: s, d and the heading are the reference's floats, signed zeros included."""
    from oapp_sumo.core import frames

    line = _lines()[name]
    rng = np.random.default_rng(len(name))
    s = rng.uniform(-80.0, line.length_m + 80.0, 3000)
    d = rng.normal(0.0, 8.0, 3000)
    x, y, _ = line.to_world(s, d)
    lo, hi = line.points_xy.min(axis=0) - 150.0, line.points_xy.max(axis=0) + 150.0
    pts = np.concatenate(
        [
            np.column_stack((x, y)),
            rng.uniform(lo, hi, (600, 2)),
            line.points_xy[rng.integers(0, line.points_xy.shape[0], 100)],
            line.points_xy[:: line._block],  # the vertices where blocks meet: ties across them
            np.column_stack((rng.uniform(-50.0, 550.0, 50), np.zeros(50))),
        ]
    )
    got = line.to_frenet(pts[:, 0], pts[:, 1])
    small = line.points_xy.shape[0] - 1 <= frames._SMALL_SEGMENTS
    reference = line._frenet_chunk if small else line._frenet_pruned
    want = [
        np.concatenate(c)
        for c in zip(*(reference(p[:, 0], p[:, 1]) for p in np.array_split(pts, 8)), strict=True)
    ]
    for w, g in zip(want, got, strict=True):
        np.testing.assert_array_equal(_bits(g), _bits(w))
    grid = line.to_frenet(pts[:12, 0].reshape(3, 4), pts[:12, 1].reshape(3, 4))
    assert all(a.shape == (3, 4) for a in grid)
    np.testing.assert_array_equal(grid[0].ravel(), got[0][:12])
    assert spy.calls["frenet"] == 2


@needs_kernels
def test_frenet_rejects_inconsistent_arrays() -> None:
    line = _lines()["winding"]
    segments, blocks, scalars = line._kernel_tables
    px = np.zeros(3)
    good = [np.empty((5, 3)), px, px, segments, blocks, scalars, np.empty(blocks.shape[1])]
    kernels.compiled.frenet(*good)
    for k, bad in (
        (0, np.empty((5, 2))),
        (2, np.zeros(4)),
        (3, segments[:, :-1].copy()[:-1]),
        (6, np.empty(1)),
        (5, np.concatenate([scalars[:-2], [0.0, 0.0]])),  # blocks of no segments
    ):
        args = list(good)
        args[k] = bad
        with pytest.raises(ValueError):
            kernels.compiled.frenet(*args)


def _road_scene(rng: np.random.Generator, n: int) -> np.ndarray:
    """``n`` cars on six lanes within 150 m of a sensor at the origin, some duplicated or
    bumper to bumper (ties in the union), some touching the sensor."""
    boxes = np.column_stack(
        (
            rng.uniform(-150.0, 150.0, n),
            rng.integers(-3, 3, n) * 3.5 + rng.normal(0.0, 0.3, n),
            rng.choice([4.5, 4.5, 12.0], n),
            rng.choice([1.8, 2.5], n),
            rng.normal(0.0, 0.05, n),
        )
    )
    if n >= 4:
        boxes[1] = boxes[0]  # the same box twice
        boxes[3] = boxes[2] + [boxes[2, 2], 0.0, 0.0, 0.0, 0.0]  # bumper to bumper
        boxes[3, 4] = boxes[2, 4] = 0.0
    if n >= 6:
        boxes[5] = [0.5, 0.2, 4.5, 1.8, 0.0]  # holds the sensor
    return boxes


@needs_kernels
@pytest.mark.parametrize("n", [0, 1, 2, 10, 45, 95, 96, 200, 500])
def test_occlusion_is_the_reference_bit_for_bit(n: int, monkeypatch) -> None:
    """Occluded flags and visible fractions of road scenes, all pairs tested below 96 boxes
    and the sweep's candidates from there on in the reference; with the far boxes first,
    hidden intervals start at the same angle (ties that the stable sort orders). The sensor's
    range by ``sensor_view`` (sharing the trigonometry) is ``in_sensor_range``'s."""
    from oapp_sumo.core import occlusion

    rng = np.random.default_rng(n)
    for trial in range(20 if n < 200 else 4):
        boxes = _road_scene(rng, n)
        if trial % 2:  # far boxes first: a far target (i) hidden by several near boxes (j > i)
            boxes = boxes[np.argsort(-np.hypot(boxes[:, 0], boxes[:, 1]), kind="stable")]
        sensor = rng.normal(0.0, 0.5, 2)
        tol = float(rng.choice([0.0, occlusion.DEFAULT_ANGLE_TOL_RAD, 1e-3]))
        heading = float(rng.uniform(-4.0, 4.0))
        sensor_params = occlusion.SensorParams(
            range_m=float(rng.choice([30.0, 200.0, np.inf])),
            fov_rad=float(rng.choice([occlusion.TWO_PI, 2.0, 0.3])),
        )
        spy = _Spy(kernels.compiled)
        monkeypatch.setattr(kernels, "compiled", spy)
        got = occlusion.compute_occlusion(sensor, boxes, angle_tol_rad=tol)
        got_range, got_view = occlusion.sensor_view(
            sensor, heading, boxes, sensor_params, angle_tol_rad=tol
        )
        for name in ("occlusion_rays", "occlusion_intervals", "occlusion_union"):
            assert spy.calls[name] == (2 if n else 0)  # no boxes: nothing to test
        monkeypatch.setattr(kernels, "compiled", None)
        want = occlusion.compute_occlusion(sensor, boxes, angle_tol_rad=tol)
        want_range = occlusion.in_sensor_range(sensor, heading, boxes, sensor_params)
        monkeypatch.undo()
        for res in (got, got_view):
            np.testing.assert_array_equal(res.occluded, want.occluded)
            np.testing.assert_array_equal(_bits(res.visible_fraction), _bits(want.visible_fraction))
            np.testing.assert_array_equal(res.contains_sensor, want.contains_sensor)
        np.testing.assert_array_equal(got_range, want_range)
        if n >= 45 and sensor_params.range_m == 30.0:
            assert 0 < np.count_nonzero(want_range) < n
        if n >= 45:
            assert 0 < np.count_nonzero(want.occluded) < n  # some hidden, some seen
            assert np.any((want.visible_fraction > 0) & (want.visible_fraction < 1))


@needs_kernels
def test_occlusion_at_the_edges_is_the_reference_bit_for_bit(monkeypatch) -> None:
    """Boxes whose side lies on the sensor's line (a gap of exactly 0), boxes straight
    behind the sensor (centre directions at +-pi, intervals that wrap either way), a box
    touching the sensor."""
    from oapp_sumo.core import occlusion

    rng = np.random.default_rng(11)
    side = [[10.0, 0.9, 4.5, 1.8, 0.0], [-15.0, -0.9, 4.5, 1.8, 0.0], [2.25, 5.0, 4.5, 1.8, 0.0]]
    behind = [
        [
            -float(rng.uniform(8.0, 60.0)),
            float(rng.choice([0.0, 1e-13, -1e-13, -0.0])),
            4.5,
            1.8,
            float(rng.uniform(-0.5, 0.5)),
        ]
        for _ in range(12)
    ]
    touching = [[0.0, 0.9, 4.5, 1.8, 0.0]]
    boxes = np.array(side + behind + touching)
    for _ in range(30):
        sub = boxes[rng.permutation(len(boxes))[: rng.integers(2, len(boxes) + 1)]]
        spy = _Spy(kernels.compiled)
        monkeypatch.setattr(kernels, "compiled", spy)
        got = occlusion.compute_occlusion((0.0, 0.0), sub)
        assert spy.calls["occlusion_intervals"] == 1
        monkeypatch.setattr(kernels, "compiled", None)
        want = occlusion.compute_occlusion((0.0, 0.0), sub)
        monkeypatch.undo()
        np.testing.assert_array_equal(got.occluded, want.occluded)
        np.testing.assert_array_equal(_bits(got.visible_fraction), _bits(want.visible_fraction))
        np.testing.assert_array_equal(got.contains_sensor, want.contains_sensor)


@needs_kernels
def test_occlusion_union_rejects_inconsistent_arrays() -> None:
    with pytest.raises(ValueError):
        kernels.compiled.occlusion_union(np.empty((2, 3)), np.zeros((11, 4)), 6.3, 3.1, 0.0)
    with pytest.raises(TypeError):
        kernels.compiled.occlusion_union(
            np.empty((2, 3)), np.zeros((11, 3), np.float32), 6.3, 3.1, 0.0
        )


@needs_kernels
@pytest.mark.parametrize("tyre", ["saturated", "linear"])
def test_bicycle_step_is_the_reference_bit_for_bit(tyre: str, spy) -> None:
    """2000 random steps: standing, kinematic, blended and dynamic speeds, braking to a stop
    inside a step, steps that are no multiple of the sub-step, zero steps, headings near pi."""
    from oapp_sumo.core import dynamics

    rng = np.random.default_rng(7 if tyre == "linear" else 8)
    params = dynamics.BicycleParams(tyre_model=tyre, friction_mu=float(rng.uniform(0.3, 1.1)))
    for _ in range(2000):
        speed = float(
            rng.choice([0.0, rng.uniform(0.0, 1.0), rng.uniform(1.0, 2.0), 30.0 * rng.random()])
        )
        state = dynamics.BicycleState(
            x_m=float(rng.normal(0.0, 1e3)),
            y_m=float(rng.normal(0.0, 1e3)),
            yaw_rad=float(rng.choice([rng.uniform(-math.pi, math.pi), math.pi - 1e-12, -math.pi])),
            vx_mps=speed,
            vy_mps=float(rng.normal(0.0, 0.5)),
            yaw_rate_rps=float(rng.normal(0.0, 0.3)),
        )
        u = dynamics.BicycleInput(
            steer_rad=float(rng.uniform(-0.17, 0.17)),
            accel_mps2=float(rng.choice([rng.uniform(-9.0, 3.0), -speed / 0.01, 0.0])),
        )
        dt = float(rng.choice([0.05, 0.1, 0.0, rng.uniform(0.0, 0.3), 0.0123]))
        want = dynamics.step_reference(state, u, dt, params)
        got = dynamics.step(state, u, dt, params)
        np.testing.assert_array_equal(
            _bits(np.array(dataclasses.astuple(got))), _bits(np.array(dataclasses.astuple(want)))
        )
    assert spy.calls["bicycle_step"] == 2000
    # a state that overflows: the reference's error
    huge = dynamics.BicycleState(1.79e308, 0.0, 0.0, 1e307, 0.0, 0.0)
    with pytest.raises(ValueError) as slow:
        dynamics.step_reference(huge, dynamics.BicycleInput(), 0.1, params)
    with pytest.raises(ValueError) as fast:
        dynamics.step(huge, dynamics.BicycleInput(), 0.1, params)
    assert str(fast.value) == str(slow.value)


@needs_kernels
def test_rss_state_is_the_reference_bit_for_bit(monkeypatch) -> None:
    """One ego against 1-60 obstacles: ahead and behind (and level), left, right and beside
    at the same y, standing cars, two parameter sets; and the same errors for bad input."""
    from oapp_sumo.core import rss

    rng = np.random.default_rng(21)
    for trial in range(300):
        n = int(rng.integers(1, 61))
        params = (
            rss.RSSParams() if trial % 2 else rss.RSSParams(response_time_s=0.5, lat_margin_m=0.3)
        )
        ex, ey = float(rng.normal(0.0, 50.0)), float(rng.choice([0.0, 3.5]))
        ox = ex + rng.normal(0.0, 60.0, n)
        ox[: n // 5] = ex  # level with the ego
        oy = rng.choice([0.0, 3.5, 7.0, ey], n) + rng.choice([0.0, 0.3], n)
        ovx = np.where(rng.random(n) < 0.1, 0.0, rng.uniform(0.0, 40.0, n))
        args = (
            ex,
            float(rng.choice([0.0, rng.uniform(0, 35)])),
            ey,
            float(rng.normal(0, 1)),
            ox,
            ovx,
            oy,
            rng.normal(0.0, 1.0, n),
        )
        sizes = dict(
            ego_length_m=4.5,
            ego_width_m=1.8,
            ob_length_m=rng.choice([4.5, 12.0], n),
            ob_width_m=rng.choice([1.8, 2.5], n),
            params=params,
        )
        spy = _Spy(kernels.compiled)
        monkeypatch.setattr(kernels, "compiled", spy)
        got = rss.rss_state(*args, **sizes)
        assert spy.calls["rss_state"] == 1
        monkeypatch.setattr(kernels, "compiled", None)
        want = rss.rss_state(*args, **sizes)
        monkeypatch.undo()
        for g, w in zip(got, want, strict=True):
            assert g.dtype == w.dtype and g.shape == w.shape
            np.testing.assert_array_equal(
                _bits(g) if g.dtype == float else g, _bits(w) if w.dtype == float else w
            )
    bad = np.array([1.0, -2.0])
    for kw in ({"ob_vx_mps": bad}, {"ob_y_m": np.array([0.0, np.nan])}, {"ob_width_m": bad}):
        call = dict(
            ego_x_m=0.0,
            ego_vx_mps=20.0,
            ego_y_m=0.0,
            ego_vy_mps=0.0,
            ob_x_m=np.array([10.0, 20.0]),
            ob_vx_mps=np.array([20.0, 20.0]),
            ob_y_m=np.zeros(2),
            ob_vy_mps=np.zeros(2),
            ego_length_m=4.5,
            ego_width_m=1.8,
            ob_length_m=np.full(2, 4.5),
            ob_width_m=np.full(2, 1.8),
        )
        call.update(kw)
        with pytest.raises(ValueError) as fast_error:
            rss.rss_state(**call)
        monkeypatch.setattr(kernels, "compiled", None)
        with pytest.raises(ValueError) as slow_error:
            rss.rss_state(**call)
        monkeypatch.undo()
        assert str(fast_error.value) == str(slow_error.value)


@needs_kernels
@pytest.mark.parametrize("margin_m", [0.0, 0.3, -0.5])
def test_boxes_overlap_is_the_reference(margin_m: float, spy) -> None:
    """The ego's box against 3000 boxes around it, many touching or nearly (side by side,
    nose to tail, turned), with margins: the same answers."""
    from oapp_sumo.core.geometry import boxes_overlap, boxes_overlap_reference

    rng = np.random.default_rng(int(10 * margin_m) + 5)
    for _ in range(30):
        ego = np.array([rng.normal(0, 100), rng.normal(0, 10), 4.5, 1.8, rng.normal(0, 0.5)])
        n = 100
        c, s = math.cos(ego[4]), math.sin(ego[4])
        along = rng.choice([0.0, 4.5, -4.5, 2.0], n) + rng.normal(0.0, 0.05, n)
        across = rng.choice([0.0, 1.8, -1.8, 3.5], n) + rng.normal(0.0, 0.05, n)
        boxes = np.column_stack(
            (
                ego[0] + along * c - across * s,
                ego[1] + along * s + across * c,
                rng.choice([4.5, 12.0], n),
                rng.choice([1.8, 2.5], n),
                ego[4] + rng.choice([0.0, 0.1, math.pi / 2], n),
            )
        )
        want = boxes_overlap_reference(ego, boxes, margin_m)
        got = boxes_overlap(ego, boxes, margin_m)
        assert got.dtype == bool
        np.testing.assert_array_equal(got, want)
        assert 0 < np.count_nonzero(want) < n
    assert spy.calls["boxes_overlap"] == 30
    assert boxes_overlap(ego, np.zeros((0, 5))).shape == (0,)


def _trace(args: list[str], out: Path, env_kernels: str | None) -> bytes:
    env = dict(os.environ)
    env.pop(kernels.KERNELS_ENV, None)
    if env_kernels is not None:
        env[kernels.KERNELS_ENV] = env_kernels
    cmd = [sys.executable, "-m", "oapp_sumo", *args, "--out", str(out), "--quiet"]
    subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True, text=True, env=env)
    return (out / "trace.csv").read_bytes()


@needs_kernels
@pytest.mark.sumo
@pytest.mark.slow
@pytest.mark.parametrize(
    "args",
    [
        ["run", "scenarios/paper-occlusion.yaml", "--planner", "paper-pf-oapp"],
        ["run", "tests/data/public/flow-i24/i24.sumocfg", "--ego", "ego", "--end", "30"],
    ],
    ids=["paper", "i24-traffic"],
)
def test_a_run_with_the_kernels_is_the_reference_run(args: list[str], tmp_path: Path) -> None:
    """The same trace.csv, byte for byte, with the kernels and with OAPP_SUMO_KERNELS=python."""
    fast = _trace(args, tmp_path / "kernels", None)
    slow = _trace(args, tmp_path / "reference", "python")
    assert fast == slow


def _exact_threshold(duration_s: float, tol_s: float) -> float:
    """A threshold x with ``x - tol_s == duration_s`` in floating point."""
    x = duration_s + tol_s
    for _ in range(64):
        if x - tol_s == duration_s:
            return float(x)
        x = np.nextafter(x, np.inf if x - tol_s < duration_s else -np.inf)
    raise AssertionError(f"no threshold meets {duration_s} s exactly")


@needs_kernels
@pytest.mark.parametrize("seed", range(6))
def test_perception_labels_are_the_reference_bit_for_bit(seed: int, monkeypatch) -> None:
    """Two trackers, one on the kernel and one on the reference, fed the same random
    sequence (vehicles coming, going and reordered; runs in and out of range and of the
    blind area; RSS-safe and closing flags; repeated times): the same labels, fractions,
    emergences and state after every update. The geometry is drawn, not computed (its
    kernels have their own tests)."""
    from oapp_sumo.core import perception as per
    from oapp_sumo.core.occlusion import OcclusionResult

    rng = np.random.default_rng(seed)
    steps = [0.0, 0.05, 0.1, 0.1, 0.1]
    params = per.PerceptionParams(
        emerged_clear_after_s=float(rng.choice([0.0, 0.3, 1.0])),
        min_occluded_s=float(rng.choice([0.0, 0.1, 0.3])),
        hidden_until_detected=bool(seed % 2),
    )
    if seed >= 4:  # durations that meet the thresholds exactly (binary times)
        steps = [0.0, 0.125, 0.25]
        params = dataclasses.replace(
            params,
            min_occluded_s=_exact_threshold(0.25, per.TIME_TOL_S),
            emerged_clear_after_s=_exact_threshold(0.25, per.TIME_TOL_S),
        )
    pool = [f"v{i}" for i in range(40)]
    in_range = dict.fromkeys(pool, True)
    occluded = dict.fromkeys(pool, False)
    draws: dict[str, object] = {}
    monkeypatch.setattr(per, "sensor_view", lambda *a, **k: (draws["in_range"], draws["geo"]))
    trackers = {True: per.Perception(params=params), False: per.Perception(params=params)}
    t, ids, seen = 0.0, tuple(pool[:20]), collections.Counter()
    for _step in range(400):
        t += float(rng.choice(steps))
        if rng.random() < 0.2:  # some leave, some come, the order changes
            keep = [v for v in ids if rng.random() < 0.9]
            come = [v for v in pool if v not in keep and rng.random() < 0.05]
            ids = tuple(rng.permutation(keep + come).tolist())
        for v in ids:  # runs: flip each flag now and then
            if rng.random() < 0.05:
                in_range[v] = not in_range[v]
            if rng.random() < 0.1:
                occluded[v] = not occluded[v]
        n = len(ids)
        draws["in_range"] = np.array([in_range[v] for v in ids], bool)
        frac = np.where(rng.random(n) < 0.3, rng.random(n), 1.0)
        draws["geo"] = OcclusionResult(
            np.array([occluded[v] for v in ids], bool), frac, np.zeros(n, bool)
        )
        safe = rng.random(n) < 0.7
        closing = rng.random(n) < 0.2
        boxes = np.zeros((n, 5))
        frames = {}
        for compiled, tracker in trackers.items():
            spy = _Spy(kernels.compiled if compiled else None)
            with monkeypatch.context() as m:
                m.setattr(kernels, "compiled", spy if compiled else None)
                frames[compiled] = tracker.update(t, (0.0, 0.0), 0.0, ids, boxes, safe, closing)
            assert spy.calls["perception_labels"] == (1 if compiled else 0)
        got, want = frames[True], frames[False]
        np.testing.assert_array_equal(got.labels, want.labels)
        assert got.labels.dtype == want.labels.dtype == np.int8
        np.testing.assert_array_equal(_bits(got.visible_fraction), _bits(want.visible_fraction))
        assert got.emerged_now == want.emerged_now
        a, b = trackers[True], trackers[False]
        np.testing.assert_array_equal(a._label, b._label)
        np.testing.assert_array_equal(a._held, b._held)
        for name in ("_occ_since", "_safe_since"):
            np.testing.assert_array_equal(_bits(getattr(a, name)), _bits(getattr(b, name)))
        seen.update(int(x) for x in want.labels)
        seen["emerged"] += len(want.emerged_now)
    assert trackers[True].events == trackers[False].events
    assert all(seen[k] > 0 for k in (0, 1, 2, 3, "emerged")), seen  # every label was hit


@needs_kernels
def test_perception_labels_rejects_inconsistent_arrays() -> None:
    z, b = np.zeros(3), np.zeros(3, bool)
    args = [np.zeros(4, np.int8), np.zeros(4), np.zeros(4), np.zeros(4, bool), z, b, b, b, z]
    state = [np.arange(3), np.zeros(2, np.int8), np.zeros(2), np.zeros(2), np.zeros(2, bool), b]
    codes = (0, 1, 2, 3, -1)
    with pytest.raises(IndexError):  # row 2 of a state of two entries
        kernels.compiled.perception_labels(*args, *state, 0.0, 0, 0.1, 1.0, codes)
    state[0] = np.array([0, 1, -1])
    assert kernels.compiled.perception_labels(*args, *state, 0.0, 0, 0.1, 1.0, codes) == 0
    with pytest.raises(ValueError, match="inconsistent"):
        kernels.compiled.perception_labels(*args[:-1], z[:2], *state, 0.0, 0, 0.1, 1.0, codes)
    with pytest.raises(TypeError):  # labels of another type
        kernels.compiled.perception_labels(np.zeros(4), *args[1:], *state, 0.0, 0, 0.1, 1.0, codes)


#: networks of tests/test_road_model.py and routes along them: lane drops, ramps, a merge,
#: a bend, node kinks, a bus lane
_ROAD_CASES = {
    "accel": ["A", "B", "C"],
    "merge": ["A", "B", "C"],
    "drop": ["A", "B"],
    "onramp": ["O", "H2", "H3"],
    "bus_lane": ["E1", "E2"],
    "straight": ["E1", "E2"],
}


def _test_road(name: str):
    """The RouteRoad of ``name`` (:data:`_ROAD_CASES`, :data:`_BENT_ROADS`); on "straight"
    the centres stay and only the speed limit (from a third of the way), a permission (from
    two thirds) and a width (the last sixth) change."""
    from oapp_sumo.sim.road_model import RouteRoad

    route = {**_ROAD_CASES, **_BENT_ROADS}[name]
    net = ROOT / "tests/data/road_nets" / f"{name}.net.xml"
    road = RouteRoad.from_net(net, route, cache_dir=None)
    if name == "straight":
        n, k = len(road.grid_s_m), road.max_slots
        road = copy.copy(road)
        road._floats = road._floats.copy()
        road._floats[n // 3 :, 2 * k + 2] += 5.0
        road._floats[5 * n // 6 :, k] -= 0.25
        road._ints = road._ints.copy()
        road._ints[2 * n // 3 :, k + 1] = 0
    return road


#: and roads whose reference line bends (the sections' curvature changes every step)
_BENT_ROADS = {"bend": ["R"], "node_kinks": ["K0", "K1", "K2", "K3", "K4"]}


@needs_kernels
@pytest.mark.parametrize("name", sorted(_ROAD_CASES))
def test_road_rows_are_the_reference_bit_for_bit(name: str, monkeypatch, tmp_path) -> None:
    """Every column of the cross-section, the rows that change (route_view's sections) and
    the float columns alone, at random s, grid points, half-way points, both zeros and
    beyond either end; a non-finite s leaves the query to the reference (its error)."""
    from oapp_sumo.core import route_road

    road = _test_road(name)
    grid = road.grid_s_m
    k = road.max_slots
    rng = np.random.default_rng(len(name))
    queries = [
        grid,
        0.5 * (grid[1:] + grid[:-1]),
        np.array([-0.0, 0.0, -5.0, road.length_m, road.length_m + 3.0, 1e-300]),
        rng.uniform(-10.0, road.length_m + 10.0, 500),
        rng.uniform(0.0, road.length_m, 1),
        np.zeros(0),
    ]
    queries += [queries[3][::3], queries[3][::-1]]  # strided and reversed views
    start = rng.uniform(0.0, road.length_m, 40)  # route_view's rows, 2 m apart
    queries += [s0 + np.arange(0.0, 120.0, route_road.CORRIDOR_STEP_M) for s0 in start]
    fields = [f.name for f in dataclasses.fields(route_road.CrossSection)]
    for s in queries:
        spy = _Spy(kernels.compiled)
        monkeypatch.setattr(kernels, "compiled", spy)
        got, got_same = road._cross_section(s)
        got_cols = road._float_columns(s, [2 * k + 1, 0, 2 * k + 2])
        assert spy.calls["road_rows"] == 2
        monkeypatch.setattr(kernels, "compiled", None)
        want, want_same = road._cross_section(s)
        want_cols = road._float_columns(s, [2 * k + 1, 0, 2 * k + 2])
        monkeypatch.undo()
        for f in fields:
            a, b = getattr(got, f), getattr(want, f)
            assert a.dtype == b.dtype and a.shape == b.shape, f
            if a.dtype.kind == "f":
                np.testing.assert_array_equal(_bits(a), _bits(b), err_msg=f)
            else:
                np.testing.assert_array_equal(a, b, err_msg=f)
        np.testing.assert_array_equal(got_same, want_same)
        np.testing.assert_array_equal(_bits(got_cols), _bits(want_cols))
    changes = [np.count_nonzero(~road._cross_section(s)[1]) for s in queries[-40:]]
    assert max(changes) > 1  # some corridors cross a change of the lanes

    def outcome(s: np.ndarray):
        try:
            with np.errstate(invalid="ignore"):
                cs, same = road._cross_section(s)
        except IndexError as e:
            return type(e)
        return [same.tolist()] + [getattr(cs, f).tobytes() for f in fields]

    for bad in (np.nan, np.inf, -np.inf):  # the reference's answer, an error or not
        s = np.array([10.0, bad])
        spy = _Spy(kernels.compiled)
        monkeypatch.setattr(kernels, "compiled", spy)
        got = outcome(s)
        assert spy.calls["road_rows"] == 1
        monkeypatch.setattr(kernels, "compiled", None)
        assert got == outcome(s)
        monkeypatch.undo()


@needs_kernels
def test_road_rows_rejects_inconsistent_arrays() -> None:
    s = np.zeros(2)
    floats, ints, blend, end_s = (
        np.zeros((4, 11)),
        np.zeros((4, 9), np.int64),
        np.zeros(4, bool),
        np.zeros((4, 3)),
    )
    outs = [
        np.empty(2),
        np.empty((2, 11)),
        np.empty((2, 9), np.int64),
        np.empty((2, 3)),
        np.empty(2, bool),
    ]
    assert kernels.compiled.road_rows(*outs, s, floats, ints, blend, end_s, 3.0, 1.0) is True
    with pytest.raises(ValueError, match="inconsistent"):
        kernels.compiled.road_rows(*outs, s, np.zeros((4, 8)), ints, blend, end_s, 3.0, 1.0)
    with pytest.raises(TypeError):  # int32 lane tables
        kernels.compiled.road_rows(*outs, s, floats, ints.astype(np.int32), blend, end_s, 3.0, 1.0)
    no_slots = [
        np.empty(2),
        np.empty((2, 2)),
        np.empty((2, 0), np.int64),
        np.empty((2, 0)),
        np.empty(2, bool),
    ]
    with pytest.raises(ValueError, match="inconsistent"):  # no lane slots
        kernels.compiled.road_rows(
            *no_slots,
            s,
            np.zeros((4, 2)),
            np.zeros((4, 0), np.int64),
            blend,
            np.zeros((4, 0)),
            3.0,
            1.0,
        )
    for s_max, ds in ((3.0, 0.0), (3.0, -1e-300), (math.nan, 1.0), (3.0, math.inf)):
        with pytest.raises(ValueError, match="ds must be"):
            kernels.compiled.road_rows(*outs, s, floats, ints, blend, end_s, s_max, ds)


@pytest.mark.parametrize("name", sorted({**_ROAD_CASES, **_BENT_ROADS}))
def test_route_view_from_the_memo_is_a_fresh_one(name: str, monkeypatch) -> None:
    """route_view along a route, step after step (lane ends, pulls, bends): the sections
    its memo hands back are those computed afresh, every float to the bit (repr)."""
    from oapp_sumo.core import route_road

    road = _test_road(name)
    rng = np.random.default_rng(3)
    route_road._LANES_MEMO.clear()
    route_road._GEOMETRY_MEMO.clear()
    s, views = 0.0, []
    while s < road.length_m:
        d = float(rng.choice([-1.6, 0.0, 1.6, 3.5, 5.0])) + float(rng.normal(0.0, 0.3))
        views.append((s, d, float(rng.uniform(0.0, 35.0))))
        s += float(rng.uniform(0.5, 2.5))
    got = [repr(route_road.route_view(road, *v, 80.0)) for v in views]
    assert route_road._GEOMETRY_MEMO  # the memo was used
    for v, g in zip(views, got, strict=True):
        route_road._LANES_MEMO.clear()
        route_road._GEOMETRY_MEMO.clear()
        with monkeypatch.context() as m:
            m.setattr(kernels, "compiled", None)
            assert repr(route_road.route_view(road, *v, 80.0)) == g


@needs_kernels
@pytest.mark.parametrize("name", sorted({**_ROAD_CASES, **_BENT_ROADS}))
def test_speed_ahead_is_the_reference_bit_for_bit(name: str, monkeypatch) -> None:
    """The speed from which the road ahead can be met, before the start, along the route,
    at the reference line's vertices (np.interp's exact hits), beyond the end."""
    from oapp_sumo.core import route_road

    road = _test_road(name)
    xp, _ = road.reference.curvature_vertices
    rng = np.random.default_rng(len(name) + 1)
    starts = [-30.0, -0.0, 0.0, road.length_m, road.length_m + 50.0, *xp[:: max(len(xp) // 20, 1)]]
    starts += rng.uniform(0.0, road.length_m, 60).tolist()

    def outcome(*args):
        try:
            with np.errstate(invalid="ignore"):
                return _bits(np.array([route_road.speed_ahead_mps(road, *args)])).tolist()
        except (IndexError, ValueError) as e:
            return type(e)

    for s0 in [*starts, math.nan]:
        args = (
            float(s0),
            float(rng.choice([1.0, 0.9, 1.2])),
            float(rng.choice([2.0, 3.0, 0.5])),
            float(rng.choice([2.0, 4.0])),
            float(rng.choice([0.0, 3.0, 150.0, 400.0])),
            float(rng.choice([5.0, 5.0, 2.5, float(xp[1] - xp[0]) if len(xp) > 1 else 5.0])),
        )
        spy = _Spy(kernels.compiled)
        monkeypatch.setattr(kernels, "compiled", spy)
        got = outcome(*args)
        assert spy.calls["speed_ahead"] == (0 if math.isnan(s0) else 1)
        monkeypatch.setattr(kernels, "compiled", None)
        assert got == outcome(*args), args
        monkeypatch.undo()


@needs_kernels
def test_speed_ahead_kernel_on_nan_and_short_tables() -> None:
    """The NaN rules of np.interp, np.maximum, np.minimum and np.min, and a one-point table."""
    f = kernels.compiled.speed_ahead
    xp, fp = np.array([0.0, 10.0, 20.0]), np.array([0.0, 0.01, np.nan])

    def numpy_form(s, limit, xp, fp, length, a_lat, b, s0):
        kappa = np.abs(np.interp(np.clip(s, 0.0, length), xp, fp))
        curve = np.sqrt(a_lat / np.maximum(kappa, 1e-9))
        allowed = np.minimum(limit, curve)
        return float(np.min(np.sqrt(allowed**2 + 2.0 * b * (s - s0))))

    cases = [
        (np.array([0.0, 5.0, 15.0]), np.array([30.0, 30.0, 30.0]), xp, fp),
        (
            np.array([0.0, 5.0, 10.0]),
            np.array([30.0, np.nan, 30.0]),
            xp,
            np.array([0.0, 0.01, 0.02]),
        ),
        (np.array([5.0, np.nan]), np.array([30.0, 30.0]), xp[:2].copy(), fp[:2].copy()),
        (np.array([3.0, 25.0]), np.array([30.0, 20.0]), xp[:1].copy(), np.array([0.02])),
        # exact hits of the vertices; an infinite next value; two infinite neighbours
        (
            np.array([3.0, 7.0, 5.0]),
            np.full(3, 30.0),
            np.array([0.0, 3.0, 7.0]),
            np.array([0.094, 0.028, 0.3]),
        ),
        (np.array([10.0, 12.0]), np.full(2, 30.0), xp, np.array([0.01, 0.02, np.inf])),
        (np.array([5.0, 25.0]), np.full(2, 30.0), xp, np.array([np.inf, np.inf, 0.0])),
        (
            np.array([3.0, 25.0]),
            np.array([30.0, 20.0]),
            np.array([5.0, 5.0, 9.0]),
            np.array([0.1, 0.2, 0.3]),
        ),
    ]
    for s_all, limit_all, x_tab, f_tab in cases:
        for s, limit in [(s_all, limit_all)] + [
            (s_all[i : i + 1], limit_all[i : i + 1]) for i in range(len(s_all))
        ]:  # the whole min and each point
            with np.errstate(invalid="ignore"):
                want = numpy_form(s, limit, x_tab, f_tab, 30.0, 2.0, 0.5, 1.0)
            got = f(s, limit, x_tab, f_tab, 30.0, 2.0, 0.5, 1.0)
            assert _bits(np.array([got])).tolist() == _bits(np.array([want])).tolist(), (s, limit)
    with pytest.raises(ValueError, match="inconsistent"):
        f(np.zeros(3), np.zeros(2), xp, fp, 30.0, 2.0, 3.0, 1.0)


@needs_kernels
def test_numpy_interp_is_numpys_interp() -> None:
    """speed_ahead's interpolation: random tables, their vertices exactly, between and beyond,
    repeated abscissae, infinite and NaN values, one-point tables."""
    f = kernels.compiled.numpy_interp
    rng = np.random.default_rng(2)
    for trial in range(300):
        m = int(rng.choice([1, 2, 3, 5, 40]))
        xp = np.sort(np.round(rng.uniform(-5.0, 50.0, m), int(rng.choice([0, 3, 12]))))
        fp = np.round(rng.normal(0.0, 0.01, m), 3)
        if trial % 10 == 0 and m > 2:
            fp[rng.integers(m)] = rng.choice([np.inf, -np.inf, np.nan])
        xs = np.concatenate([xp, rng.uniform(-10.0, 60.0, 20), 0.5 * (xp[1:] + xp[:-1])])
        for x in [*xs.tolist(), math.nan, -math.inf, math.inf]:
            with np.errstate(invalid="ignore"):
                want = float(np.interp(x, xp, fp))
            assert _bits(np.array([f(x, xp, fp)])).tolist() == _bits(np.array([want])).tolist(), (
                x,
                xp,
                fp,
            )


def _tuple_bits(t) -> list:
    return [v if isinstance(v, int) else _bits(np.array([v])).tolist()[0] for v in t]


@needs_kernels
def test_path_projection_is_the_reference_bit_for_bit() -> None:
    """Random local paths (straight, turning, two points), the CoG before, beside, on and
    after them (on a vertex exactly), previews from 0 to past the end; coinciding points
    and non-finite values give None on both sides."""
    from oapp_sumo.core import control

    rng = np.random.default_rng(12)
    f = kernels.compiled.path_projection
    for trial in range(3000):
        m = int(rng.choice([2, 3, 21, 21]))
        heading = rng.normal(0.0, 0.5) + np.cumsum(rng.normal(0.0, rng.choice([0.0, 0.05, 0.3]), m))
        step = rng.uniform(0.05, 2.0)
        x = rng.normal(0.0, 100.0) + np.concatenate([[0.0], np.cumsum(step * np.cos(heading[:-1]))])
        y = rng.normal(0.0, 100.0) + np.concatenate([[0.0], np.cumsum(step * np.sin(heading[:-1]))])
        pts = np.column_stack([x, y])
        yaws = heading.copy()
        kind = trial % 10
        if kind == 0:  # on a vertex
            px, py = float(x[rng.integers(m)]), float(y[rng.integers(m)])
        elif kind == 1:  # coinciding points
            pts[1] = pts[0]
        elif kind == 2:
            (pts if rng.random() < 0.5 else yaws).flat[rng.integers(m)] = rng.choice(
                [np.nan, np.inf]
            )
        px = float(x[0] + rng.normal(0.0, 3.0) + rng.uniform(-5.0, 1.2) * step * m)
        py = float(y[0] + rng.normal(0.0, 3.0))
        if kind == 0:
            k = int(rng.integers(m))
            px, py = float(pts[k, 0]), float(pts[k, 1])
        preview = float(rng.choice([0.0, 5.0, rng.uniform(0.0, 60.0)]))
        if kind == 3:  # unit steps along an axis either way, on a vertex: exact sums, -0.0
            sign = float(rng.choice([1.0, -1.0]))
            pts = np.column_stack([sign * np.arange(m, dtype=float), np.zeros(m)])
            if rng.random() < 0.5:
                pts = pts[:, ::-1].copy()
            elif rng.random() < 0.5:  # diagonal: both products of a vertex's offset are 0
                pts[:, 1] = pts[:, 0]
            yaws = np.full(m, 0.0 if sign > 0 else math.pi)
            k = int(rng.integers(m))
            px, py = float(pts[k, 0]), float(pts[k, 1])
            preview = float(rng.integers(0, m + 2))
        with np.errstate(invalid="ignore", over="ignore"):
            want = control._project_reference(pts, yaws, px, py, preview)
        got = f(pts, yaws, px, py, preview)
        if want is None:
            assert got is None
        else:
            assert _tuple_bits(got) == _tuple_bits(want), trial
    with pytest.raises(ValueError, match="inconsistent"):
        f(np.zeros((3, 2)), np.zeros(2), 0.0, 0.0, 1.0)


@needs_kernels
def test_tracking_controller_with_the_kernel_is_the_reference(monkeypatch) -> None:
    """Two controllers (one on the kernel) steering along the same random paths: the same
    commands and diagnostics, to the bit, step after step (the integral and steer states)."""
    from oapp_sumo.core import control, dynamics

    rng = np.random.default_rng(13)
    params, vehicle = control.ControllerParams(), dynamics.BicycleParams()
    ctrls = {c: control.TrackingController(params, vehicle) for c in (True, False)}
    state = dynamics.BicycleState(0.0, 0.0, 0.0, 20.0, 0.0, 0.0)
    for _ in range(500):
        heading = state.yaw_rad + np.cumsum(rng.normal(0.0, 0.05, 21))
        x = (
            state.x_m
            + rng.normal(0.0, 0.5)
            + np.concatenate([[0.0], np.cumsum(1.5 * np.cos(heading[:-1]))])
        )
        y = (
            state.y_m
            + rng.normal(0.0, 0.5)
            + np.concatenate([[0.0], np.cumsum(1.5 * np.sin(heading[:-1]))])
        )
        path, yaws, v_ref = np.column_stack([x, y]), heading, float(rng.uniform(0.0, 35.0))
        out = {}
        for compiled, ctrl in ctrls.items():
            with monkeypatch.context() as m:
                spy = _Spy(kernels.compiled)
                m.setattr(kernels, "compiled", spy if compiled else None)
                u = ctrl.command(state, path, yaws, v_ref, 0.05)
                assert spy.calls["path_projection"] == (1 if compiled else 0)
            out[compiled] = (dataclasses.astuple(u), dataclasses.astuple(ctrl.diagnostics))
        assert repr(out[True]) == repr(out[False])
        state = dynamics.step(state, u, 0.05, vehicle)


@needs_kernels
@pytest.mark.parametrize("name", ["winding", "kinked-bend", "straight", "s-uneven"])
def test_to_world_is_the_reference_bit_for_bit(name: str, monkeypatch) -> None:
    """Road-frame points along, before and beyond the line, on its vertices exactly, at
    -0.0 and NaN, as flat arrays and broadcast grids (the recording's markings): x, y and
    the heading are the reference's floats."""
    line = _lines()[name]
    rng = np.random.default_rng(len(name) + 7)
    s_vtx, _ = line.curvature_vertices
    s = np.concatenate(
        [
            rng.uniform(-80.0, line.length_m + 80.0, 2000),
            s_vtx[:: max(len(s_vtx) // 50, 1)],
            [-0.0, 0.0, line.length_m, -1e-300, math.nan],
        ]
    )
    d = np.concatenate([rng.normal(0.0, 8.0, len(s) - 3), [-0.0, 0.0, math.nan]])
    cases = [
        (s, d),
        (s[None, :40], d[:5, None]),
        (s[:30], 1.75),
        (s[:1].reshape(()), d[:7]),
        (s[:1].reshape(()), np.array(1.75)),  # 0-d: numpy scalars out
        (s[::-3], d[::-3]),  # strided views
    ]
    for s_in, d_in in cases:
        spy = _Spy(kernels.compiled)
        monkeypatch.setattr(kernels, "compiled", spy)
        with np.errstate(invalid="ignore"):
            got = line.to_world(s_in, d_in)
        assert spy.calls["to_world"] == 1
        monkeypatch.setattr(kernels, "compiled", None)
        with np.errstate(invalid="ignore"):
            want = line.to_world(s_in, d_in)
        monkeypatch.undo()
        for g, w in zip(got, want, strict=True):
            assert g.shape == w.shape and type(g) is type(w)
            np.testing.assert_array_equal(_bits(g), _bits(w))


@needs_kernels
def test_perception_takes_strided_masks(monkeypatch) -> None:
    """rss_safe and closing as strided views, closing absent: the kernel's answer is the
    reference's (the masks are made contiguous for it)."""
    from oapp_sumo.core import perception as per

    boxes = np.array(
        [[20.0, 0.0, 4.5, 1.8, 0.0], [40.0, 0.2, 4.5, 1.8, 0.0], [30.0, 3.5, 4.5, 1.8, 0.0]]
    )
    safe = np.array([True, False, True, True, False, False])[::2]
    closing = np.array([False, True, True, False, False, True])[::2]
    for kw in ({}, {"closing": closing}):
        frames = {}
        for compiled in (True, False):
            tracker = per.Perception()
            with monkeypatch.context() as m:
                m.setattr(kernels, "compiled", kernels.compiled if compiled else None)
                for t in (0.0, 0.1, 0.2):
                    frames[compiled] = tracker.update(
                        t, (0.0, 0.0), 0.0, ["a", "b", "c"], boxes, safe, **kw
                    )
        np.testing.assert_array_equal(frames[True].labels, frames[False].labels)
        np.testing.assert_array_equal(
            _bits(frames[True].visible_fraction), _bits(frames[False].visible_fraction)
        )


def test_a_road_geometry_hands_out_read_only_boundaries() -> None:
    """One RoadGeometry serves many steps (route_view's memo): nobody may write into it."""
    g = RoadGeometry(boundaries_y_m=(-1.75, 1.75, 5.25, 8.75), y_lower_m=-1.75, y_upper_m=8.75)
    inner = g.marking_y_m(include_edges=False)
    with pytest.raises(ValueError, match="read-only"):
        inner[0] = 0.0
