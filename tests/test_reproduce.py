"""`oapp-sumo reproduce` end to end on real headless libsumo: files, figures, report, claims.

The claims of the paper are asserted here on the run itself, read from its own
``summary.json`` and ``trace.csv`` (independently of the report's own claim code).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from oapp_sumo.cli.main import main
from oapp_sumo.config.run_folder import RunFolder
from oapp_sumo.config.scenario import load_scenario
from oapp_sumo.studies.paper.calibrate import FREE, paper_values
from oapp_sumo.studies.paper.reproduce import (
    CLAIMS,
    N_SENSITIVITY,
    PAPER_EMERGENCE_S,
    PAPER_SCENARIO,
    PAPER_TIMING_RANGE_M,
    SENSITIVITY_FACTORS,
    _read_set,
    check_claims,
    paper_timing_range_m,
    render_report,
    verdict_word,
    wilson_interval,
)
from oapp_sumo.studies.paper.variants import (
    RANGES,
    heldout_variants,
    sweep_variants,
    training_variants,
)

pytestmark = [pytest.mark.sumo, pytest.mark.slow]

PLANNERS = ("pf-cs", "pf-sp", "pf-oapp")
PNGS = (
    "fig2_potential_field.png",
    "fig3_scenario.png",
    "fig4_forces_at_emergence.png",
    "fig5_trajectories.png",
    "fig6_vehicle_states.png",
    "fig7_virtual_forces.png",
    "fig8_alpha.png",
    "fig9_occlusion_flag.png",
)


@pytest.fixture(scope="module")
def repro(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``oapp-sumo reproduce --sweep``: the nominal and paper-timing runs, the training and
    held-out variants and the sensitivity study (108 + 360 runs, about 17 CPU-minutes)."""
    out = tmp_path_factory.mktemp("reproduce")
    main(["reproduce", "--out", str(out), "--quiet", "--workers", "2", "--sweep"])
    return out


def _summary(out: Path, planner: str) -> dict:
    return json.loads((out / "runs" / planner / "summary.json").read_text())


def _trace(out: Path, planner: str) -> dict[str, np.ndarray]:
    with (out / "runs" / planner / "trace.csv").open() as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def test_every_file_is_written(repro: Path) -> None:
    for p in PLANNERS:
        for name in ("summary.json", "trace.csv", "config.yaml"):
            assert (repro / "runs" / p / name).is_file(), (p, name)
    for name in (*PNGS, "encounter.gif", "report.md"):
        assert (repro / name).is_file(), name


@pytest.mark.parametrize("name", PNGS)
def test_png_is_a_sensible_image(repro: Path, name: str) -> None:
    from PIL import Image

    with Image.open(repro / name) as im:
        assert im.format == "PNG"
        w, h = im.size
        assert w >= 600 and h >= 400
        pixels = np.asarray(im.convert("L"), dtype=float)
    assert pixels.std() > 5.0, "blank image"


def test_gif_has_many_frames(repro: Path) -> None:
    from PIL import Image

    with Image.open(repro / "encounter.gif") as im:
        assert im.format == "GIF"
        assert im.n_frames >= 40


def test_report_has_the_table_and_every_claim(repro: Path) -> None:
    text = (repro / "report.md").read_text()
    assert "| quantity | paper pf-cs | ours pf-cs |" in text
    for c in CLAIMS:
        assert c.text in text
    # numbers come from the runs' own files
    s = _summary(repro, "pf-oapp")
    assert f"{s['max_lateral_deviation_m']:.2f}" in text
    assert f"{s['min_speed_mps']:.2f}" in text
    for name in PNGS:
        assert f"]({name})" in text


def _report_verdicts(text: str) -> dict[str, str]:
    """claim text -> "PASS" / "FAIL" (a reported statement: "yes" / "no"), read from the
    report's claims table."""
    table = text.split("## Claims", 1)[1].split("\n## ", 1)[0]
    out = {}
    for c in CLAIMS:
        rows = [ln for ln in table.splitlines() if ln.startswith(f"| {c.text} | ")]
        assert len(rows) == 1, (c.text, rows)
        out[c.text] = rows[0].split(" | ")[1].strip()
    return out


