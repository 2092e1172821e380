"""The paper's figures and the encounter GIF from real headless runs, and the blind area.

The module fixture runs the paper scenario once per planner (each in a process of its own,
three at a time) with the :class:`~oapp_sumo.sim.recording.EncounterRecorder`, then draws every
figure; the tests look at the files. The blind-area tests are pure geometry.
"""

from __future__ import annotations

import dataclasses
import json
import math
import shutil
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from oapp_sumo.config.run_folder import ENCOUNTER_FILE, load_encounter, read_run_folder
from oapp_sumo.config.scenario import load_scenario
from oapp_sumo.core.blind_area import points_in_polygon, shadow_polygon, shadow_polygons
from oapp_sumo.core.occlusion import contains_point, occluded
from oapp_sumo.core.perception import Label
from oapp_sumo.sim.recording import EncounterRecorder
from oapp_sumo.sim.runner import RunJob, run_isolated
from oapp_sumo.viz.figures import FIGURES, make_all
from oapp_sumo.viz.style import LINE_STYLE, PLANNERS

END_S = 20.0  # [s] long enough for the emergence (t ~ 9-14 s) and the GIF's window after it
MIN_SIZE_PX = (600, 400)
MIN_STD = 8.0  # grey-level standard deviation [0-255] below which an image counts as blank


@pytest.fixture(scope="module")
def paper_runs(tmp_path_factory, paper_scenario) -> dict[str, tuple[Path, dict, list]]:
    """The three planners on the paper scenario: planner -> (folder, summary, results)."""
    base = tmp_path_factory.mktemp("paper-runs")
    sc = load_scenario(paper_scenario)

    def one(planner: str) -> tuple[str, tuple[Path, dict, list]]:
        out = base / planner
        job = RunJob(sc, planner, out, end_s=END_S, callbacks=(EncounterRecorder,))
        summary, results = run_isolated(job)
        return planner, (out, summary, results)

    with ThreadPoolExecutor(max_workers=len(PLANNERS)) as pool:
        return dict(pool.map(one, PLANNERS))


@pytest.fixture(scope="module")
def figures(paper_runs, tmp_path_factory) -> dict[str, Path]:
    out = tmp_path_factory.mktemp("figures")
    return make_all(
        out, {p: read_run_folder(folder, p) for p, (folder, _, _) in paper_runs.items()}
    )


def _check_png(path: Path) -> None:
    assert path.is_file(), path
    with Image.open(path) as im:
        assert im.format == "PNG", path
        im.verify()
    with Image.open(path) as im:
        w, h = im.size
        assert w >= MIN_SIZE_PX[0] and h >= MIN_SIZE_PX[1], (path.name, im.size)
        grey = np.asarray(im.convert("L"), float)
    assert grey.std() > MIN_STD, (path.name, grey.std())


# ---------------------------------------------------------------------------- recording
@pytest.mark.sumo
def test_recorder_writes_the_encounter(paper_runs) -> None:
    folder, summary, results = paper_runs["pf-oapp"]
    assert results == [str(folder / ENCOUNTER_FILE)]
    enc = load_encounter(folder / ENCOUNTER_FILE)
    assert len(enc) == summary["steps"]
    assert enc.path_xy.shape[0] == len(enc) and enc.path_xy.shape[2] == 2
    assert enc.veh_start[-1] == enc.veh_box.shape[0] == enc.veh_label.shape[0]
    assert set(enc.ids) == {"occluder", "hidden"}
    # The hidden car is occluded for a while, then emerges at the summary's time.
    t_e = summary["emergence_times_s"][0]
    labels = [enc.vehicles(k)[2][enc.vehicles(k)[0].index("hidden")] for k in range(len(enc))]
    labels = np.array(labels)
    assert (labels == Label.OCCLUDED).any()
    k_e = enc.step_at(t_e)
    assert labels[k_e] == Label.EMERGED and labels[k_e - 1] == Label.OCCLUDED
    # Lane markings of the three-lane road: two edges and two dividers.
    assert enc.marking_xy.shape[0] == 4
    np.testing.assert_allclose(enc.marking_d_m, [-1.75, 1.75, 5.25, 8.75])
    assert enc.sensor_range_m == pytest.approx(200.0)


# ------------------------------------------------------------------------------ figures
@pytest.mark.sumo
def test_make_all_writes_every_figure(figures) -> None:
    assert set(figures) == set(FIGURES)
    folder = next(iter(figures.values())).parent  # written whole, renamed into place
    assert not [p.name for p in folder.iterdir() if p.name.startswith(".")]
    for key, path in figures.items():
        assert path.name == FIGURES[key]
        if path.suffix == ".png":
            _check_png(path)


