"""The occlusion part of a study's report: what each planner does where occlusion bites.

Per planner, pooled over the densities, the runs (status ``ok``) are split into those with
at least one RSS-unsafe emergence (``emergences_rss_unsafe > 0``: a vehicle emerged from the
blind area while the ego was in RSS violation with it) and those without. Over each group:

- ``collisions``: the share of runs with an ego collision, Wilson score interval;
- ``max_lateral_deviation_m``, ``max_abs_yaw_deg``, ``max_decel_mps2``, ``rss_violation_s``,
  ``emergences_rss_unsafe``, ``emergences_rss_unsafe_ahead`` (those whose vehicle emerged
  ahead of the ego, the rear car under RSS: the ones the ego's speed can make safe),
  ``mean_speed_mps``: mean and 95 % Student-t interval of the mean (the runs are
  independent; n - 1 degrees of freedom; none for n < 2).

``mean_speed_mps`` is also given over the runs without a cut-in (``cut_ins == 0``): the
price of caution where nothing cut in.

Paired check (:func:`pairs_differ`): for each (density, seed) the PF-SP and PF-OAPP runs meet
the same traffic; where PF-SP's run had an emergence *near the ego* (an RSS-unsafe one whose
centres were at most :data:`NEAR_EMERGENCE_M` apart), the two rows should differ in the
ego's response (the reweighting acts only on such obstacles).

:func:`write_occlusion_report` writes ``occlusion.csv`` (one row per planner, group and
metric) and returns the Markdown section for ``summary.md``, both from the rows alone (so
``--report`` from ``results.csv`` alone redraws them the same); from ``events.csv``, when
the folder has one, it writes ``emergences.md`` (the paired check, the ego's response to
each RSS-unsafe emergence) and the per-planner emergence plots ``plots/emergences_*.png``.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from oapp_sumo.sim.emergence import ahead_of_ego
from oapp_sumo.studies.density.aggregate import (
    CONFIDENCE,
    Estimate,
    estimate_text,
    mean_ci,
    wilson,
)

#: [m] an emergence is near the ego when the centres are at most this far apart
NEAR_EMERGENCE_M = 40.0
#: the run metrics of the occlusion table: (column, title, unit)
OCCLUSION_METRICS: tuple[tuple[str, str, str], ...] = (
    ("collisions", "runs with a collision", "-"),
    ("max_lateral_deviation_m", "peak lateral deviation", "m"),
    ("max_abs_yaw_deg", "peak abs. yaw", "deg"),
    ("max_decel_mps2", "peak deceleration", "m/s²"),
    ("rss_violation_s", "RSS-violation time", "s"),
    ("emergences_rss_unsafe", "RSS-unsafe emergences", "-"),
    ("emergences_rss_unsafe_ahead", "of them ahead of the ego", "-"),
    ("mean_speed_mps", "mean speed", "m/s"),
)
#: the responses compared by the paired check
RESPONSE_COLUMNS = ("max_lateral_deviation_m", "max_abs_yaw_deg", "max_abs_steer_deg")
GROUPS = ("with", "without", "no_cut_in")
GROUP_TITLES = {
    "with": "runs with an RSS-unsafe emergence",
    "without": "runs without one",
    "no_cut_in": "runs without a cut-in",
}
OCCLUSION_COLUMNS = ("planner", "group", "metric", "n", "mean", "ci_low", "ci_high")


def _num(v: Any) -> float | None:
    if v is None or isinstance(v, str | bool):
        return None
    return float(v)


def _groups(rows: Sequence[Mapping[str, Any]]) -> dict[str, list[Mapping[str, Any]]]:
    ok = [r for r in rows if r.get("status") == "ok"]
    return {
        "with": [r for r in ok if (_num(r.get("emergences_rss_unsafe")) or 0) > 0],
        "without": [r for r in ok if (_num(r.get("emergences_rss_unsafe")) or 0) == 0],
        "no_cut_in": [r for r in ok if (_num(r.get("cut_ins")) or 0) == 0],
    }


def occlusion_table(
    rows: Sequence[Mapping[str, Any]],
) -> dict[str, dict[str, dict[str, Estimate]]]:
    """planner -> group -> metric -> estimate (module docstring), planners in row order."""
    planners = list(dict.fromkeys(r["planner"] for r in rows))
    out: dict[str, dict[str, dict[str, Estimate]]] = {}
    for p in planners:
        groups = _groups([r for r in rows if r["planner"] == p])
        out[p] = {}
        for g, runs in groups.items():
            est: dict[str, Estimate] = {}
            for col, _, _ in OCCLUSION_METRICS:
                if col == "collisions":
                    hits = sum(1 for r in runs if (_num(r.get("collisions")) or 0) > 0)
                    est[col] = wilson(hits, len(runs))
                else:
                    est[col] = mean_ci([_num(r.get(col)) for r in runs])
            out[p][g] = est
    return out


def read_events(path: Path) -> list[dict[str, Any]]:
    """Rows of ``events.csv`` (numbers as floats, flags as bools); [] if there is none."""
    if not path.is_file():
        return []
    out = []
    with path.open(newline="", encoding="utf-8") as f:
        for r in csv.DictReader(f):
            row: dict[str, Any] = {}
            for k, v in r.items():
                if v in ("true", "false"):
                    row[k] = v == "true"
                elif k in ("run_id", "vehicle") or v == "":
                    row[k] = v or None
                else:
                    row[k] = float(v)
            out.append(row)
    return out


def near_emergence_runs(events: Sequence[Mapping[str, Any]]) -> set[str]:
    """Run ids with an RSS-unsafe emergence within :data:`NEAR_EMERGENCE_M` of the ego."""
    return {
        str(e["run_id"])
        for e in events
        if e.get("rss_violation") and (e.get("center_distance_m") or math.inf) <= NEAR_EMERGENCE_M
    }


def pairs_differ(
    rows: Sequence[Mapping[str, Any]],
    events: Sequence[Mapping[str, Any]],
    a: str = "pf-sp",
    b: str = "pf-oapp",
) -> tuple[int, int, list[str]]:
    """Among the (density, seed) cells whose ``a`` run had a near emergence: how many, how
    many of them have ``a`` and ``b`` rows that differ in :data:`RESPONSE_COLUMNS`, and the
    run ids of ``a`` where they do not."""
    near = near_emergence_runs(events)
    by_key = {
        (r["planner"], float(r["density_veh_per_km_lane"]), int(r["seed_index"])): r
        for r in rows
        if r.get("status") == "ok"
    }
    n = differ = 0
    same: list[str] = []
    for (p, k, s), ra in sorted(by_key.items(), key=lambda kv: (kv[0][1], kv[0][2], kv[0][0])):
        rb = by_key.get((b, k, s))
        if p != a or rb is None or ra["run_id"] not in near:
            continue
        n += 1
        if any(_num(ra.get(c)) != _num(rb.get(c)) for c in RESPONSE_COLUMNS):
            differ += 1
        else:
            same.append(str(ra["run_id"]))
    return n, differ, same


def identical_cells(rows: Sequence[Mapping[str, Any]], a: str, b: str) -> tuple[int, int]:
    """(cells with both an ``a`` and a ``b`` run, cells whose two rows are identical in
    :data:`RESPONSE_COLUMNS`, ``max_decel_mps2`` and ``mean_speed_mps``)."""
    cols = (*RESPONSE_COLUMNS, "max_decel_mps2", "mean_speed_mps")
    by_key = {
        (r["planner"], float(r["density_veh_per_km_lane"]), int(r["seed_index"])): r
        for r in rows
        if r.get("status") == "ok"
    }
    n = same = 0
    for (p, k, s), ra in by_key.items():
        rb = by_key.get((b, k, s))
        if p != a or rb is None:
            continue
        n += 1
        same += all(_num(ra.get(c)) == _num(rb.get(c)) for c in cols)
    return n, same


PAIRED_COLUMNS = (
    "max_lateral_deviation_m",
    "max_abs_yaw_deg",
    "max_decel_mps2",
    "emergences_rss_unsafe",
    "emergences_rss_unsafe_ahead",
    "mean_speed_mps",
)
"""The columns of the paired comparisons."""


def paired_differences(
    rows: Sequence[Mapping[str, Any]], a: str, b: str, both_unsafe: bool
) -> dict[str, Estimate]:
    """Mean and 95 % t interval of ``a``'s value minus ``b``'s, per column of
    :data:`PAIRED_COLUMNS`, over the (density, seed) cells with a run of each (only those
    where both runs had an RSS-unsafe emergence if ``both_unsafe``): the planners of a cell
    meet the same traffic, so the differences remove most of the spread between cells."""
    by_key = {
        (r["planner"], float(r["density_veh_per_km_lane"]), int(r["seed_index"])): r
        for r in rows
        if r.get("status") == "ok"
    }
    pairs = []
    for (p, k, s), ra in by_key.items():
        rb = by_key.get((b, k, s))
        if p != a or rb is None:
            continue
        if both_unsafe and not (
            (_num(ra.get("emergences_rss_unsafe")) or 0) > 0
            and (_num(rb.get("emergences_rss_unsafe")) or 0) > 0
        ):
            continue
        pairs.append((ra, rb))
    out = {}
    for c in PAIRED_COLUMNS:
        diffs = []
        for ra, rb in pairs:
            va, vb = _num(ra.get(c)), _num(rb.get(c))
            if va is not None and vb is not None:
                diffs.append(va - vb)
        out[c] = mean_ci(diffs)
    return out


PLACES = ("ahead, in line", "ahead, beside", "behind, in line", "behind, beside", "unknown")
"""Where an emerged vehicle was (:func:`place_of`)."""


def place_of(event: Mapping[str, Any]) -> str:
    """One of :data:`PLACES`: the emerged vehicle's centre at or ahead of the ego's or
    behind it (``lon_offset_m >= 0``, :func:`~oapp_sumo.sim.emergence.ahead_of_ego`), and
    its box overlapping the ego's sideways (``lateral_gap_m <= 0``: in line, as in the ego's
    own lane) or beside it; "unknown" for an event of an older run without
    ``lon_offset_m``."""
    offset, side = _num(event.get("lon_offset_m")), _num(event.get("lateral_gap_m"))
    if offset is None or side is None or math.isnan(offset) or math.isnan(side):
        return "unknown"
    return ("ahead" if ahead_of_ego(event) else "behind") + (
        ", in line" if side <= 0 else ", beside"
    )


def place_table(
    rows: Sequence[Mapping[str, Any]], events: Sequence[Mapping[str, Any]]
) -> dict[str, dict[str, int]]:
    """planner -> place (:data:`PLACES`) -> how many RSS-unsafe emergences happened there."""
    planners = {r["run_id"]: r["planner"] for r in rows if r.get("status") == "ok"}
    out = {p: dict.fromkeys(PLACES, 0) for p in dict.fromkeys(planners.values())}
    for e in events:
        p = planners.get(str(e["run_id"]))
        if p is not None and e.get("rss_violation"):
            out[p][place_of(e)] += 1
    return out


EVENT_COLUMNS_RESPONSE = ("peak_decel_mps2", "max_lat_dev_m", "peak_lat_accel_mps2")
"""The ego's response to an emergence, averaged over the RSS-unsafe events."""


