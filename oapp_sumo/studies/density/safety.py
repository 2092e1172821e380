"""A study's safety figures per planner (``safety.md``, ``plots/min_ttc_hist.png``).

Over the runs with status ``ok`` of each planner, all densities together (and the collisions
per density too):

- **collisions**: runs with at least one ego collision, ``k / N``, with the exact two-sided
  95 % Clopper-Pearson interval's upper end (:func:`clopper_pearson_upper`);
- **at-fault collisions**: the same for runs with a collision RSS blames on the ego
  (``collisions_at_fault``, :mod:`oapp_sumo.core.blame`), and the blame labels counted;
- **RSS violation per hour driven**: ``3600 * sum(rss_violation_s) / sum(measured_s)``
  [s/h], for every pair (the followers behind the ego included) and for the vehicles ahead
  only (``rss_violation_ahead_s``, the ego's own duty);
- **minimum TTC**: each run's smallest SSM time-to-collision; quantiles over the runs that
  had a conflict and a histogram;
- **unplanned lane departures**: the ego's centre crossing a lane line, summed, and the runs
  with at least one.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

CONFIDENCE = 0.95
#: the quantiles of the minimum TTC reported
TTC_QUANTILES = (0.0, 0.05, 0.25, 0.5, 0.75, 0.95)
#: [s] minimum-TTC thresholds of the table (runs below each)
TTC_THRESHOLDS_S = (0.5, 1.0, 1.5, 3.0)
#: [s] the histogram's bins
TTC_BINS_S = tuple(np.arange(0.0, 10.25, 0.25))


def clopper_pearson_upper(k: int, n: int, confidence: float = CONFIDENCE) -> float:
    """Upper end of the exact (Clopper-Pearson) two-sided ``confidence`` interval of a share
    ``k / n``: the ``p`` with ``P(X <= k | n, p) = (1 - confidence) / 2``, that is the
    ``1 - alpha/2`` quantile of Beta(k + 1, n - k); 1 for ``k = n``, and for ``k = 0`` exactly
    ``1 - (alpha/2)^(1/n)``. NaN for ``n = 0``."""
    if n < 0 or not 0 <= k <= n:
        raise ValueError(f"clopper_pearson_upper needs 0 <= k <= n, got k={k}, n={n}")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    if n == 0:
        return math.nan
    if k == n:
        return 1.0
    tail = (1.0 - confidence) / 2.0
    if k == 0:
        return 1.0 - tail ** (1.0 / n)
    from scipy.stats import beta

    return float(beta.ppf(1.0 - tail, k + 1, n - k))


def runs_needed(bound: float, confidence: float = CONFIDENCE) -> int:
    """The fewest runs without an event whose Clopper-Pearson upper end is at most ``bound``."""
    tail = (1.0 - confidence) / 2.0
    n = max(1, math.ceil(math.log(tail) / math.log(1.0 - bound)))
    while clopper_pearson_upper(0, n, confidence) > bound:
        n += 1
    while n > 1 and clopper_pearson_upper(0, n - 1, confidence) <= bound:
        n -= 1
    return n


@dataclass
class PlannerSafety:
    """The safety figures of one planner (see the module)."""

    planner: str
    runs: int = 0
    failed: int = 0
    hours: float = 0.0
    km: float = 0.0
    runs_with_collision: int = 0
    collisions: int = 0
    runs_at_fault: int = 0
    collisions_at_fault: int = 0
    blame: dict[str, int] = field(default_factory=dict)
    rss_violation_s: float = 0.0
    rss_violation_ahead_s: float | None = 0.0
    min_ttc_s: list[float] = field(default_factory=list)
    no_conflict_runs: int = 0
    lane_departures: int = 0
    runs_with_lane_departure: int = 0
    cut_ins: int = 0
    emergences: int = 0
    by_density: dict[float, tuple[int, int, int]] = field(default_factory=dict)

    def per_hour(self, seconds: float | None) -> float | None:
        return None if seconds is None or self.hours <= 0 else seconds / self.hours

    def ttc_quantiles(self) -> list[float]:
        if not self.min_ttc_s:
            return [math.nan] * len(TTC_QUANTILES)
        return [float(q) for q in np.quantile(self.min_ttc_s, TTC_QUANTILES)]


def _num(value: Any) -> float | None:
    if value is None or isinstance(value, str):
        return None
    return float(value)


def _blame(value: Any) -> dict[str, int]:
    if isinstance(value, str):
        value = json.loads(value) if value else {}
    return dict(value or {})


def safety_figures(rows: Sequence[Mapping[str, Any]]) -> list[PlannerSafety]:
    """The figures per planner, in the order the rows name them."""
    out: dict[str, PlannerSafety] = {}
    for r in rows:
        p = out.setdefault(r["planner"], PlannerSafety(r["planner"]))
        if r.get("status") != "ok":
            p.failed += 1
            continue
        p.runs += 1
        p.hours += (_num(r.get("measured_s")) or 0.0) / 3600.0
        p.km += _num(r.get("distance_km")) or 0.0
        collisions = int(_num(r.get("collisions")) or 0)
        at_fault = int(_num(r.get("collisions_at_fault")) or 0)
        p.collisions += collisions
        p.runs_with_collision += collisions > 0
        p.collisions_at_fault += at_fault
        p.runs_at_fault += at_fault > 0
        for label, count in _blame(r.get("collision_blame")).items():
            p.blame[label] = p.blame.get(label, 0) + int(count)
        k = float(r["density_veh_per_km_lane"])
        n, c, f = p.by_density.get(k, (0, 0, 0))
        p.by_density[k] = (n + 1, c + (collisions > 0), f + (at_fault > 0))
        p.rss_violation_s += _num(r.get("rss_violation_s")) or 0.0
        ahead = _num(r.get("rss_violation_ahead_s"))
        if ahead is None or p.rss_violation_ahead_s is None:
            p.rss_violation_ahead_s = None
        else:
            p.rss_violation_ahead_s += ahead
        ttc = _num(r.get("min_ttc_s"))
        if ttc is None:
            p.no_conflict_runs += 1
        else:
            p.min_ttc_s.append(ttc)
        departures = int(_num(r.get("unplanned_lane_departures")) or 0)
        p.lane_departures += departures
        p.runs_with_lane_departure += departures > 0
        p.cut_ins += int(_num(r.get("cut_ins")) or 0)
        p.emergences += int(_num(r.get("emergence_events")) or 0)
    return list(out.values())


def _share(k: int, n: int) -> str:
    if n == 0:
        return "–"
    return f"{k}/{n} ({100 * k / n:.1f} %, ≤ {100 * clopper_pearson_upper(k, n):.2f} %)"


def _f(x: float | None, digits: int = 1) -> str:
    return "–" if x is None or not math.isfinite(x) else f"{x:.{digits}f}"


def safety_markdown(figs: Sequence[PlannerSafety], title: str, plot: str | None) -> str:
    """``safety.md``: the figures as tables."""
    lines = [
        f"# Safety: {title}",
        "",
        "Runs with status `ok`, all densities. `k/N (share, ≤ upper)`: the upper end of the "
        f"exact {CONFIDENCE:.0%} Clopper-Pearson interval.",
        "",
        "| planner | runs | hours | km | runs with a collision | runs with an at-fault "
        "collision | collisions (at fault) | RSS violation [s/h] | of it ahead [s/h] | "
        "unplanned lane departures (runs) | cut-ins | emergences |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for p in figs:
        lines.append(
            f"| {p.planner} | {p.runs} | {p.hours:.2f} | {p.km:.1f} | "
            f"{_share(p.runs_with_collision, p.runs)} | {_share(p.runs_at_fault, p.runs)} | "
            f"{p.collisions} ({p.collisions_at_fault}) | {_f(p.per_hour(p.rss_violation_s))} | "
            f"{_f(p.per_hour(p.rss_violation_ahead_s))} | "
            f"{p.lane_departures} ({p.runs_with_lane_departure}) | {p.cut_ins} | "
            f"{p.emergences} |"
        )
    failed = sum(p.failed for p in figs)
    if failed:
        lines += ["", f"Runs failed (not counted): {failed}."]
    lines += [
        "",
        "## Collisions per density",
        "",
        "| planner | density [veh/km/lane] | "
        "runs with a collision | runs with an at-fault collision |",
        "|---|---|---|---|",
    ]
    for p in figs:
        for k, (n, c, f) in sorted(p.by_density.items()):
            lines.append(f"| {p.planner} | {k:g} | {_share(c, n)} | {_share(f, n)} |")
    lines += [
        "",
        "## RSS blame of the collisions",
        "",
        "| planner | blame | collisions |",
        "|---|---|---|",
    ]
    for p in figs:
        for label, count in sorted(p.blame.items()):
            lines.append(f"| {p.planner} | `{label}` | {count} |")
    q_head = " | ".join(f"q{round(100 * q)}" for q in TTC_QUANTILES)
    t_head = " | ".join(f"< {t:g} s" for t in TTC_THRESHOLDS_S)
    lines += [
        "",
        "## Minimum time-to-collision (SSM) per run [s]",
        "",
        "Runs without any conflict SSM measured are left out of the quantiles (`none`).",
        "",
        f"| planner | runs | none | {q_head} | {t_head} |",
        "|---|---|---|" + "---|" * (len(TTC_QUANTILES) + len(TTC_THRESHOLDS_S)),
    ]
    for p in figs:
        qs = " | ".join(_f(q, 2) for q in p.ttc_quantiles())
        below = " | ".join(str(sum(v < t for v in p.min_ttc_s)) for t in TTC_THRESHOLDS_S)
        lines.append(
            f"| {p.planner} | {len(p.min_ttc_s)} | {p.no_conflict_runs} | {qs} | {below} |"
        )
    if plot:
        lines += ["", f"![minimum TTC](plots/{plot})"]
    return "\n".join(lines) + "\n"


def write_safety(
    out_dir: Path, rows: Sequence[Mapping[str, Any]], title: str
) -> list[PlannerSafety]:
    """Write ``safety.md`` and ``plots/min_ttc_hist.png`` into ``out_dir``."""
    from oapp_sumo.config.files import atomic_write_bytes
    from oapp_sumo.viz.study_plots import plot_histograms

    figs = safety_figures(rows)
    name = "min_ttc_hist.png"
    (out_dir / "plots").mkdir(parents=True, exist_ok=True)
    plot_histograms(
        {p.planner: p.min_ttc_s for p in figs},
        out_dir / "plots" / name,
        bins=TTC_BINS_S,
        xlabel="minimum time-to-collision of a run (SSM) [s]",
        title=f"{title}: minimum TTC per run (runs with a conflict; last bin: ≥ 10 s)",
    )
    atomic_write_bytes(out_dir / "safety.md", safety_markdown(figs, title, name).encode())
    return figs
