"""The benchmarks of ``python -m benchmarks``: each returns a JSON-able dict and a Markdown table.

Not tests: the figures depend on the machine. Every figure is a median (and a 95th
percentile where a distribution is timed) with the CPU time beside the wall time, because
the machine may be shared; ratios are measured in one invocation, alternating the two sides.
docs/performance.md records the results with the command that produced them.
"""

from __future__ import annotations

import dataclasses
import math
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
import timeit
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
#: the children of the pool import benchmarks.suite: the checkout goes first on their path
CHILD_ENV = {"PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}


def _stats_ms(values_s: list[float] | np.ndarray) -> dict[str, float]:
    a = np.asarray(values_s, dtype=float) * 1e3
    if not a.size:
        return {"median_ms": math.nan, "p95_ms": math.nan}
    return {"median_ms": float(np.median(a)), "p95_ms": float(np.percentile(a, 95))}


def _children_cpu_s() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


# --------------------------------------------------------------------- step breakdown
def step_breakdown(quick: bool) -> tuple[dict[str, Any], str]:
    """Median and p95 of each phase of a controlled step: one density-study run (PF-OAPP,
    40 veh/km/lane, seed 0; --quick: the study's quick variant at its densest)."""
    from benchmarks.children import timed_study_run
    from oapp_sumo.exec.pool import run_one
    from oapp_sumo.studies.density.schema import load_study

    study_file = ROOT / "scenarios/density-study.yaml"
    st = load_study(study_file, quick=quick)
    density = max(st.densities_veh_per_km_lane)
    res = run_one(timed_study_run, (str(study_file), quick, density, "pf-oapp"), env=CHILD_ENV)
    rows = []
    phases = {}
    for name in res["phases"]:
        w = _stats_ms(res["wall"][name])
        c = _stats_ms(res["cpu"][name])
        phases[name] = {"wall": w, "cpu": c}
        rows.append(
            f"| {name} | {w['median_ms']:.3f} | {w['p95_ms']:.3f} | "
            f"{c['median_ms']:.3f} | {c['p95_ms']:.3f} |"
        )
    totals = {}
    for key, label in (
        ("ego", "ego pipeline (all but SUMO's step)"),
        ("ego_own", "ego pipeline without the study's actors"),
    ):
        w = _stats_ms(res[f"{key}_wall"])
        c = _stats_ms(res[f"{key}_cpu"])
        totals[key] = {"wall": w, "cpu": c}
        rows.append(
            f"| **{label}** | {w['median_ms']:.3f} | {w['p95_ms']:.3f} | "
            f"{c['median_ms']:.3f} | {c['p95_ms']:.3f} |"
        )
    in_range = res["in_range"]
    data = {
        "study": st.name,
        "density_veh_per_km_lane": density,
        "planner": "pf-oapp",
        "steps": len(in_range),
        "vehicles_in_range_median": float(np.median(in_range)) if in_range else None,
        "vehicles_in_range_max": int(max(in_range)) if in_range else None,
        "phases": phases,
        "totals": totals,
    }
    head = (
        f"{st.name}, {density:g} veh/km/lane, PF-OAPP: {len(in_range)} controlled steps of "
        f"{st.step_length_s} s, vehicles in range median {data['vehicles_in_range_median']}\n\n"
        "| phase | wall median [ms] | wall p95 [ms] | CPU median [ms] | CPU p95 [ms] |\n"
        "|---|---:|---:|---:|---:|\n"
    )
    return data, head + "\n".join(rows)


# ---------------------------------------------------------- co-simulation vs pure SUMO
def cosim_vs_sumo(quick: bool) -> tuple[dict[str, Any], str]:
    """Per-step time of our co-simulation over pure SUMO, on the same user configuration
    (a generated straight four-lane freeway full of traffic, 0.1 s steps), at several
    vehicle counts; the two alternate in one invocation, each in a fresh process."""
    from benchmarks.children import cosim_steps, pure_sumo_steps, write_freeway
    from oapp_sumo.exec.pool import run_one

    sizes = [100] if quick else [100, 300, 750, 1500]
    repeats = 1 if quick else 2
    steps, skip = (40, 10) if quick else (300, 30)
    out: dict[str, Any] = {"sizes": {}, "steps": steps, "skipped_start_steps": skip}
    rows = []
    with tempfile.TemporaryDirectory(prefix="oapp-bench-cosim-") as tmp:
        for n in sizes:
            cfg = write_freeway(Path(tmp) / f"n{n}", n)
            pure, ours, loads = [], [], []
            for _ in range(repeats):
                loads.append(os.getloadavg()[0])
                pure.append(run_one(pure_sumo_steps, (str(cfg), steps, skip), env=CHILD_ENV))
                ours.append(
                    run_one(
                        cosim_steps,
                        (str(cfg), steps, skip, str(Path(tmp) / f"run{n}")),
                        env=CHILD_ENV,
                    )
                )
            entry: dict[str, Any] = {"load_average": loads}
            for clock in ("wall", "cpu"):
                p = statistics.median([statistics.median(r[clock]) for r in pure])
                o = statistics.median([statistics.median(r[clock]) for r in ours])
                entry[clock] = {"pure_sumo_ms": 1e3 * p, "cosim_ms": 1e3 * o, "ratio": o / p}
            entry["vehicles"] = statistics.median([r["vehicles"] for r in ours])
            entry["in_range"] = statistics.median([r["in_range"] for r in ours])
            entry["ego_ms_cpu"] = statistics.median([r["ego_cpu_ms"] for r in ours])
            out["sizes"][str(n)] = entry
            w, c = entry["wall"], entry["cpu"]
            rows.append(
                f"| {n} | {entry['vehicles']:.0f} | {entry['in_range']:.0f} | "
                f"{w['pure_sumo_ms']:.2f} | {w['cosim_ms']:.2f} | {w['ratio']:.3f} | "
                f"{c['pure_sumo_ms']:.2f} | {c['cosim_ms']:.2f} | {c['ratio']:.3f} | "
                f"{entry['ego_ms_cpu']:.3f} |"
            )
    head = (
        f"median per step over {steps} steps (the first {skip} skipped), {repeats} "
        "alternating pair(s) per size\n\n"
        "| vehicles asked | in the net | in range | pure SUMO wall [ms] | co-sim wall [ms] | "
        "ratio wall | pure SUMO CPU [ms] | co-sim CPU [ms] | ratio CPU | ego CPU [ms] |\n"
        "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n"
    )
    return out, head + "\n".join(rows)


# ------------------------------------------------- the ego in dense traffic (~150 in range)
#: the dense freeway: lanes, lane density [veh/km/lane], vehicles (about 150 in 200 m) and
#: their departure speed [m/s] (at 20 m/s SUMO would not insert them 21 m apart)
DENSE_LANES, DENSE_DENSITY, DENSE_VEHICLES, DENSE_SPEED_MPS = 8, 48.0, 770, 10.0


def step_breakdown_dense(quick: bool) -> tuple[dict[str, Any], str]:
    """The ego pipeline with about 150 vehicles in the sensor's 200 m range: a user's
    configuration (benchmarks.children.write_freeway: 8 lanes at 48 veh/km/lane, 2 km, all
    departing at 10 m/s, 0.1 s steps) under ``oapp-sumo run --ego ego`` (PF-OAPP); median
    and p95 CPU time per phase of the controlled steps (--quick: fewer steps)."""
    from benchmarks.children import cosim_steps, write_freeway
    from oapp_sumo.exec.pool import run_one

    steps, skip = (20, 5) if quick else (200, 20)
    with tempfile.TemporaryDirectory(prefix="oapp-bench-dense-") as tmp:
        cfg = write_freeway(
            Path(tmp) / "dense", DENSE_VEHICLES, DENSE_LANES, DENSE_DENSITY, DENSE_SPEED_MPS
        )
        res = run_one(cosim_steps, (str(cfg), steps, skip, str(Path(tmp) / "run")), env=CHILD_ENV)
    rows = []
    phases = {}
    for name, cpu in res["phases_cpu"].items():
        c = _stats_ms(cpu)
        phases[name] = {"cpu": c}
        rows.append(f"| {name} | {c['median_ms']:.3f} | {c['p95_ms']:.3f} |")
    ego = _stats_ms(res["ego_cpu"])
    rows.append(
        f"| **ego pipeline (all but SUMO's step)** | {ego['median_ms']:.3f} | {ego['p95_ms']:.3f} |"
    )
    data = {
        "lanes": DENSE_LANES,
        "density_veh_per_km_lane": DENSE_DENSITY,
        "vehicles": res["vehicles"],
        "steps": steps,
        "skipped_start_steps": skip,
        "vehicles_in_subscription_median": res["in_range"],
        "vehicles_in_sensor_range_median": res["in_sensor_range"],
        "phases": phases,
        "ego_cpu": ego,
    }
    head = (
        f"{DENSE_LANES} lanes at {DENSE_DENSITY:g} veh/km/lane, {res['vehicles']} vehicles, "
        f"PF-OAPP: {steps} controlled steps of 0.1 s after {skip}; vehicles in the 200 m "
        f"sensor range median {res['in_sensor_range']:g} ({res['in_range']:g} in the "
        "context subscription)\n\n"
        "| phase | CPU median [ms] | CPU p95 [ms] |\n|---|---:|---:|\n"
    )
    return data, head + "\n".join(rows)


def _split_by_kernels(phases_cpu: dict[str, list[float]], compiled: list[bool]) -> dict:
    """Median CPU [ms] of each phase, and of the ego's own pipeline (all but SUMO's step and
    the study's actors), over the steps with the kernels and those with the references."""
    on = np.asarray(compiled, dtype=bool)
    out: dict[str, dict[str, float]] = {}
    own = [p for p in phases_cpu if p not in ("sumo_step", "actors")]
    series = {**phases_cpu, "ego pipeline (own)": np.sum([phases_cpu[p] for p in own], axis=0)}
    for name, values in series.items():
        v = np.asarray(values) * 1e3
        ref, ker = float(np.median(v[~on])), float(np.median(v[on]))
        out[name] = {
            "reference_ms": ref,
            "kernels_ms": ker,
            "ratio": ker / ref if ref > 0 else math.nan,
            "reference_p95_ms": float(np.percentile(v[~on], 95)),
            "kernels_p95_ms": float(np.percentile(v[on], 95)),
        }
    return out


def kernels_ab(quick: bool) -> tuple[dict[str, Any], str]:
    """The compiled kernels against their Python references in the same run: every other
    controlled step runs on the references (the same floats, so the same run), and each
    phase's CPU median is taken over either set of steps. Two runs: the density study at
    40 veh/km/lane (as step_breakdown) and the dense freeway (as step_breakdown_dense)."""
    from benchmarks.children import cosim_steps, timed_study_run, write_freeway
    from oapp_sumo.exec.pool import run_one
    from oapp_sumo.studies.density.schema import load_study

    study_file = ROOT / "scenarios/density-study.yaml"
    st = load_study(study_file, quick=quick)
    density = max(st.densities_veh_per_km_lane)
    study = run_one(
        timed_study_run, (str(study_file), quick, density, "pf-oapp", True), env=CHILD_ENV
    )
    steps, skip = (20, 5) if quick else (200, 20)
    with tempfile.TemporaryDirectory(prefix="oapp-bench-kernels-") as tmp:
        cfg = write_freeway(
            Path(tmp) / "dense", DENSE_VEHICLES, DENSE_LANES, DENSE_DENSITY, DENSE_SPEED_MPS
        )
        dense = run_one(
            cosim_steps, (str(cfg), steps, skip, str(Path(tmp) / "run"), True), env=CHILD_ENV
        )
    data = {
        "study": _split_by_kernels(study["cpu"], study["compiled"]),
        "dense": _split_by_kernels(dense["phases_cpu"], dense["compiled"]),
        "study_steps": len(study["compiled"]),
        "dense_steps": len(dense["compiled"]),
        "dense_in_sensor_range_median": dense["in_sensor_range"],
    }
    rows = []
    for name in data["study"]:
        a, b = data["study"][name], data["dense"][name]
        label = f"**{name}**" if name.startswith("ego") else name
        rows.append(
            f"| {label} | {a['reference_ms']:.3f} | {a['kernels_ms']:.3f} | {a['ratio']:.2f} | "
            f"{b['reference_ms']:.3f} | {b['kernels_ms']:.3f} | {b['ratio']:.2f} |"
        )
    a, b = data["study"]["ego pipeline (own)"], data["dense"]["ego pipeline (own)"]
    rows.append(
        f"| ego pipeline (own), p95 | {a['reference_p95_ms']:.3f} | {a['kernels_p95_ms']:.3f} | "
        f"{a['kernels_p95_ms'] / a['reference_p95_ms']:.2f} | {b['reference_p95_ms']:.3f} | "
        f"{b['kernels_p95_ms']:.3f} | {b['kernels_p95_ms'] / b['reference_p95_ms']:.2f} |"
    )
    head = (
        f"CPU medians [ms] over alternate steps of one run: {st.name} at {density:g} "
        f"veh/km/lane ({data['study_steps']} steps), and the dense freeway "
        f"({data['dense_steps']} steps, {dense['in_sensor_range']:g} vehicles in the sensor's "
        "range)\n\n"
        "| phase | study: references | kernels | ratio | dense: references | kernels | ratio |\n"
        "|---|---:|---:|---:|---:|---:|---:|\n"
    )
    return data, head + "\n".join(rows)


# --------------------------------------------------------------- occlusion, perception
def _boxes_on_road(n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` cars in four 3.5 m lanes within 250 m of the sensor at (0, 0), not touching."""
    per_lane = math.ceil(n / 4)
    span = max(500.0, per_lane * 8.0)
    boxes = []
    for lane in range(4):
        x = np.sort(rng.choice(np.arange(-span / 2, span / 2, 8.0), per_lane, replace=False))
        y = (lane - 1.5) * 3.5 + rng.normal(0.0, 0.2, per_lane)
        boxes.append(
            np.column_stack(
                [
                    x,
                    y,
                    np.full(per_lane, 4.5),
                    np.full(per_lane, 1.8),
                    rng.normal(0.0, 0.02, per_lane),
                ]
            )
        )
    b = np.concatenate(boxes)[:n]
    far = np.hypot(b[:, 0], b[:, 1]) > 1.0  # none on the sensor
    return b[far]


def occlusion_scaling(quick: bool) -> tuple[dict[str, Any], str]:
    """compute_occlusion and Perception.update per call at 10, 50, 200, 500 boxes (best of
    several repeats of many calls, wall and CPU)."""
    from oapp_sumo.core.occlusion import SensorParams, compute_occlusion
    from oapp_sumo.core.perception import Perception, PerceptionParams

    rng = np.random.default_rng(0)
    sensor = np.array([0.0, 0.0])
    out: dict[str, Any] = {"boxes": {}}
    rows = []
    for n in (10, 50, 200, 500):
        boxes = _boxes_on_road(n, rng)
        ids = [f"v{i}" for i in range(len(boxes))]
        number = 5 if quick else max(20, 4000 // n)
        repeat = 2 if quick else 7
        per = Perception(SensorParams(range_m=250.0), PerceptionParams())
        k = [0]

        def update(per=per, ids=ids, boxes=boxes, k=k) -> None:
            k[0] += 1
            per.update(0.05 * k[0], sensor, 0.0, ids, boxes)

        entry = {}
        for name, fn in (
            ("occlusion", lambda boxes=boxes: compute_occlusion(sensor, boxes)),
            ("perception", update),
        ):
            wall = min(timeit.repeat(fn, number=number, repeat=repeat)) / number
            c0 = time.process_time()
            for _ in range(number):
                fn()
            cpu = (time.process_time() - c0) / number
            entry[name] = {"wall_ms": 1e3 * wall, "cpu_ms": 1e3 * cpu}
        out["boxes"][str(n)] = entry
        rows.append(
            f"| {n} | {entry['occlusion']['wall_ms']:.3f} | {entry['occlusion']['cpu_ms']:.3f} | "
            f"{entry['perception']['wall_ms']:.3f} | {entry['perception']['cpu_ms']:.3f} |"
        )
    head = (
        "| boxes | occlusion wall [ms] | occlusion CPU [ms] | perception wall [ms] | "
        "perception CPU [ms] |\n|---:|---:|---:|---:|---:|\n"
    )
    return out, head + "\n".join(rows)


# ----------------------------------------------------------------- whole processes
def _process(args: list[str], cwd: Path) -> dict[str, float]:
    c0 = _children_cpu_s()
    t0 = time.perf_counter()
    subprocess.run(args, cwd=cwd, check=True, capture_output=True, text=True)
    return {"wall_s": time.perf_counter() - t0, "cpu_s": _children_cpu_s() - c0}


def whole_processes(quick: bool) -> tuple[dict[str, Any], str]:
    """``oapp-sumo run`` of the paper scenario and ``oapp-sumo reproduce`` as whole
    processes (start-up included), median of several; --quick: one run, no reproduce."""
    py = [sys.executable, "-m", "oapp_sumo"]
    out: dict[str, Any] = {}
    rows = []
    with tempfile.TemporaryDirectory(prefix="oapp-bench-proc-") as tmp:
        jobs = [("run paper-occlusion", ["run", "paper-occlusion", "--quiet"], 1 if quick else 5)]
        if not quick:
            jobs.append(("reproduce", ["reproduce", "--quiet"], 3))
        for label, args, n in jobs:
            times = [
                _process([*py, *args, "--out", str(Path(tmp) / f"{label}-{i}")], ROOT)
                for i in range(n)
            ]
            entry = {
                "command": "oapp-sumo " + " ".join(args),
                "repeats": n,
                "wall_s": statistics.median(t["wall_s"] for t in times),
                "cpu_s": statistics.median(t["cpu_s"] for t in times),
                "load_average": os.getloadavg()[0],
            }
            out[label.split()[0]] = entry
            rows.append(
                f"| `{entry['command']}` | {n} | {entry['wall_s']:.2f} | {entry['cpu_s']:.2f} |"
            )
    if quick:
        out["reproduce"] = None  # skipped in --quick
    head = "| command | repeats | wall median [s] | CPU median [s] |\n|---|---:|---:|---:|\n"
    return out, head + "\n".join(rows)


# ------------------------------------------------------------------ study throughput
def study_throughput(quick: bool) -> tuple[dict[str, Any], str]:
    """Runs per minute of one study with 1 and 2 workers (benchmarks/throughput-study.yaml;
    --quick: 4 short runs); both passes must give the same rows apart from wall times."""
    from oapp_sumo.studies.density.columns import WALL_TIME_COLUMNS
    from oapp_sumo.studies.density.run import run_study
    from oapp_sumo.studies.density.schema import load_study

    st = load_study(ROOT / "benchmarks/throughput-study.yaml")
    if quick:
        st = dataclasses.replace(
            st,
            densities_veh_per_km_lane=(25.0,),
            seeds=2,
            planners=st.planners[-2:],
            warmup_s=2.0,
            duration_s=3.0,
        )
    results = []
    reference = None
    with tempfile.TemporaryDirectory(prefix="oapp-bench-study-") as tmp:
        for n in (1, 2):
            load = os.getloadavg()[0]
            c0 = _children_cpu_s()
            t0 = time.perf_counter()
            outcome = run_study(st, Path(tmp) / f"w{n}", workers=n, progress=False)
            wall = time.perf_counter() - t0
            cpu = _children_cpu_s() - c0
            if outcome.failed:
                raise RuntimeError(f"{outcome.failed} study runs failed with {n} workers")
            rows_ = [
                {k: v for k, v in r.items() if k not in WALL_TIME_COLUMNS} for r in outcome.rows
            ]
            if reference is None:
                reference = rows_
            elif rows_ != reference:
                raise RuntimeError("1 and 2 workers gave different study rows")
            results.append(
                {
                    "workers": n,
                    "runs": outcome.total,
                    "wall_s": wall,
                    "runs_per_min": 60.0 * outcome.total / wall,
                    "cpu_s": cpu,
                    "load_average": load,
                }
            )
    base = results[0]["runs_per_min"]
    for r in results:
        r["speed_up"] = r["runs_per_min"] / base
    table = "| workers | runs | wall [s] | runs/min | speed-up | run CPU [s] | load before |\n"
    table += "|---:|---:|---:|---:|---:|---:|---:|\n" + "\n".join(
        f"| {r['workers']} | {r['runs']} | {r['wall_s']:.1f} | {r['runs_per_min']:.1f} | "
        f"{r['speed_up']:.2f}x | {r['cpu_s']:.1f} | {r['load_average']:.2f} |"
        for r in results
    )
    data = {"study": st.name, "passes": results, "speed_up_2_workers": results[1]["speed_up"]}
    return data, table


BENCHMARKS = {
    "step_breakdown": step_breakdown,
    "step_breakdown_dense": step_breakdown_dense,
    "cosim_vs_sumo": cosim_vs_sumo,
    "occlusion": occlusion_scaling,
    "processes": whole_processes,
    "study_throughput": study_throughput,
    "kernels": kernels_ab,
}
