"""Aggregation of a study's results: statistics per density × planner, summary.md, plots.

Per cell (target density × planner), over the runs with status ``ok``:

- every metric of :data:`METRICS`: mean and a 95 % confidence interval of the mean
  (Student's t with n - 1 degrees of freedom; none for n < 2). Missing values (e.g. no
  minimum TTC because SUMO saw no conflict) are left out, so n may differ per metric;
- ``collision_rate``: share of runs with at least one ego collision, Wilson score interval;
- ``emergence_per_veh_km``: emergence events per ego vehicle-km, the ratio of the cell's
  sums, with a t interval from the linearised (delta-method) variance of the ratio.

:func:`write_report` writes ``aggregate.csv`` (one row per cell and metric), ``summary.md``
and one PNG per metric in ``plots/`` (the metric against the target density, one line per
planner with its interval as a band, drawn by :mod:`oapp_sumo.viz.study_plots`), and the
occlusion section (:mod:`oapp_sumo.studies.density.occlusion`: per planner, the runs with
an RSS-unsafe emergence apart from those without; ``occlusion.csv``; emergence plots).
"""

from __future__ import annotations

import csv
import io
import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

CONFIDENCE = 0.95


@dataclass(frozen=True)
class MetricInfo:
    """A metric of the report: column, title and unit for tables and axes."""

    column: str
    title: str
    unit: str


METRICS: tuple[MetricInfo, ...] = (
    MetricInfo("collision_rate", "Runs with an ego collision", "-"),
    MetricInfo("emergence_per_veh_km", "Emergence events per ego vehicle-km", "1/km"),
    MetricInfo("max_lateral_deviation_m", "Maximum lateral deviation", "m"),
    MetricInfo("max_abs_yaw_deg", "Maximum absolute yaw relative to the road", "deg"),
    MetricInfo("max_abs_sideslip_deg", "Maximum absolute sideslip", "deg"),
    MetricInfo("max_abs_steer_deg", "Maximum absolute steering angle", "deg"),
    MetricInfo("min_speed_mps", "Minimum ego speed", "m/s"),
    MetricInfo("mean_speed_mps", "Mean ego speed", "m/s"),
    MetricInfo("min_ttc_s", "Minimum time-to-collision (SSM)", "s"),
    MetricInfo("rss_violation_s", "Time in RSS violation", "s"),
    MetricInfo("hard_braking_events", "Hard-braking events", "-"),
    MetricInfo("max_decel_mps2", "Peak deceleration", "m/s^2"),
    MetricInfo("unplanned_lane_departures", "Unplanned lane departures", "-"),
    MetricInfo("emergence_events", "Emergence events", "-"),
    MetricInfo("forced_lane_changes", "Forced two-lane changes", "-"),
    MetricInfo("cut_ins", "Cut-ins from behind an occluder", "-"),
    MetricInfo("density_realised_veh_per_km_lane", "Realised density (road)", "veh/km/lane"),
    MetricInfo("density_local_veh_per_km_lane", "Realised density (around the ego)", "veh/km/lane"),
)
SUMMARY_TABLE = (
    "density_realised_veh_per_km_lane",
    "collision_rate",
    "emergence_per_veh_km",
    "max_lateral_deviation_m",
    "max_abs_yaw_deg",
    "min_ttc_s",
    "hard_braking_events",
    "mean_speed_mps",
)
AGGREGATE_COLUMNS = (
    "density_veh_per_km_lane",
    "planner",
    "metric",
    "n",
    "mean",
    "ci_low",
    "ci_high",
)


@dataclass(frozen=True)
class Estimate:
    """A mean (or rate, or ratio) with its interval; NaN where undefined."""

    n: int
    mean: float
    low: float
    high: float


def _t_quantile(dof: int) -> float:
    from scipy.stats import t

    return float(t.ppf(0.5 + CONFIDENCE / 2, dof))


def mean_ci(values: Sequence[float]) -> Estimate:
    """Mean and two-sided t interval of the mean."""
    x = np.asarray([v for v in values if v is not None and math.isfinite(v)], float)
    n = len(x)
    if n == 0:
        return Estimate(0, math.nan, math.nan, math.nan)
    m = float(x.mean())
    if n < 2:
        return Estimate(n, m, math.nan, math.nan)
    half = _t_quantile(n - 1) * float(x.std(ddof=1)) / math.sqrt(n)
    return Estimate(n, m, m - half, m + half)


