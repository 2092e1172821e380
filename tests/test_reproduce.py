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
from oapp_sumo.studies.paper.reproduce import (
    CLAIMS,
    PAPER_SCENARIO,
    _read_set,
    check_claims,
    render_report,
    reproduce,
)
from oapp_sumo.studies.paper.variants import Variant, sweep_variants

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
    out = tmp_path_factory.mktemp("reproduce")
    main(["reproduce", "--out", str(out), "--quiet", "--workers", "2"])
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
    """claim text -> "PASS" / "FAIL", read from the report's claims table."""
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
    assert got == {c.text: "PASS" if verdicts[c.key][0] else "FAIL" for c in CLAIMS}
    # and a known one, checked here on the run's own summary: PF-CS swerves by a lane
    assert got[CLAIMS[0].text] == "PASS"


def _hand_made_run(name: str, **summary) -> RunFolder:
    """A run folder in memory whose summary holds every claim (overridden by ``summary``)."""
    t = np.arange(0.0, 20.0, 0.1)
    em = 10.0
    trace = {
        "time_s": t,
        "steer_deg": 0.5 * np.sin(t),
        "fx": np.where(t >= em, -2.0, 0.5),
        "fy": 0.1 * np.cos(t),
        "alpha1": np.where(t >= em, 1.3, 1.0),
        "alpha2": np.where(t >= em, 0.4, 1.0),
    }
    base = {
        "max_lateral_deviation_m": 4.0 if name != "pf-oapp" else 0.2,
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
    return RunFolder(name, Path(name), base, trace)


#: claim key -> (planner, summary change) that makes that claim, and only it, fail
BREAK_ONE = {
    "cs_swerves": ("pf-cs", {"max_lateral_deviation_m": 1.0}),
    "sp_swerves": ("pf-sp", {"max_lateral_deviation_m": 3.4}),
    "oapp_in_lane": ("pf-oapp", {"max_lateral_deviation_m": 0.6}),
    "oapp_smooth": ("pf-oapp", {"max_abs_yaw_deg": 0.7}),
    "cs_saturates": ("pf-cs", {"steer_saturated_s": 0.0}),
    "oapp_slower": ("pf-oapp", {"min_speed_mps": 24.5}),
    "oapp_no_collision": ("pf-oapp", {"collisions": 1}),
    "alphas": ("pf-oapp", {"emergence_times_s": [], "emergence_vehicles": []}),
}


@pytest.mark.parametrize("broken", [None, *BREAK_ONE])
def test_report_verdicts_on_hand_made_runs(broken: str | None, tmp_path: Path) -> None:
    """Runs whose verdicts are known by construction: all PASS, or exactly one FAIL."""
    assert set(BREAK_ONE) == {c.key for c in CLAIMS}
    runs = {p: _hand_made_run(p) for p in PLANNERS}
    if broken is not None:
        planner, change = BREAK_ONE[broken]
        runs[planner] = _hand_made_run(planner, **change)
    text = render_report(load_scenario(PAPER_SCENARIO), runs, {}, tmp_path, {}, None)
    expected = {c.text: "FAIL" if c.key == broken else "PASS" for c in CLAIMS}
    assert _report_verdicts(text) == expected
    assert {c.text: "PASS" if check_claims(runs)[c.key][0] else "FAIL" for c in CLAIMS} == (
        expected
    )


def test_emergence_from_the_blind_area(repro: Path) -> None:
    for p in PLANNERS:
        s = _summary(repro, p)
        assert s["emergence_vehicles"][:1] == ["hidden"], p


# --- the paper's claims, on the real run -------------------------------------------------
def test_pf_cs_swerves_by_a_lane(repro: Path) -> None:
    assert _summary(repro, "pf-cs")["max_lateral_deviation_m"] >= 3.5


def test_pf_sp_swerves_by_a_lane(repro: Path) -> None:
    assert _summary(repro, "pf-sp")["max_lateral_deviation_m"] >= 3.5


RECALIBRATE = pytest.mark.xfail(
    strict=True,
    raises=AssertionError,
    reason="since other cars' lateral speed is counted once (it was counted twice), the paper "
    "set's parameters, fitted with the error, no longer hold PF-OAPP in lane: it deviates "
    "3.93 m, yaw 9.8 deg; recalibration on held-out variants is its own issue",
)


@RECALIBRATE
def test_pf_oapp_stays_in_its_lane(repro: Path) -> None:
    assert _summary(repro, "pf-oapp")["max_lateral_deviation_m"] <= 0.5


# Known deviations of our reproduction (docs/reproduction.md): strict xfail, so that the
# test fails loudly the day the claim starts to hold and the marker must go.
@pytest.mark.xfail(
    strict=True,
    raises=AssertionError,
    reason="PF-OAPP's largest yaw is 9.8 deg (0.51 deg before other cars' lateral speed was "
    "counted once), above the paper's 0.5 deg",
)
def test_pf_oapp_yaw_stays_under_half_a_degree(repro: Path) -> None:
    tr = _trace(repro, "pf-oapp")
    assert np.max(np.abs(tr["yaw_rel_deg"])) <= 0.5


@RECALIBRATE
def test_pf_oapp_yaw_stays_under_one_degree(repro: Path) -> None:
    tr = _trace(repro, "pf-oapp")
    assert np.max(np.abs(tr["yaw_rel_deg"])) <= 1.0


@RECALIBRATE
def test_pf_oapp_sideslip_and_steering_stay_small(repro: Path) -> None:
    tr = _trace(repro, "pf-oapp")
    assert np.max(np.abs(tr["sideslip_deg"])) <= 0.2
    assert np.max(np.abs(tr["steer_deg"])) <= 1.0


def test_pf_cs_reaches_the_steering_limit(repro: Path) -> None:
    tr = _trace(repro, "pf-cs")
    assert np.max(np.abs(tr["steer_deg"])) >= 10.0 - 1e-3  # the limit is 0.17453 rad
    assert _summary(repro, "pf-cs")["steer_saturated_s"] > 0.0


@pytest.mark.xfail(
    strict=True,
    raises=AssertionError,
    reason="PF-SP swerves behind the occluder and brakes for it (17.82 m/s); PF-OAPP, "
    "which swerves too since the lateral-speed fix, bottoms out at 18.37 m/s",
)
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


def test_sweep_runs_variants_and_reports_shares(tmp_path: Path) -> None:
    variants = (
        Variant("early-slow", start_shift_s=-1.5, lateral_speed_mps=1.5, ego_dv_mps=1.0),
        Variant("late-fast", start_shift_s=1.5, lateral_speed_mps=3.0, hidden_dv_mps=-1.0),
    )
    done = reproduce(tmp_path, sweep=True, workers=2, progress=False, variants=variants)
    text = done.report.read_text()
    assert "## Robustness sweep (2 variants)" in text
    for c in CLAIMS:
        assert any(
            line.startswith(f"| {c.text} | ") and "/2 (" in line for line in text.splitlines()
        )
    rows = list(csv.DictReader((tmp_path / "sweep" / "sweep.csv").open()))
    assert [r["variant"] for r in rows] == ["early-slow", "late-fast"]
    # the variant really changed the scenario: the lane change starts 3 s apart
    fired = [
        json.loads((tmp_path / "sweep" / v.name / "pf-oapp" / "summary.json").read_text())[
            "events_fired"
        ]
        for v in variants
    ]
    assert fired[0] != fired[1]