@pytest.mark.sumo
def test_make_all_draws_some_keys_with_the_same_pixels(figures, paper_runs, tmp_path) -> None:
    """``reproduce`` draws the figures in two groups, each in a process of its own."""
    runs = {p: read_run_folder(folder, p) for p, (folder, _, _) in paper_runs.items()}
    some = make_all(tmp_path, runs, keys=("fig8", "gif"))
    assert list(some) == ["fig8", "gif"]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(FIGURES[k] for k in some)
    for key, path in some.items():
        assert path.read_bytes() == figures[key].read_bytes(), key
    with pytest.raises(ValueError, match=r"unknown figure keys \['fig1'\]"):
        make_all(tmp_path, runs, keys=("fig1",))


def _colour_pixels(path: Path, hex_colour: str, tol: float = 30.0) -> int:
    """How many pixels of the PNG lie within ``tol`` (RGB distance, 0-255) of a colour."""
    rgb = np.array([int(hex_colour[i : i + 2], 16) for i in (1, 3, 5)], float)
    with Image.open(path) as im:
        px = np.asarray(im.convert("RGB"), float)
    return int(np.count_nonzero(np.linalg.norm(px - rgb, axis=2) < tol))


#: figure -> colours whose data lines it must show. Measured: with the planners' lines drawn
#: empty (legend entries and emergence markers only) each colour has 48-155 pixels; with the
#: data, 843-5752 (the dotted PF-SP line fewest, in Fig. 5); the alphas of Fig. 8 about 1300.
DATA_COLOURS = {
    "fig5": {p: LINE_STYLE[p]["color"] for p in PLANNERS},
    "fig6": {p: LINE_STYLE[p]["color"] for p in PLANNERS},
    "fig7": {p: LINE_STYLE[p]["color"] for p in PLANNERS},
    "fig8": {"alpha1": "#1f77b4", "alpha2": "#ff7f0e"},
}
MIN_DATA_PIXELS = 400


@pytest.mark.sumo
@pytest.mark.parametrize("key", sorted(DATA_COLOURS))
def test_figures_show_the_lines_of_every_planner(figures, key: str) -> None:
    counts = {name: _colour_pixels(figures[key], c) for name, c in DATA_COLOURS[key].items()}
    assert all(n >= MIN_DATA_PIXELS for n in counts.values()), (key, counts)