def wilson(successes: int, n: int) -> Estimate:
    """Share ``successes / n`` with the Wilson score interval."""
    if n == 0:
        return Estimate(0, math.nan, math.nan, math.nan)
    from scipy.stats import norm

    z = float(norm.ppf(0.5 + CONFIDENCE / 2))
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z / denom * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return Estimate(n, p, max(0.0, centre - half), min(1.0, centre + half))


def ratio_ci(numerators: Sequence[float], denominators: Sequence[float]) -> Estimate:
    """Ratio of sums with a t interval from the linearised variance (runs as clusters)."""
    pairs = [
        (float(a), float(b))
        for a, b in zip(numerators, denominators, strict=True)
        if a is not None and b is not None and math.isfinite(a) and math.isfinite(b)
    ]
    n = len(pairs)
    if n == 0:
        return Estimate(0, math.nan, math.nan, math.nan)
    num = np.array([p[0] for p in pairs])
    den = np.array([p[1] for p in pairs])
    total = float(den.sum())
    if total <= 0:
        return Estimate(n, math.nan, math.nan, math.nan)
    r = float(num.sum()) / total
    if n < 2:
        return Estimate(n, r, math.nan, math.nan)
    resid = num - r * den
    se = math.sqrt(n / (n - 1) * float(np.sum(resid**2))) / total
    half = _t_quantile(n - 1) * se
    return Estimate(n, r, max(0.0, r - half), r + half)


@dataclass(frozen=True)
class Cell:
    """The runs of one density × planner."""

    density: float
    planner: str
    runs: int
    ok: int
    estimates: dict[str, Estimate]


def _num(value: Any) -> float | None:
    if value is None or isinstance(value, str):
        return None
    return float(value)


def aggregate(rows: Sequence[Mapping[str, Any]]) -> list[Cell]:
    """Statistics per (density, planner), densities ascending, planners in order of rows."""
    planners: list[str] = []
    for r in rows:
        if r["planner"] not in planners:
            planners.append(r["planner"])
    densities = sorted({float(r["density_veh_per_km_lane"]) for r in rows})
    cells = []
    for k in densities:
        for p in planners:
            group = [
                r for r in rows if float(r["density_veh_per_km_lane"]) == k and r["planner"] == p
            ]
            if not group:
                continue
            ok = [r for r in group if r.get("status") == "ok"]
            est: dict[str, Estimate] = {}
            for m in METRICS:
                if m.column == "collision_rate":
                    hits = sum(1 for r in ok if (_num(r.get("collisions")) or 0) > 0)
                    est[m.column] = wilson(hits, len(ok))
                elif m.column == "emergence_per_veh_km":
                    est[m.column] = ratio_ci(
                        [_num(r.get("emergence_events")) for r in ok],
                        [_num(r.get("distance_km")) for r in ok],
                    )
                else:
                    est[m.column] = mean_ci([_num(r.get(m.column)) for r in ok])
            cells.append(Cell(k, p, len(group), len(ok), est))
    return cells


def _fmt(x: float) -> str:
    if not math.isfinite(x):
        return ""
    return repr(round(x, 12))