def test_report_verdicts_agree_with_check_claims(repro: Path) -> None:
    verdicts = check_claims(_read_set(repro / "runs"))
    got = _report_verdicts((repro / "report.md").read_text())
    assert got == {c.text: verdict_word(c, verdicts[c.key][0]) for c in CLAIMS}
    # and a known one, checked here on the run's own summary: PF-OAPP stays in its lane
    in_lane = next(c for c in CLAIMS if c.key == "oapp_in_lane")
    assert _summary(repro, "pf-oapp")["max_lateral_deviation_m"] <= 0.5
    assert got[in_lane.text] == "PASS"


def _hand_made_run(name: str, **summary) -> RunFolder:
    """A run folder in memory whose summary holds every claim (overridden by ``summary``;
    a key ``trace:COLUMN`` sets that trace column to a constant instead)."""
    columns = {k.split(":", 1)[1]: summary.pop(k) for k in list(summary) if k.startswith("trace:")}
    t = np.arange(0.0, 20.0, 0.1)
    em = 10.0
    trace = {
        "time_s": t,
        "steer_deg": 0.5 * np.sin(t),
        "fx": np.where(t >= em, -2.0, 0.5),
        "fy": 0.1 * np.cos(t),
        "alpha1": np.where(t >= em, 1.3, 1.0),
        "alpha2": np.where(t >= em, 0.4, 1.0),
        "d_m": np.where(t >= 12.0, -3.0, 0.0),
    }
    base = {
        "max_lateral_deviation_m": 4.0 if name != "pf-oapp" else 0.2,
        "max_lateral_deviation_on_road_m": 4.0 if name != "pf-oapp" else 0.2,
        "left_road_at_s": 12.0 if name != "pf-oapp" else None,
        "min_speed_mps": {"pf-cs": 25.0, "pf-sp": 24.0, "pf-oapp": 20.0}[name],
        "max_abs_sideslip_deg": 0.1,
        "max_abs_yaw_deg": 0.3,
        "max_abs_steer_deg": 10.0 if name == "pf-cs" else 0.8,
        "steer_saturated_s": 1.0 if name == "pf-cs" else 0.0,
        "local_minimum": False,
        "collisions": 0,
        "min_ttc_s": 3.0,
        "rss_violation_s": 0.0,
        "end_reason": "end_time",
        "emergence_times_s": [em],
        "emergence_vehicles": ["hidden"],
    }
    base.update(summary)
    trace["speed_mps"] = np.full(t.shape, float(base["min_speed_mps"]))
    trace.update({k: np.full(t.shape, float(v)) for k, v in columns.items()})
    return RunFolder(name, Path(name), base, trace)


#: claim key -> (planner, summary change) that flips that claim, and only it: a claim of the
#: paper then fails, a reported statement changes its answer
BREAK_ONE = {
    "cs_swerves": ("pf-cs", {"max_lateral_deviation_m": 1.0}),
    "sp_swerves": ("pf-sp", {"max_lateral_deviation_m": 3.4}),
    "oapp_in_lane": ("pf-oapp", {"max_lateral_deviation_m": 0.6}),
    "oapp_smooth": ("pf-oapp", {"max_abs_yaw_deg": 0.7}),
    "cs_saturates": ("pf-cs", {"steer_saturated_s": 0.0}),
    # PF-SP slows to 19 m/s only after it left the road at 12 s (24 m/s on it)
    "oapp_slower": ("pf-sp", {"min_speed_mps": 19.0, "trace:speed_mps": 24.0}),
    "oapp_no_collision": ("pf-oapp", {"collisions": 1}),
    "alphas": ("pf-oapp", {"emergence_times_s": [], "emergence_vehicles": []}),
    "cs_leaves_road": ("pf-cs", {"left_road_at_s": None}),
    "sp_leaves_road": ("pf-sp", {"left_road_at_s": None}),
    "oapp_leaves_road": ("pf-oapp", {"left_road_at_s": 12.0}),
    "cs_swerves_on_road": ("pf-cs", {"max_lateral_deviation_on_road_m": 2.6}),
    "sp_swerves_on_road": ("pf-sp", {"max_lateral_deviation_on_road_m": 2.6}),
    "oapp_slower_on_road": ("pf-sp", {"trace:speed_mps": 19.0}),  # on the road, until 12 s
}
#: the statements that do not hold on the hand-made runs (PF-OAPP stays on the road)
FALSE_BY_DEFAULT = {"oapp_leaves_road"}