def unsafe_event_table(
    rows: Sequence[Mapping[str, Any]], events: Sequence[Mapping[str, Any]]
) -> dict[str, dict[str, Estimate]]:
    """planner -> column -> mean and t interval over its RSS-unsafe emergence events (and
    ``count`` with the largest value as ``high``)."""
    planners = {r["run_id"]: r["planner"] for r in rows if r.get("status") == "ok"}
    out: dict[str, dict[str, Estimate]] = {}
    for p in dict.fromkeys(r["planner"] for r in rows):
        ev = [e for e in events if planners.get(e["run_id"]) == p and e.get("rss_violation")]
        est = {c: mean_ci([_num(e.get(c)) for e in ev]) for c in EVENT_COLUMNS_RESPONSE}
        peaks = [_num(e.get("peak_decel_mps2")) or 0.0 for e in ev]
        est["max_peak_decel_mps2"] = Estimate(
            len(ev), max(peaks) if peaks else math.nan, math.nan, math.nan
        )
        out[p] = est
    return out


def _fmt(x: float) -> str:
    return repr(round(x, 12)) if math.isfinite(x) else ""


def occlusion_csv(table: Mapping[str, Mapping[str, Mapping[str, Estimate]]]) -> str:
    """``occlusion.csv``: one row per planner, group and metric."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(OCCLUSION_COLUMNS)
    for p, groups in table.items():
        for g, est in groups.items():
            for col, e in est.items():
                w.writerow([p, g, col, e.n, _fmt(e.mean), _fmt(e.low), _fmt(e.high)])
    return buf.getvalue()


def occlusion_markdown(
    table: Mapping[str, Mapping[str, Mapping[str, Estimate]]],
    identical: Mapping[str, tuple[int, int]] | None = None,
    paired: Mapping[str, Mapping[str, Estimate]] | None = None,
) -> str:
    """The ``summary.md`` section, from the rows alone: one table per group, the paired
    differences, the rows identical to PF-OAPP's."""
    lines = [
        "## Occlusion: runs with and without an RSS-unsafe emergence",
        "",
        f"Per planner, pooled over the densities. Mean and {CONFIDENCE:.0%} interval: "
        "Student-t interval of the mean over runs; Wilson interval for the share of runs "
        "with a collision. An RSS-unsafe emergence: a vehicle emerged from the blind area "
        "while in RSS violation with the ego. Also in `occlusion.csv`; the emergence events "
        "one by one (from `events.csv`) are in `emergences.md`.",
        "",
    ]
    for g in GROUPS:
        cols = OCCLUSION_METRICS if g != "no_cut_in" else (OCCLUSION_METRICS[-1],)
        head = ["planner", "runs"] + [f"{t} [{u}]" for _, t, u in cols]
        lines += [f"### Over the {GROUP_TITLES[g]}", ""]
        lines.append("| " + " | ".join(head) + " |")
        lines.append("|" + "|".join("---" for _ in head) + "|")
        for p, groups in table.items():
            est = groups[g]
            n = est["collisions"].n
            lines.append(
                "| " + " | ".join([p, str(n), *(estimate_text(est[c]) for c, _, _ in cols)]) + " |"
            )
        lines.append("")
    if paired:
        head = ["difference", "cells", *PAIRED_COLUMNS]
        lines += [
            "Paired differences, per (density, seed) cell (the same traffic), mean and "
            f"{CONFIDENCE:.0%} t interval:",
            "",
            "| " + " | ".join(head) + " |",
            "|" + "|".join("---" for _ in head) + "|",
        ]
        for label, est in paired.items():
            n = max(e.n for e in est.values())
            cells = [estimate_text(est[c]) for c in PAIRED_COLUMNS]
            lines.append("| " + " | ".join([label, str(n), *cells]) + " |")
        lines.append("")
    if identical:
        lines += [
            "Rows identical to PF-OAPP's in the same (density, seed) (peak lateral deviation, "
            "yaw, steering, peak deceleration and mean speed all equal):",
            "",
            "| planner | cells | identical to pf-oapp |",
            "|---|---|---|",
        ]
        for p, (n, same) in identical.items():
            lines.append(f"| {p} | {n} | {same} |")
        lines.append("")
    return "\n".join(lines)


