"""Studies with and without SUMO's sublane model: cost per simulated second and the forced
two-lane changes they make, on the same seeds in one invocation.

    python benchmarks/study_sublane.py                       # benchmarks/sublane-study.yaml
    python benchmarks/study_sublane.py --densities 40 --seeds 2 --json sublane.json

Every run of the study file is carried out twice, each time in a fresh process
(:func:`oapp_sumo.studies.density.run.execute_run`, one run at a time unless ``--workers 2``):
with ``lateral_resolution_m: 0.25`` (SUMO's sublane model, the behaviour before) and with
``null`` (the default: SUMO's default lane-change model with its continuous lane changes).
The two modes of a (density, seed) run one after the other, so that other work on the
machine hits both alike. Per run the child measures its wall and CPU time
(``time.process_time``) for the whole run and for SUMO's steps alone (a timer around
:meth:`SumoAdapter.step`, installed in the child only), and records every vehicle around the
ego at every controlled step (a callback), from which each forced two-lane change of
``lane_changes.json`` is measured:

- lateral speed: SUMO's lateral speed of the mover while it moves sideways (mean and peak);
- duration: from the command to the last step with a lateral speed above 0.1 m/s;
- lanes crossed: the road-frame lateral distance of the mover's box centre from the command
  to 1 s after the motion ends, in lane widths;
- cut-in gaps: bumper-to-bumper gap ahead of the ego when the cut-in starts and when the
  mover's centre enters the ego's lane;
- the reaction of the nearest human behind the mover in its target lane: its largest
  deceleration from the command to 2 s after the motion ends.

Prints three Markdown tables (cost; manoeuvres; the traffic and the ego: realised density,
the ego's mean speed, emergence events, collisions) and writes every number to ``--json``
(``--from-json`` prints the tables of such a file again). Not a test: the figures depend on
the machine; docs/performance.md records them with the command.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import tempfile
import time
from collections import defaultdict
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from oapp_sumo.exec.pool import run_tasks
from oapp_sumo.sim.callbacks import RunCallback
from oapp_sumo.sim.step import StepRecord
from oapp_sumo.studies.density.run import RUN_ENV
from oapp_sumo.studies.density.schema import load_study
from oapp_sumo.studies.density.specs import RunSpec, expand_runs

HERE = Path(__file__).resolve().parent
#: mode name -> lateral_resolution_m
MODES = {"sublane": 0.25, "default": None}
#: [m/s] a mover moves sideways while SUMO's lateral speed is above this
MOVING_LAT_SPEED_MPS = 0.1
#: [s] after the lateral motion ends: when the lanes crossed are read off ...
SETTLE_S = 1.0
#: [s] ... and until when the follower's reaction is looked for
REACT_S = 2.0


class AroundRecorder(RunCallback):
    """Every vehicle around the ego at every controlled step (road frame), and the ego."""

    def __init__(self) -> None:
        self.steps: list[tuple[Any, ...]] = []
        self.lane_centres_m: list[float] = []
        self.lane_width_m = 0.0

    def on_start(self, run: Any) -> None:
        self.lane_centres_m = [float(c) for c in run.road.lane_centers_y_m]
        self.lane_width_m = float(run.road.lane_width_m)

    def on_step(self, r: StepRecord) -> None:
        a = r.around
        self.steps.append(
            (
                r.time_s,
                r.s_m,
                r.d_m,
                float(r.ego_box[2]),
                a.ids,
                r.around_s_m.copy(),
                r.around_d_m.copy(),
                a.speed_mps.copy(),
                a.lat_speed_mps.copy(),
                a.length_m.copy(),
            )
        )


def _series(rec: AroundRecorder, vid: str, t0: float) -> dict[str, np.ndarray]:
    """The vehicle's (and the ego's) values from the step at ``t0`` on, while it is around."""
    cols: dict[str, list[float]] = defaultdict(list)
    for t, ego_s, ego_d, ego_len, ids, s, d, v, vlat, length in rec.steps:
        if t < t0 - 1e-9:
            continue
        if vid not in ids:
            break
        i = ids.index(vid)
        for key, value in (
            ("t", t),
            ("s", s[i]),
            ("d", d[i]),
            ("v", v[i]),
            ("vlat", vlat[i]),
            ("length", length[i]),
            ("ego_s", ego_s),
            ("ego_d", ego_d),
            ("ego_length", ego_len),
        ):
            cols[key].append(float(value))
    return {k: np.asarray(v) for k, v in cols.items()}


def _follower(rec: AroundRecorder, vid: str, t0: float, lane_d_m: float) -> str | None:
    """The nearest vehicle behind ``vid`` in the lane centred at ``lane_d_m`` at ``t0``."""
    for t, _, _, _, ids, s, d, *_ in rec.steps:
        if abs(t - t0) > 1e-9 or vid not in ids:
            continue
        i = ids.index(vid)
        half = 0.5 * rec.lane_width_m
        behind = [
            (s[i] - s[j], ids[j])
            for j in range(len(ids))
            if j != i and abs(d[j] - lane_d_m) < half and s[j] < s[i]
        ]
        return min(behind)[1] if behind else None
    return None


def measure(rec: AroundRecorder, event: dict[str, Any], step_s: float) -> dict[str, Any]:
    """The measured manoeuvre of one forced lane change (module docstring)."""
    out: dict[str, Any] = {k: event[k] for k in ("kind", "lateral_speed_mps", "time_s")}
    t0 = float(event["time_s"])
    x = _series(rec, event["vehicle"], t0)
    if len(x.get("t", ())) < 2:
        return out
    moving = np.abs(x["vlat"]) > MOVING_LAT_SPEED_MPS
    if not moving.any():
        out["lanes_crossed"] = 0.0
        return out
    last = int(np.flatnonzero(moving)[-1])
    t_end = x["t"][last]
    out["duration_s"] = round(t_end - t0, 6)
    out["lat_speed_mean_mps"] = float(np.mean(np.abs(x["vlat"][moving])))
    out["lat_speed_peak_mps"] = float(np.max(np.abs(x["vlat"][moving])))
    settled = np.flatnonzero(x["t"] >= t_end + SETTLE_S - 1e-9)
    if len(settled):
        out["lanes_crossed"] = float(abs(x["d"][settled[0]] - x["d"][0]) / rec.lane_width_m)
    if event["kind"] == "cut_in":
        gap = x["s"] - x["ego_s"] - 0.5 * (x["length"] + x["ego_length"])
        out["cut_in_gap_start_m"] = float(gap[0])
        inside = np.flatnonzero(np.abs(x["d"] - x["ego_d"]) < 0.5 * rec.lane_width_m)
        if len(inside):
            out["cut_in_gap_entry_m"] = float(gap[inside[0]])
    else:
        target_d = rec.lane_centres_m[int(event["to_lane"])]
        follower = _follower(rec, event["vehicle"], t0, target_d)
        if follower is not None:
            f = _series(rec, follower, t0)
            window = f["t"] <= t_end + REACT_S + 1e-9
            v = f["v"][window]
            if len(v) >= 2:
                out["follower_max_decel_mps2"] = float(max(0.0, -np.diff(v).min() / step_s))
    return out


def _timed_run(spec: RunSpec) -> dict[str, Any]:
    """One run in this (fresh) process: its row, its cost and its measured manoeuvres."""
    from oapp_sumo.sim.sumo_adapter import SumoAdapter
    from oapp_sumo.studies.density.run import execute_run

    sumo_cost = {"cpu_s": 0.0, "wall_s": 0.0, "steps": 0}
    step = SumoAdapter.step

    def timed_step(self: SumoAdapter) -> float:
        c0, w0 = time.process_time(), time.perf_counter()
        try:
            return step(self)
        finally:
            sumo_cost["cpu_s"] += time.process_time() - c0
            sumo_cost["wall_s"] += time.perf_counter() - w0
            sumo_cost["steps"] += 1

    SumoAdapter.step = timed_step  # type: ignore[method-assign]
    rec = AroundRecorder()
    c0, w0 = time.process_time(), time.perf_counter()
    row = execute_run(spec, extra_callbacks=[rec])
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    if row.get("status") != "ok":
        raise RuntimeError(f"{spec.run_id}: {row.get('error')}")
    changes = json.loads((spec.out_dir / "lane_changes.json").read_text("utf-8"))
    manoeuvres = [measure(rec, ev, spec.study.step_length_s) for ev in changes["events"]]
    return {
        "run_id": spec.run_id,
        "density": spec.density_veh_per_km_lane,
        "seed_index": spec.seed_index,
        "lateral_resolution_m": spec.study.lateral_resolution_m,
        "sim_time_s": row["sim_time_s"],
        "steps": sumo_cost["steps"],
        "cpu_s": cpu,
        "wall_s": wall,
        "sumo_cpu_s": sumo_cost["cpu_s"],
        "sumo_wall_s": sumo_cost["wall_s"],
        "forced_lane_changes": row["forced_lane_changes"],
        "cut_ins": row["cut_ins"],
        "cut_ins_unavailable": row["cut_ins_unavailable"],
        "density_realised_veh_per_km_lane": row["density_realised_veh_per_km_lane"],
        "mean_speed_mps": row["mean_speed_mps"],
        "emergence_events": row["emergence_events"],
        "collisions": row["collisions"],
        "end_reason": row["end_reason"],
        "manoeuvres": manoeuvres,
    }


def _mean(values: list[float], fmt: str = ".2f") -> str:
    values = [v for v in values if v is not None]
    if not values:
        return "–"
    if len(values) == 1:
        return format(values[0], fmt)
    return f"{statistics.fmean(values):{fmt}} ± {statistics.stdev(values):{fmt}}"


def _cost_table(results: list[dict[str, Any]], densities: list[float]) -> list[str]:
    lines = [
        "| density [veh/km/lane] | mode | runs | wall / sim. s | CPU / sim. s | "
        "SUMO step CPU [ms] | rest CPU / step [ms] | CPU speed-up |",
        "|---:|---|---:|---:|---:|---:|---:|---:|",
    ]
    for k in densities:
        per_mode = {}
        for mode, lat in MODES.items():
            rs = [r for r in results if r["density"] == k and r["lateral_resolution_m"] == lat]
            sim = sum(r["sim_time_s"] for r in rs)
            steps = sum(r["steps"] for r in rs)
            cpu, wall = sum(r["cpu_s"] for r in rs), sum(r["wall_s"] for r in rs)
            sumo = sum(r["sumo_cpu_s"] for r in rs)
            per_mode[mode] = (len(rs), wall / sim, cpu / sim, 1e3 * sumo / steps,
                              1e3 * (cpu - sumo) / steps)  # fmt: skip
        for mode, (n, w, c, s, rest) in per_mode.items():
            speed_up = per_mode["sublane"][2] / c
            lines.append(
                f"| {k:g} | {mode} | {n} | {w:.3f} | {c:.3f} | {s:.2f} | {rest:.2f} | "
                f"{speed_up:.2f}× |"
            )
    return lines


def _manoeuvre_table(results: list[dict[str, Any]], densities: list[float]) -> list[str]:
    lines = [
        "| density | mode | changes (cut-ins) | cut-ins unavailable | drawn v_lat [m/s] | "
        "SUMO v_lat mean [m/s] | peak [m/s] | duration [s] | lanes crossed | "
        "cut-in gap start [m] | at entry [m] | follower max decel [m/s²] |",
        "|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for k in densities:
        for mode, lat in MODES.items():
            rs = [r for r in results if r["density"] == k and r["lateral_resolution_m"] == lat]
            ms = [m for r in rs for m in r["manoeuvres"]]

            def col(key: str, ms: list[dict[str, Any]] = ms) -> list[float]:
                return [m[key] for m in ms if m.get(key) is not None]

            lines.append(
                f"| {k:g} | {mode} | {sum(r['forced_lane_changes'] for r in rs)} "
                f"({sum(r['cut_ins'] for r in rs)}) | "
                f"{sum(r['cut_ins_unavailable'] for r in rs)} | "
                f"{_mean(col('lateral_speed_mps'))} | {_mean(col('lat_speed_mean_mps'))} | "
                f"{_mean(col('lat_speed_peak_mps'))} | {_mean(col('duration_s'))} | "
                f"{_mean(col('lanes_crossed'))} | {_mean(col('cut_in_gap_start_m'), '.1f')} | "
                f"{_mean(col('cut_in_gap_entry_m'), '.1f')} | "
                f"{_mean(col('follower_max_decel_mps2'))} |"
            )
    return lines


def _traffic_table(results: list[dict[str, Any]], densities: list[float]) -> list[str]:
    lines = [
        "| density | mode | realised density [veh/km/lane] | ego mean speed [m/s] | "
        "emergence events per run | ego collisions |",
        "|---:|---|---:|---:|---:|---:|",
    ]
    for k in densities:
        for mode, lat in MODES.items():
            rs = [r for r in results if r["density"] == k and r["lateral_resolution_m"] == lat]
            lines.append(
                f"| {k:g} | {mode} | {_mean([r['density_realised_veh_per_km_lane'] for r in rs])}"
                f" | {_mean([r['mean_speed_mps'] for r in rs])} | "
                f"{_mean([float(r['emergence_events']) for r in rs], '.1f')} | "
                f"{sum(r['collisions'] for r in rs)} |"
            )
    return lines


def _print(header: str, results: list[dict[str, Any]], densities: list[float]) -> None:
    print(header)
    for table in (_cost_table, _manoeuvre_table, _traffic_table):
        print()
        print("\n".join(table(results, densities)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", type=Path, default=HERE / "sublane-study.yaml")
    ap.add_argument("--densities", type=float, nargs="+", help="a subset of the study's")
    ap.add_argument("--seeds", type=int, help="seeds per density (default: the study's)")
    ap.add_argument("--workers", type=int, default=1, choices=(1, 2))
    ap.add_argument("--json", type=Path, help="write every number here")
    ap.add_argument("--from-json", type=Path, help="only print the tables of an earlier --json")
    args = ap.parse_args()
    if args.from_json:
        saved = json.loads(args.from_json.read_text("utf-8"))
        runs = saved["runs"]
        _print(saved["header"], runs, sorted({r["density"] for r in runs}))
        return
    st = load_study(args.study)
    if args.densities:
        st = replace(st, densities_veh_per_km_lane=tuple(args.densities))
    if args.seeds:
        st = replace(st, seeds=args.seeds)
    densities = list(st.densities_veh_per_km_lane)
    load0 = os.getloadavg()
    w0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="oapp-sublane-") as tmp:
        specs: list[RunSpec] = []
        by_mode = {
            mode: expand_runs(replace(st, lateral_resolution_m=lat), Path(tmp) / mode)
            for mode, lat in MODES.items()
        }
        for pair in zip(*by_mode.values(), strict=True):  # the modes of a run side by side
            specs.extend(pair)
        results = []
        for res in run_tasks(_timed_run, specs, workers=args.workers, env=RUN_ENV):
            if not res.ok:
                sys.exit(f"a run failed: {res.error}")
            results.append(res.value)
    results.sort(key=lambda r: (r["density"], r["seed_index"], r["lateral_resolution_m"] or 0))
    machine = (
        f"{os.cpu_count()} cores ({platform.processor() or platform.machine()}), "
        f"Python {platform.python_version()}, load average {load0[0]:.2f} before, "
        f"{os.getloadavg()[0]:.2f} after, {time.perf_counter() - w0:.0f} s wall"
    )
    header = (
        f"study {st.name}: {len(densities)} densities x {st.seeds} seeds x 2 modes, "
        f"{args.workers} worker(s); {machine}"
    )
    _print(header, results, densities)
    if args.json:
        args.json.write_text(
            json.dumps({"header": header, "runs": results}, indent=1) + "\n", encoding="utf-8"
        )


if __name__ == "__main__":
    main()