@pytest.mark.parametrize("broken", [None, *BREAK_ONE])
def test_report_verdicts_on_hand_made_runs(broken: str | None, tmp_path: Path) -> None:
    """Runs whose verdicts are known by construction: every claim PASS (every reported
    statement as set up), or exactly one flipped."""
    assert set(BREAK_ONE) == {c.key for c in CLAIMS}
    assert all(c.reported for c in CLAIMS if c.key in FALSE_BY_DEFAULT)
    runs = {p: _hand_made_run(p) for p in PLANNERS}
    if broken is not None:
        planner, change = BREAK_ONE[broken]
        runs[planner] = _hand_made_run(planner, **change)
    text = render_report(load_scenario(PAPER_SCENARIO), runs, {}, tmp_path, {}, None)
    holds = {c.key: (c.key not in FALSE_BY_DEFAULT) != (c.key == broken) for c in CLAIMS}
    expected = {c.text: verdict_word(c, holds[c.key]) for c in CLAIMS}
    assert _report_verdicts(text) == expected
    assert {c.text: verdict_word(c, check_claims(runs)[c.key][0]) for c in CLAIMS} == expected
    if broken is None:  # PF-CS left the road at 12 s, 3 m right of lane 0's centre
        why = check_claims(runs)["cs_leaves_road"][1]
        assert "on the right at 12.00 s" in why
        assert "off the road from 12.00 s" in check_claims(runs)["cs_swerves"][1]
        assert "`ego.off_road_end_m: null`" in text


def test_emergence_from_the_blind_area(repro: Path) -> None:
    for p in PLANNERS:
        s = _summary(repro, p)
        assert s["emergence_vehicles"][:1] == ["hidden"], p


# --- the paper's claims, on the real run -------------------------------------------------
# Known deviations of our reproduction (docs/reproduction.md): strict xfail, so that the
# test fails loudly the day the claim starts to hold and the marker must go. The held-out
# shares of every claim are in the report; the targets are asserted further down.
def test_pf_cs_swerves_by_a_lane(repro: Path) -> None:
    """On the whole run, off the road included, as in the paper (its 11.46 m lie beyond its
    road's far edge): the paper scenario sets ``ego.off_road_end_m: null``."""
    s = _summary(repro, "pf-cs")
    assert s["end_reason"] == "end_time"
    assert s["max_lateral_deviation_m"] >= 3.5


def test_pf_cs_leaves_the_road_and_the_report_says_so(repro: Path) -> None:
    s = _summary(repro, "pf-cs")
    assert s["left_road_at_s"] is not None
    tr = _trace(repro, "pf-cs")
    i = int(np.searchsorted(tr["time_s"], s["left_road_at_s"] - 1e-9))
    off = (tr["d_m"] < -1.75 - 0.9) | (tr["d_m"] > 8.75 + 0.9)  # lane 0's centre at d = 0
    assert not off[:i].any() and off[i : i + 2].any()  # that step, or the pose it led to
    verdicts = _report_verdicts((repro / "report.md").read_text())
    leaves = next(c for c in CLAIMS if c.key == "cs_leaves_road")
    assert verdicts[leaves.text] == "yes"


@pytest.mark.xfail(
    strict=True,
    raises=AssertionError,
    reason="on the road PF-CS weaves to 2.66 m (into lane 1), spins and leaves the road on "
    "the right at 15.2 s; only off the road does it deviate by more (docs/reproduction.md)",
)
def test_pf_cs_swerves_by_a_lane_before_it_leaves_the_road(repro: Path) -> None:
    assert _summary(repro, "pf-cs")["max_lateral_deviation_on_road_m"] >= 3.5


@pytest.mark.xfail(
    strict=True,
    raises=AssertionError,
    reason="with the calibrated paper set PF-SP brakes in lane behind the cut-in car "
    "(0.24 m); the paper has it swerve by 11 m",
)
def test_pf_sp_swerves_by_a_lane(repro: Path) -> None:
    assert _summary(repro, "pf-sp")["max_lateral_deviation_m"] >= 3.5