def emergences_markdown(
    title: str,
    pairs: tuple[int, int, list[str]] | None,
    unsafe_events: Mapping[str, Mapping[str, Estimate]],
    plots: Sequence[str],
    places: Mapping[str, Mapping[str, int]] | None = None,
) -> str:
    """``emergences.md``: the paired near-emergence check, where the RSS-unsafe emergences
    happened (``places``, :func:`place_table`), the ego's response to them, the
    per-planner event plots."""
    lines = [f"# Emergences of study {title}", "", "From `events.csv` and `results.csv`.", ""]
    if pairs is not None:
        n, differ, same = pairs
        lines += [
            f"Paired check: {n} (density, seed) cells in which PF-SP's run had an RSS-unsafe "
            f"emergence within {NEAR_EMERGENCE_M:g} m of the ego; in {differ} of them the "
            "PF-SP and PF-OAPP rows differ in peak lateral deviation, yaw or steering."
            + (f" Identical: {', '.join(same)}." if same else ""),
            "",
        ]
    if places:
        used = [c for c in PLACES if c != "unknown" or any(v[c] for v in places.values())]
        lines += [
            "## Where the RSS-unsafe emergences happened",
            "",
            "The emerged vehicle's centre ahead of the ego's or behind it (along the road), "
            "its box overlapping the ego's sideways (in line) or beside it. Ahead, the ego is "
            "the rear car RSS asks to keep the distance, and its speed can make an emergence "
            "safe; behind, that is the other car's duty.",
            "",
            "| planner | " + " | ".join(used) + " | all |",
            "|---|" + "---|" * (len(used) + 1),
        ]
        for p, counts in places.items():
            cells = [str(counts[c]) for c in used]
            lines.append(f"| {p} | " + " | ".join(cells) + f" | {sum(counts.values())} |")
        lines.append("")
    lines += [
        "## The ego's response to each RSS-unsafe emergence (next 5 s)",
        "",
        f"Mean and {CONFIDENCE:.0%} t interval over the events.",
        "",
        "| planner | events | peak deceleration [m/s²] | largest [m/s²] | lateral deviation "
        "[m] | peak lateral acceleration [m/s²] |",
        "|---|---|---|---|---|---|",
    ]
    for p, est in unsafe_events.items():
        cells = [
            estimate_text(est["peak_decel_mps2"]),
            estimate_text(est["max_peak_decel_mps2"]),
            estimate_text(est["max_lat_dev_m"]),
            estimate_text(est["peak_lat_accel_mps2"]),
        ]
        lines.append("| " + " | ".join([p, str(est["max_peak_decel_mps2"].n), *cells]) + " |")
    lines.append("")
    for name in plots:
        lines.append(f"![{name}](plots/{name})")
    if plots:
        lines.append("")
    return "\n".join(lines)