@pytest.mark.sumo
def test_the_gif_has_many_frames(figures) -> None:
    with Image.open(figures["gif"]) as im:
        assert im.format == "GIF"
        assert im.n_frames >= 40
        w, h = im.size
        assert w >= MIN_SIZE_PX[0] and h >= 300
        im.seek(im.n_frames // 2)
        grey = np.asarray(im.convert("L"), float)
    assert grey.std() > MIN_STD


@pytest.mark.sumo
def test_figures_without_a_planner_and_without_emergence(paper_runs, tmp_path) -> None:
    # PF-OAPP only, and a copy of it whose summary has no emergence.
    src = paper_runs["pf-oapp"][0]
    dst = tmp_path / "pf-oapp-no-emergence"
    shutil.copytree(src, dst)
    summary = json.loads((dst / "summary.json").read_text())
    summary["emergence_times_s"] = []
    summary["emergence_vehicles"] = []
    (dst / "summary.json").write_text(json.dumps(summary))
    for name, folder in (("one", src), ("none", dst)):
        out = make_all(tmp_path / name, {"pf-oapp": read_run_folder(folder, "pf-oapp")})
        assert set(out) == set(FIGURES)
        for path in out.values():
            if path.suffix == ".png":
                _check_png(path)


# --------------------------------------------------------------------------- blind area
SENSOR = np.array([1.0, -2.0])
BOX = np.array([25.0, 3.0, 4.5, 1.8, 0.0])


def _tiny(x: float, y: float) -> np.ndarray:
    return np.array([x, y, 0.05, 0.05, 0.0])


@pytest.mark.parametrize("heading_rad", [0.0, 0.4, math.pi / 2, 2.5, -2.0])
def test_points_in_the_shadow_are_occluded(heading_rad: float) -> None:
    box = BOX.copy()
    box[4] = heading_rad
    poly = shadow_polygon(SENSOR, box, 100.0)
    assert poly is not None
    # Sample points on rays through the box, well inside its angular interval.
    rng = np.random.default_rng(1)
    direction = box[:2] - SENSOR
    phi = math.atan2(direction[1], direction[0])
    dist = float(np.hypot(*direction))
    half = math.atan2(0.5 * min(box[2], box[3]), dist)
    for _ in range(40):
        a = phi + rng.uniform(-0.6, 0.6) * half
        r = rng.uniform(dist + 4.0, 95.0)
        p = SENSOR + r * np.array([math.cos(a), math.sin(a)])
        assert points_in_polygon(p, poly)[0], p
        assert occluded(SENSOR, np.stack([box, _tiny(*p)]))[1], p


@pytest.mark.parametrize("heading_rad", [0.0, 0.4, math.pi / 2, 2.5, -2.0])
def test_shadow_agrees_with_the_occlusion_test(heading_rad: float) -> None:
    box = BOX.copy()
    box[4] = heading_rad
    poly = shadow_polygon(SENSOR, box, 100.0)
    pts = np.random.default_rng(2).uniform([-10.0, -40.0], [100.0, 60.0], (1500, 2))
    inside = points_in_polygon(pts, poly)
    agree = []
    for p, ins in zip(pts, inside, strict=True):
        if np.hypot(*(p - SENSOR)) > 99.0 or contains_point(p, box[None, :], tol_m=0.1)[0]:
            continue
        agree.append(bool(occluded(SENSOR, np.stack([box, _tiny(*p)]))[1]) == bool(ins))
    # Only points within a few centimetres of a shadow's edge may disagree.
    assert np.mean(agree) > 0.995
    assert np.count_nonzero(inside) > 50


def test_points_beside_or_before_the_box_are_not_in_its_shadow() -> None:
    poly = shadow_polygon(SENSOR, BOX, 100.0)
    for p in ([15.0, 1.2], [60.0, -2.0], [60.0, 20.0], [24.0, 3.0], [150.0, 10.0]):
        assert not points_in_polygon(np.array(p), poly)[0], p


def test_shadow_polygon_is_counter_clockwise_and_reaches_the_range() -> None:
    poly = shadow_polygon(SENSOR, BOX, 80.0)
    x, y = poly[:, 0], poly[:, 1]
    area = 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    assert area > 0.0
    r = np.hypot(x - SENSOR[0], y - SENSOR[1])
    assert r.max() == pytest.approx(80.0)


def test_no_shadow_from_the_sensor_s_own_box_or_beyond_the_range() -> None:
    own = np.array([SENSOR[0] - 1.0, SENSOR[1], 4.5, 1.8, 0.0])
    far = np.array([300.0, 0.0, 4.5, 1.8, 0.0])
    assert shadow_polygon(SENSOR, own, 100.0) is None
    assert shadow_polygon(SENSOR, far, 100.0) is None
    assert len(shadow_polygons(SENSOR, np.stack([own, BOX, far]), 100.0)) == 1
    assert shadow_polygons(SENSOR, np.zeros((0, 5)), 100.0) == []
    with pytest.raises(ValueError):
        shadow_polygon(SENSOR, BOX, 0.0)


def test_points_in_polygon_on_a_square() -> None:
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    pts = np.array([[0.5, 0.5], [1.5, 0.5], [-0.1, 0.9], [0.9, 0.1]])
    assert points_in_polygon(pts, square).tolist() == [True, False, False, True]


def test_a_run_that_went_on_off_the_road_says_so_in_its_label() -> None:
    from oapp_sumo.config.run_folder import RunFolder
    from oapp_sumo.viz.style import run_style

    t = {"time_s": np.arange(0.0, 25.0, 0.05)}
    base = {"end_reason": "end_time", "left_road_at_s": None}
    on = RunFolder("pf-cs", Path("pf-cs"), base, t)
    off = RunFolder("pf-cs", Path("pf-cs"), {**base, "left_road_at_s": 15.2}, t)
    ended = RunFolder("pf-cs", Path("pf-cs"), {"end_reason": "left_road"}, t)
    assert "road" not in run_style(on)["label"]
    assert run_style(off)["label"].endswith("(off the road from 15.2 s)")
    assert run_style(ended)["label"].endswith("(left road at 25.0 s)")


def test_fig5_keeps_the_lanes_in_view_when_a_run_drives_far_off_the_road(
    paper_runs, tmp_path, monkeypatch
) -> None:
    """The paper protocol lets PF-CS drive on tens of metres off the road: Fig. 5's view ends
    FIG5_OFF_ROAD_VIEW_M beyond the edges, and the run's farthest point is written there."""
    from oapp_sumo.viz import figures as figs

    runs = {p: read_run_folder(folder, p) for p, (folder, _, _) in paper_runs.items()}
    road = figs._road(runs)
    cs = runs["pf-cs"]  # the drivable set stays on the road: give it the paper set's excursion
    d_cs = np.array(cs.trace["d_m"], float)
    half = len(d_cs) // 2
    d_cs[half:] -= np.linspace(0.0, 40.0, len(d_cs) - half)  # 40 m off the right edge
    runs["pf-cs"] = dataclasses.replace(cs, trace={**cs.trace, "d_m": d_cs})
    drawn = {}
    monkeypatch.setattr(figs, "save_figure", lambda fig, path: drawn.setdefault("fig", fig))
    figs.fig5_trajectories(runs, tmp_path / "fig5.png")
    ax = drawn["fig"].axes[0]
    lo, hi = ax.get_ylim()
    assert lo == pytest.approx(road.y_lower_m - figs.FIG5_OFF_ROAD_VIEW_M)
    assert road.y_upper_m < hi <= road.y_upper_m + figs.FIG5_OFF_ROAD_VIEW_M
    notes = [t.get_text() for t in ax.texts if "beyond the view" in t.get_text()]
    assert notes == [f"PF-CS beyond the view: to d = {d_cs[np.argmax(np.abs(d_cs))]:.1f} m"]