def test_pf_oapp_stays_in_its_lane(repro: Path) -> None:
    assert _summary(repro, "pf-oapp")["max_lateral_deviation_m"] <= 0.5


def test_pf_oapp_yaw_stays_under_half_a_degree(repro: Path) -> None:
    tr = _trace(repro, "pf-oapp")
    assert np.max(np.abs(tr["yaw_rel_deg"])) <= 0.5


def test_pf_oapp_sideslip_stays_small(repro: Path) -> None:
    tr = _trace(repro, "pf-oapp")
    assert np.max(np.abs(tr["sideslip_deg"])) <= 0.2


@pytest.mark.xfail(
    strict=True,
    raises=AssertionError,
    reason="PF-OAPP steers up to 1.50 deg (paper: -1.00 to 0.25 deg) while it brakes behind "
    "the cut-in car; yaw 0.31 deg and sideslip 0.15 deg are within the paper's bounds",
)
def test_pf_oapp_steering_stays_within_one_degree(repro: Path) -> None:
    tr = _trace(repro, "pf-oapp")
    assert np.max(np.abs(tr["steer_deg"])) <= 1.0


def test_pf_cs_reaches_the_steering_limit(repro: Path) -> None:
    tr = _trace(repro, "pf-cs")
    assert np.max(np.abs(tr["steer_deg"])) >= 10.0 - 1e-3  # the limit is 0.17453 rad
    assert _summary(repro, "pf-cs")["steer_saturated_s"] > 0.0


def test_pf_oapp_slows_more_than_pf_sp(repro: Path) -> None:
    oapp, sp = _summary(repro, "pf-oapp"), _summary(repro, "pf-sp")
    assert oapp["min_speed_mps"] < sp["min_speed_mps"]


def test_pf_oapp_brakes_after_emergence(repro: Path) -> None:
    s = _summary(repro, "pf-oapp")
    tr = _trace(repro, "pf-oapp")
    after = tr["time_s"] >= s["emergence_times_s"][0]
    assert tr["speed_mps"][after].min() < 27.0 - 1.0  # below the hidden car's speed
    assert tr["accel_mps2"][after].min() < -0.5


def test_pf_oapp_does_not_collide(repro: Path) -> None:
    assert _summary(repro, "pf-oapp")["collisions"] == 0


def test_alphas_at_emergence(repro: Path) -> None:
    s = _summary(repro, "pf-oapp")
    t_em = s["emergence_times_s"][0]
    tr = _trace(repro, "pf-oapp")
    i = int(np.searchsorted(tr["time_s"], t_em - 1e-9))
    assert tr["alpha1"][i] > 1.0
    assert tr["alpha2"][i] < 0.5


# --- the sweep -------------------------------------------------------------------------
def test_sweep_design_covers_the_ranges() -> None:
    vs = sweep_variants()
    assert len(vs) >= 27
    assert len({v.name for v in vs}) == len(vs)
    assert {v.start_shift_s for v in vs} == {-1.5, 0.0, 1.5}
    assert {v.lateral_speed_mps for v in vs} == {1.5, 2.25, 3.0}
    for attr in ("ego_dv_mps", "occluder_dv_mps", "hidden_dv_mps"):
        assert {getattr(v, attr) for v in vs} == {-1.0, 0.0, 1.0}
        # balanced: every level appears equally often
        counts = [sum(1 for v in vs if getattr(v, attr) == lv) for lv in (-1.0, 0.0, 1.0)]
        assert counts == [9, 9, 9]
    assert any(
        v.start_shift_s == 0 and v.lateral_speed_mps == 2.25 and v.ego_dv_mps == 0 for v in vs
    )


FACTORS = ("start_shift_s", "lateral_speed_mps", "ego_dv_mps", "occluder_dv_mps", "hidden_dv_mps")