EVENT_PLOTS = (
    ("max_lat_dev_m", "lateral deviation in the next 5 s [m]"),
    ("peak_decel_mps2", "peak deceleration in the next 5 s [m/s²]"),
)


def write_occlusion_report(out_dir: Path, rows: Sequence[Mapping[str, Any]], title: str) -> str:
    """Write ``occlusion.csv`` and, if the folder has ``events.csv``, ``emergences.md`` and
    ``plots/emergences_*.png``; return the ``summary.md`` section (from the rows alone)."""
    from oapp_sumo.config.files import atomic_write_bytes

    table = occlusion_table(rows)
    atomic_write_bytes(out_dir / "occlusion.csv", occlusion_csv(table).encode())
    labels = list(dict.fromkeys(r["planner"] for r in rows))
    has = set(labels)
    identical = (
        {p: identical_cells(rows, p, "pf-oapp") for p in labels if p != "pf-oapp"}
        if "pf-oapp" in has
        else None
    )
    paired: dict[str, dict[str, Estimate]] = {}
    if {"pf-sp", "pf-oapp"} <= has:
        paired["pf-sp − pf-oapp, both with an RSS-unsafe emergence"] = paired_differences(
            rows, "pf-sp", "pf-oapp", both_unsafe=True
        )
    if "pf-oapp" in has:
        for p in labels:
            if p.startswith("pf-oapp-anticipate"):
                paired[f"{p} − pf-oapp, all cells"] = paired_differences(
                    rows, p, "pf-oapp", both_unsafe=False
                )
    if (out_dir / "events.csv").is_file():
        events = read_events(out_dir / "events.csv")
        pairs = pairs_differ(rows, events) if {"pf-sp", "pf-oapp"} <= has else None
        plots = _event_plots(out_dir, rows, events, labels)
        text = emergences_markdown(
            title, pairs, unsafe_event_table(rows, events), plots, place_table(rows, events)
        )
        atomic_write_bytes(out_dir / "emergences.md", text.encode())
    return occlusion_markdown(table, identical, paired)


def _event_plots(
    out_dir: Path,
    rows: Sequence[Mapping[str, Any]],
    events: Sequence[Mapping[str, Any]],
    labels: Sequence[str],
) -> list[str]:
    from oapp_sumo.viz.study_plots import EventPoints, plot_events_per_planner

    planners = {r["run_id"]: r["planner"] for r in rows}
    plots = []
    (out_dir / "plots").mkdir(parents=True, exist_ok=True)
    for col, ylabel in EVENT_PLOTS:
        points = {}
        for p in labels:
            ev = [
                e
                for e in events
                if planners.get(e["run_id"]) == p
                and e.get("gap_m") is not None
                and e.get(col) is not None
            ]
            points[p] = EventPoints(
                x=np.array([float(e["gap_m"]) for e in ev]),
                y=np.array([float(e[col]) for e in ev]),
                flagged=np.array([bool(e["rss_violation"]) for e in ev], bool),
            )
        name = f"emergences_{col}.png"
        plot_events_per_planner(
            points,
            out_dir / "plots" / name,
            xlabel="bumper gap at emergence [m]",
            ylabel=ylabel,
            flag_label="RSS-unsafe at emergence",
        )
        plots.append(name)
    return plots