def aggregate_csv(cells: Sequence[Cell]) -> str:
    """``aggregate.csv``: one row per cell and metric."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(AGGREGATE_COLUMNS)
    for c in cells:
        w.writerow([c.density, c.planner, "runs_ok", c.ok, c.ok, "", ""])
        w.writerow([c.density, c.planner, "runs_failed", c.runs, c.runs - c.ok, "", ""])
        for m in METRICS:
            e = c.estimates[m.column]
            w.writerow(
                [c.density, c.planner, m.column, e.n, _fmt(e.mean), _fmt(e.low), _fmt(e.high)]
            )
    return buf.getvalue()


def estimate_text(e: Estimate, digits: int = 3) -> str:
    """``mean [low, high]`` to ``digits`` significant digits; "–" for no value."""
    if e.n == 0 or not math.isfinite(e.mean):
        return "–"
    text = f"{e.mean:.{digits}g}"
    if math.isfinite(e.low):
        text += f" [{e.low:.{digits}g}, {e.high:.{digits}g}]"
    return text


def summary_markdown(
    cells: Sequence[Cell], rows: Sequence[Mapping[str, Any]], title: str, plots: Sequence[str]
) -> str:
    """``summary.md``: the key metrics per cell, the failed runs and the plots."""
    by = {m.column: m for m in METRICS}
    failed = [r for r in rows if r.get("status") != "ok"]
    lines = [
        f"# Study {title}",
        "",
        f"{len(rows)} runs, {len(rows) - len(failed)} ok, {len(failed)} failed. "
        f"Mean and {CONFIDENCE:.0%} confidence interval per target density × planner "
        "(t interval of the mean; Wilson interval for the collision rate; emergence events "
        "per ego vehicle-km as a ratio of sums). Made by `oapp-sumo study --report` from "
        "`results.csv` alone.",
        "",
    ]
    head = ["density [veh/km/lane]", "planner", "runs ok"] + [
        f"{by[c].title} [{by[c].unit}]" for c in SUMMARY_TABLE
    ]
    lines.append("| " + " | ".join(head) + " |")
    lines.append("|" + "|".join("---" for _ in head) + "|")
    for c in cells:
        cols = [f"{c.density:g}", c.planner, f"{c.ok}/{c.runs}"]
        cols += [estimate_text(c.estimates[m]) for m in SUMMARY_TABLE]
        lines.append("| " + " | ".join(cols) + " |")
    lines += ["", "All metrics, per cell and with n, are in `aggregate.csv`.", ""]
    if failed:
        lines += ["## Failed runs", "", "| run | error |", "|---|---|"]
        for r in failed:
            err = str(r.get("error") or "").replace("|", "\\|")
            lines.append(f"| {r['run_id']} | {err} |")
        lines.append("")
    if plots:
        lines += ["## Plots", ""]
        for name in plots:
            lines.append(f"![{name}](plots/{name})")
        lines.append("")
    return "\n".join(lines)


def plot_metric(cells: Sequence[Cell], metric: MetricInfo, path: Path) -> None:
    """One PNG: the metric against the target density, a line and a band per planner."""
    from oapp_sumo.viz.study_plots import Curve, plot_curves

    curves = {}
    for p in dict.fromkeys(c.planner for c in cells):
        e = [(c.density, c.estimates[metric.column]) for c in cells if c.planner == p]
        curves[p] = Curve(
            x=np.array([k for k, _ in e]),
            mean=np.array([v.mean for _, v in e]),
            low=np.array([v.low for _, v in e]),
            high=np.array([v.high for _, v in e]),
        )
    plot_curves(
        curves,
        path,
        ylabel=f"{metric.title} [{metric.unit}]",
        title=f"{metric.title} (mean, {CONFIDENCE:.0%} interval)",
    )


def _plot_metrics(job: tuple[Sequence[Cell], Sequence[MetricInfo], Path]) -> None:
    """The plots of ``job[1]`` into the folder ``job[2]``."""
    cells, metrics, plots_dir = job
    for m in metrics:
        plot_metric(cells, m, plots_dir / f"{m.column}.png")


def _plot_all(cells: Sequence[Cell], plots_dir: Path) -> None:
    """Every metric's plot: half of them in a fork of this process where it can fork (with
    matplotlib imported here first, once), the same pixels as drawn in one process."""
    from oapp_sumo.exec.pool import forks_now, start_in_background

    half = len(METRICS) // 2
    if not forks_now():
        _plot_metrics((cells, METRICS, plots_dir))
        return
    from oapp_sumo.viz import study_plots  # noqa: F401  (for both processes)

    other = start_in_background(_plot_metrics, (cells, METRICS[half:], plots_dir))
    try:
        _plot_metrics((cells, METRICS[:half], plots_dir))
    except BaseException:
        other.kill()
        raise
    res = other.result()
    if not res.ok:  # drawn here then, where an error says why
        sys.stderr.write(f"plots: the second drawing process failed ({res.error}); drawn here\n")
        _plot_metrics((cells, METRICS[half:], plots_dir))


def write_report(out_dir: Path, rows: Sequence[Mapping[str, Any]], title: str) -> list[Cell]:
    """Write ``aggregate.csv``, ``summary.md``, ``safety.md`` and ``plots/*.png`` into
    ``out_dir``."""
    from oapp_sumo.config.files import atomic_write_bytes
    from oapp_sumo.studies.density.safety import write_safety

    cells = aggregate(rows)
    atomic_write_bytes(out_dir / "aggregate.csv", aggregate_csv(cells).encode())
    plots_dir = out_dir / "plots"
    plots_dir.mkdir(parents=True, exist_ok=True)
    _plot_all(cells, plots_dir)
    names = [f"{m.column}.png" for m in METRICS]
    from oapp_sumo.studies.density.occlusion import write_occlusion_report

    text = (
        summary_markdown(cells, rows, title, names)
        + "\n"
        + write_occlusion_report(out_dir, rows, title)
    )
    atomic_write_bytes(out_dir / "summary.md", text.encode())
    write_safety(out_dir, rows, title)
    return cells