@pytest.mark.parametrize(
    "pair", [(a, b) for i, a in enumerate(FACTORS) for b in FACTORS[i + 1 :]], ids=str
)
def test_sweep_design_balances_every_pair_of_factors(pair: tuple[str, str]) -> None:
    """Orthogonal array: each of the 9 level pairs of two factors appears 27 / 9 = 3 times,
    so no factor's effect is confounded with another's (e.g. occluder and hidden car equal)."""
    from collections import Counter

    vs = sweep_variants()
    a, b = pair
    counts = Counter((getattr(v, a), getattr(v, b)) for v in vs)
    assert len(counts) == 9, counts
    assert set(counts.values()) == {len(vs) // 9}, counts


# --- the training and held-out variants -------------------------------------------------
@pytest.mark.parametrize("make", [training_variants, heldout_variants], ids=["train", "held-out"])
def test_drawn_variants_are_latin_hypercubes_in_the_ranges(make) -> None:
    vs = make()
    n = len(vs)
    assert make() == vs  # deterministic
    for key, (lo, hi) in RANGES.items():
        x = np.array([getattr(v, key) for v in vs])
        assert np.all((x >= lo - 1e-3) & (x <= hi + 1e-3)), key
        strata = np.clip(((x - lo) / (hi - lo) * n).astype(int), 0, n - 1)
        # one variant per stratum, up to the 3-decimal rounding at a stratum's edge
        assert len(set(strata.tolist())) >= n - 1, key


def test_training_and_held_out_sets_are_disjoint() -> None:
    train, held = training_variants(), heldout_variants()
    assert {v.split for v in train} == {"train"} and {v.split for v in held} == {"held-out"}
    assert not {v.name for v in train} & {v.name for v in held}
    inputs = lambda v: tuple(getattr(v, k) for k in RANGES)  # noqa: E731
    assert not {inputs(v) for v in train} & {inputs(v) for v in held}
    assert len(held) >= 20  # enough for a share of 90 % to mean something


def test_wilson_interval() -> None:
    lo, hi = wilson_interval(9, 10)
    assert lo == pytest.approx(0.5958, abs=1e-3) and hi == pytest.approx(0.9821, abs=1e-3)
    assert wilson_interval(0, 5)[0] == 0.0 and wilson_interval(5, 5)[1] == 1.0


def _sweep_rows(out: Path) -> list[dict[str, str]]:
    with (out / "sweep" / "sweep.csv").open() as f:
        return list(csv.DictReader(f))


def test_sweep_csv_has_one_row_per_variant_and_planner(repro: Path) -> None:
    rows = _sweep_rows(repro)
    variants = training_variants() + heldout_variants()
    assert [(r["variant"], r["planner"]) for r in rows] == [
        (v.name, p) for v in variants for p in PLANNERS
    ]
    assert {r["split"] for r in rows} == {"train", "held-out"}
    with (repro / "sweep" / "sweep.csv").open() as f:
        head = next(csv.reader(f))
    assert len(head) == len(set(head)), "duplicate columns"
    for r, (v, p) in zip(rows, [(v, p) for v in variants for p in PLANNERS], strict=True):
        assert r["split"] == v.split
        assert float(r["lateral_speed_mps"]) == v.lateral_speed_mps
        s = _summary_at(repro / "sweep" / v.name / p)
        for key, value in s.items():  # every scalar summary metric, as in summary.json
            if isinstance(value, (bool, list, dict)) or value is None:
                continue
            assert key in r, key
            if isinstance(value, (int, float)):
                assert float(r[key]) == pytest.approx(value), (v.name, p, key)


def _summary_at(folder: Path) -> dict:
    return json.loads((folder / "summary.json").read_text())


def test_sweep_variants_change_the_scenario(repro: Path) -> None:
    fired = {
        json.dumps(_summary_at(repro / "sweep" / v.name / "pf-oapp")["events_fired"])
        for v in heldout_variants()
    }
    assert len(fired) > len(heldout_variants()) // 2  # lane changes start at other times


def _heldout_share(out: Path, planner: str, ok) -> float:
    held = heldout_variants()
    return sum(1 for v in held if ok(_summary_at(out / "sweep" / v.name / planner))) / len(held)


def test_held_out_pf_oapp_stays_in_lane_without_collision(repro: Path) -> None:
    """Target of the calibration, on variants it never saw: >= 90 %."""
    share = _heldout_share(
        repro,
        "pf-oapp",
        lambda s: s["max_lateral_deviation_m"] <= 0.5 and s["collisions"] == 0,
    )
    assert share >= 0.9, share


def test_held_out_pf_cs_swerves_by_a_lane(repro: Path) -> None:
    """Target of the calibration, >= 80 %, on the whole run's deviation, off the road
    included, as in the paper (docs/reproduction.md: 24 of 24 on 2026-12-24; before it
    leaves the road, the earlier measure, 7 of 24)."""
    share = _heldout_share(repro, "pf-cs", lambda s: s["max_lateral_deviation_m"] >= 3.5)
    assert share >= 0.8, share


def test_sweep_runs_follow_the_paper_protocol_and_record_road_departure(repro: Path) -> None:
    """Every run of the paper protocol goes on off the road (``ego.off_road_end_m: null``)
    and says when it left the road; a deviation measured before that never exceeds the
    whole run's."""
    import yaml

    for v in training_variants() + heldout_variants():
        for p in PLANNERS:
            folder = repro / "sweep" / v.name / p
            cfg = yaml.safe_load((folder / "config.yaml").read_text())
            assert cfg["scenario"]["ego"]["off_road_end_m"] is None
            s = _summary_at(folder)
            assert s["end_reason"] == "end_time", (v.name, p)
            assert "left_road_at_s" in s
            assert s["max_lateral_deviation_on_road_m"] <= s["max_lateral_deviation_m"]
            if s["left_road_at_s"] is None:
                assert s["max_lateral_deviation_on_road_m"] == s["max_lateral_deviation_m"]


def test_report_gives_the_shares_per_split_with_intervals(repro: Path) -> None:
    text = (repro / "report.md").read_text()
    n_train, n_held = len(training_variants()), len(heldout_variants())
    assert f"## Robustness sweep ({n_train + n_held} variants)" in text
    assert "| claim | train | held-out |" in text
    rows = _sweep_rows(repro)
    section = text.split("## Robustness sweep", 1)[1].split("\n## ", 1)[0]
    for c in CLAIMS:
        line = next(ln for ln in section.splitlines() if ln.startswith(f"| {c.text} | "))
        for split, n in (("train", n_train), ("held-out", n_held)):
            k = sum(int(r[f"claim.{c.key}"]) for r in rows if r["split"] == split) // 3
            lo, hi = wilson_interval(k, n)
            assert f"{k}/{n} ({100.0 * k / n:.0f} %, {100 * lo:.0f}–{100 * hi:.0f} %)" in line


# --- the sensitivity study of the sweep -------------------------------------------------
def _sensitivity_rows(out: Path) -> list[dict[str, str]]:
    with (out / "sensitivity.csv").open() as f:
        return list(csv.DictReader(f))


def test_sensitivity_figure_is_written_and_referenced(repro: Path) -> None:
    from PIL import Image

    with Image.open(repro / "sensitivity.png") as im:
        assert im.format == "PNG"
        w, h = im.size
        assert w >= 600 and h >= 400
        assert np.asarray(im.convert("L"), dtype=float).std() > 5.0, "blank image"
    text = (repro / "report.md").read_text()
    section = text.split(f"## Sensitivity ({N_SENSITIVITY} held-out variants)", 1)[1]
    assert "](sensitivity.png)" in section.split("\n## ", 1)[0]


def test_sensitivity_csv_has_every_parameter_at_every_factor(repro: Path) -> None:
    rows = _sensitivity_rows(repro)
    assert [(r["parameter"], float(r["factor"])) for r in rows] == [
        (p.path, f) for p in FREE for f in SENSITIVITY_FACTORS
    ]
    assert list(rows[0]) == ["parameter", "factor", "value", *(c.key for c in CLAIMS)]
    centre = paper_values()
    for r in rows:
        value, f = float(r["value"]), float(r["factor"])
        assert value == pytest.approx(centre[r["parameter"]] * f, rel=5e-3), r
        for c in CLAIMS:  # a share of N_SENSITIVITY variants
            k = float(r[c.key]) * N_SENSITIVITY
            assert 0 <= k <= N_SENSITIVITY and k == pytest.approx(round(k)), (r, c.key)


def test_sensitivity_runs_use_the_changed_parameter(repro: Path) -> None:
    """Every off-centre point really ran, with its value in each planner's config.yaml."""
    import yaml

    names = [v.name for v in heldout_variants()[:N_SENSITIVITY]]
    for r in _sensitivity_rows(repro):
        if float(r["factor"]) == 1.0:
            continue
        section, key = r["parameter"].split(".", 1)
        for v in names:
            for p in PLANNERS:
                run = repro / "sensitivity" / f"{r['parameter']}-x{float(r['factor']):g}" / v / p
                assert (run / "summary.json").is_file(), run
                cfg = yaml.safe_load((run / "config.yaml").read_text())
                assert _find_key(cfg, section, key) == pytest.approx(float(r["value"])), run


def _find_key(cfg, section: str, key: str):
    if isinstance(cfg, dict):
        if isinstance(cfg.get(section), dict) and key in cfg[section]:
            return cfg[section][key]
        for v in cfg.values():
            got = _find_key(v, section, key)
            if got is not None:
                return got
    return None


def test_sensitivity_centre_equals_the_sweeps_own_shares(repro: Path) -> None:
    names = {v.name for v in heldout_variants()[:N_SENSITIVITY]}
    sweep = [r for r in _sweep_rows(repro) if r["variant"] in names and r["planner"] == "pf-oapp"]
    assert len(sweep) == N_SENSITIVITY
    want = {c.key: sum(int(r[f"claim.{c.key}"]) for r in sweep) / N_SENSITIVITY for c in CLAIMS}
    centre = [r for r in _sensitivity_rows(repro) if float(r["factor"]) == 1.0]
    assert len(centre) == len(FREE)
    for r in centre:
        assert {c.key: float(r[c.key]) for c in CLAIMS} == pytest.approx(want), r["parameter"]


# --- the paper's emergence time ----------------------------------------------------------
def test_paper_timing_range_follows_from_the_paper_states() -> None:
    assert paper_timing_range_m() == pytest.approx(100.5 - 3.0 * 13.96)
    assert abs(PAPER_TIMING_RANGE_M - 58.62) <= 0.01


@pytest.mark.parametrize("planner", PLANNERS)
def test_paper_timing_emerges_at_the_papers_time(repro: Path, planner: str) -> None:
    s = _summary_at(repro / "paper-timing" / planner)
    assert s["emergence_vehicles"][:1] == ["hidden"]
    assert abs(s["emergence_times_s"][0] - PAPER_EMERGENCE_S) <= 0.2
    cfg = (repro / "paper-timing" / planner / "config.yaml").read_text()
    assert "hidden_until_detected: true" in cfg


def test_report_has_the_paper_timing_section(repro: Path) -> None:
    text = (repro / "report.md").read_text()
    section = text.split("## Paper timing", 1)[1].split("\n## ", 1)[0]
    s = _summary_at(repro / "paper-timing" / "pf-oapp")
    assert f"{s['emergence_times_s'][0]:.2f}" in section
    assert f"{PAPER_TIMING_RANGE_M:.2f} m" in section
    assert "| alpha1 | 1.33 |" in section


def test_run_all_calls_after_once_when_the_first_tasks_have_ended(tmp_path: Path) -> None:
    """The figures start once the nominal runs (the first tasks) have ended, while the
    others may still run; here every task fails at once (an unknown planner)."""
    from oapp_sumo.studies.paper.reproduce import PAPER_SCENARIO, _run_all, _Task

    sc = load_scenario(PAPER_SCENARIO)
    tasks = [_Task(sc, "no-such-planner", tmp_path / f"t{i}", False) for i in range(4)]
    seen: list[list[bool]] = []

    def after() -> None:
        seen.append([(t.out_dir / "error.txt").is_file() for t in tasks[:2]])

    errors = _run_all(tasks, 2, False, "test", after=(2, after))
    assert seen == [[True, True]]
    assert len(errors) == 4 and all(errors.values())


def test_the_figure_groups_draw_every_figure_once() -> None:
    from oapp_sumo.studies.paper.reproduce import FIGURE_GROUPS
    from oapp_sumo.viz.figures import FIGURES

    keys = [k for group in FIGURE_GROUPS for k in group]
    assert sorted(keys) == sorted(FIGURES) and len(keys) == len(set(keys))
