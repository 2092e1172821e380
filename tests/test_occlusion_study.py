"""The occlusion study (``scenarios/occlusion-study.yaml``): its quick variant run for real
through the CLI (headless libsumo, 2 workers), and the occlusion section of its report.

The quick variant is one density x three planners x two seeds (the full study's runs of
them, 25 s each). Checked: every
planner has a row per group in ``occlusion.csv`` and ``summary.md``, the groups split the runs
as the rows say, the intervals hold their means, the per-planner emergence plots exist, and
(a property that can fail) PF-SP's and PF-OAPP's rows differ wherever PF-SP's run had an
RSS-unsafe emergence near the ego; the quick seed has at least one such run.
"""

from __future__ import annotations

import csv
import math
import subprocess
import sys
from pathlib import Path

import pytest

from oapp_sumo.studies.density import occlusion
from oapp_sumo.studies.density.store import read_table

ROOT = Path(__file__).resolve().parents[1]
STUDY = ROOT / "scenarios" / "occlusion-study.yaml"
PLANNERS = ("pf-sp", "pf-oapp", "pf-oapp-anticipate")


@pytest.fixture(scope="module")
def quick(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("occlusion") / "quick"
    args = ["study", str(STUDY), "--quick", "--workers", "2", "--out", str(out), "--quiet"]
    proc = subprocess.run(
        [sys.executable, "-m", "oapp_sumo.cli.main", *args],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert proc.returncode == 0, proc.stderr
    return out


@pytest.mark.sumo
@pytest.mark.slow
def test_quick_occlusion_study_report(quick: Path) -> None:
    rows = read_table(quick / "results.csv")
    assert [r["planner"] for r in rows] == [p for p in PLANNERS for _ in (0, 1)]
    assert all(r["status"] == "ok" for r in rows), [r["error"] for r in rows]
    with (quick / "occlusion.csv").open(newline="") as f:
        reader = csv.DictReader(f)
        assert tuple(reader.fieldnames or ()) == occlusion.OCCLUSION_COLUMNS
        table = list(reader)
    metrics = [m for m, _, _ in occlusion.OCCLUSION_METRICS]
    keys = [(t["planner"], t["group"], t["metric"]) for t in table]
    assert keys == [(p, g, m) for p in PLANNERS for g in occlusion.GROUPS for m in metrics]
    by = {(t["planner"], t["group"], t["metric"]): t for t in table}
    for p in PLANNERS:
        mine = [r for r in rows if r["planner"] == p]
        groups = {
            "with": [r for r in mine if r["emergences_rss_unsafe"] > 0],
            "without": [r for r in mine if r["emergences_rss_unsafe"] == 0],
            "no_cut_in": [r for r in mine if r["cut_ins"] == 0],
        }
        for g, runs in groups.items():  # the groups split the runs as the rows say
            assert int(by[p, g, "collisions"]["n"]) == len(runs)
            if not runs:
                continue
            hit = sum(r["collisions"] > 0 for r in runs) / len(runs)
            assert float(by[p, g, "collisions"]["mean"]) == pytest.approx(hit)
            for col in ("max_lateral_deviation_m", "max_abs_yaw_deg", "max_decel_mps2"):
                mean = sum(r[col] for r in runs) / len(runs)
                assert float(by[p, g, col]["mean"]) == pytest.approx(mean)
    for t in table:
        if t["ci_low"]:
            assert float(t["ci_low"]) <= float(t["mean"]) <= float(t["ci_high"])
    summary = (quick / "summary.md").read_text()
    assert "## Occlusion: runs with and without an RSS-unsafe emergence" in summary
    for g in occlusion.GROUPS:
        assert f"### Over the {occlusion.GROUP_TITLES[g]}" in summary
    for p in PLANNERS:
        assert summary.count(f"| {p} | ") >= len(occlusion.GROUPS)
    for col, _ in occlusion.EVENT_PLOTS:
        png = quick / "plots" / f"emergences_{col}.png"
        assert png.read_bytes()[:4] == b"\x89PNG"
    # the property: PF-SP and PF-OAPP differ wherever an RSS-unsafe emergence was near
    events = occlusion.read_events(quick / "events.csv")
    n, differ, same = occlusion.pairs_differ(rows, events)
    assert n >= 1, "the quick seed has no RSS-unsafe emergence near the ego"
    assert differ == n, f"identical PF-SP and PF-OAPP rows: {same}"
    emergences_md = (quick / "emergences.md").read_text()
    assert f"in {differ} of them the PF-SP and PF-OAPP rows differ" in emergences_md
    # where the RSS-unsafe emergences happened: the rows' counts, the events' places
    places = occlusion.place_table(rows, events)
    for r in rows:
        mine = [e for e in events if e["run_id"] == r["run_id"] and e["rss_violation"]]
        assert r["emergences_rss_unsafe"] == len(mine)
        ahead = [e for e in mine if e["lon_offset_m"] >= 0]
        assert r["emergences_rss_unsafe_ahead"] == len(ahead)
    for p in PLANNERS:
        total = sum(r["emergences_rss_unsafe"] for r in rows if r["planner"] == p)
        assert sum(places[p].values()) == total and places[p]["unknown"] == 0
        assert f"| {p} | " + " | ".join(str(places[p][c]) for c in occlusion.PLACES[:4]) in (
            emergences_md
        )


def test_pairs_differ_on_made_up_rows() -> None:
    def row(p, seed, lat, rid=None):
        return {
            "run_id": rid or f"k10-{p}-s{seed:03d}",
            "planner": p,
            "density_veh_per_km_lane": 10.0,
            "seed_index": seed,
            "status": "ok",
            "max_lateral_deviation_m": lat,
            "max_abs_yaw_deg": 1.0,
            "max_abs_steer_deg": 1.0,
        }

    rows = [row("pf-sp", 0, 0.5), row("pf-oapp", 0, 0.3), row("pf-sp", 1, 0.2)]
    rows.append(row("pf-oapp", 1, 0.2))
    near = {"rss_violation": True, "center_distance_m": occlusion.NEAR_EMERGENCE_M}
    far = {"rss_violation": True, "center_distance_m": occlusion.NEAR_EMERGENCE_M + 1}
    safe = {"rss_violation": False, "center_distance_m": 5.0}
    events = [{"run_id": "k10-pf-sp-s000", **near}, {"run_id": "k10-pf-sp-s001", **far}]
    assert occlusion.pairs_differ(rows, events) == (1, 1, [])
    events.append({"run_id": "k10-pf-sp-s001", **near})
    assert occlusion.pairs_differ(rows, events) == (2, 1, ["k10-pf-sp-s001"])
    assert occlusion.pairs_differ(rows, [{"run_id": "k10-pf-sp-s000", **safe}]) == (0, 0, [])


def test_place_of_an_emergence() -> None:
    """Ahead or behind by the centres along the road, in line or beside by the side gap."""
    place = occlusion.place_of
    assert place({"lon_offset_m": 30.0, "lateral_gap_m": 0.0}) == "ahead, in line"
    assert place({"lon_offset_m": 30.0, "lateral_gap_m": 1.7}) == "ahead, beside"
    assert place({"lon_offset_m": -60.0, "lateral_gap_m": 0.0}) == "behind, in line"
    assert place({"lon_offset_m": -0.1, "lateral_gap_m": 1.7}) == "behind, beside"
    assert (
        place({"lon_offset_m": 0.0, "lateral_gap_m": 1.7}) == "ahead, beside"
    )  # level: RSS's front car
    assert place({"lon_offset_m": float("nan"), "lateral_gap_m": 0.0}) == "unknown"
    assert place({"lateral_gap_m": 0.0}) == "unknown"  # an older run's event
    rows = [
        {"run_id": "a0", "planner": "a", "status": "ok"},
        {"run_id": "b0", "planner": "b", "status": "ok"},
        {"run_id": "b1", "planner": "b", "status": "error"},
    ]
    unsafe = {"rss_violation": True, "lateral_gap_m": 0.0}
    events = [
        {"run_id": "a0", "lon_offset_m": 10.0, **unsafe},
        {"run_id": "a0", "lon_offset_m": -10.0, **unsafe},
        {"run_id": "a0", "lon_offset_m": 10.0, "rss_violation": False, "lateral_gap_m": 0.0},
        {"run_id": "b0", "lon_offset_m": 5.0, "rss_violation": True, "lateral_gap_m": 2.0},
        {"run_id": "b1", "lon_offset_m": 5.0, **unsafe},  # a failed run's: not counted
    ]
    t = occlusion.place_table(rows, events)
    assert t["a"] == {
        **dict.fromkeys(occlusion.PLACES, 0),
        "ahead, in line": 1,
        "behind, in line": 1,
    }
    assert t["b"] == {**dict.fromkeys(occlusion.PLACES, 0), "ahead, beside": 1}
    md = occlusion.emergences_markdown("t", None, {}, [], t)
    assert "| a | 1 | 0 | 1 | 0 | 2 |" in md and "| b | 0 | 1 | 0 | 0 | 1 |" in md
    assert "unknown" not in md  # no column for it when no event lacks the offset


def test_occlusion_table_groups_and_intervals() -> None:
    def row(p, unsafe, lat, coll=0, cut=1):
        return {
            "planner": p,
            "status": "ok",
            "emergences_rss_unsafe": unsafe,
            "collisions": coll,
            "cut_ins": cut,
            "max_lateral_deviation_m": lat,
            "mean_speed_mps": 20.0,
        }

    rows = [row("a", 1, 0.2), row("a", 2, 0.4, coll=1), row("a", 0, 0.1, cut=0)]
    rows.append({"planner": "a", "status": "error"})
    t = occlusion.occlusion_table(rows)["a"]
    assert t["with"]["max_lateral_deviation_m"].mean == pytest.approx(0.3)
    # t interval of the mean of 0.2 and 0.4: 0.3 +- t(0.975, 1) * 0.1414 / sqrt(2)
    half = 12.706204736 * math.sqrt(0.02) / math.sqrt(2)
    assert t["with"]["max_lateral_deviation_m"].high == pytest.approx(0.3 + half, rel=1e-6)
    assert t["with"]["collisions"].mean == 0.5 and t["with"]["collisions"].n == 2
    assert t["without"]["collisions"].n == 1 and t["without"]["collisions"].mean == 0.0
    assert t["no_cut_in"]["mean_speed_mps"].n == 1
