"""What the ego costs per step: our co-simulation against pure SUMO on the same traffic.

    python benchmarks/ego_overhead.py                       # 40 veh/km/lane, PF-OAPP
    python benchmarks/ego_overhead.py --density 20 --planner controllers/pf-sp.yaml

One study run (``scenarios/density-study.yaml``, one seed) is carried out with a timer on the
loop: the time between consecutive controlled steps is SUMO's step plus everything the ego
adds (reading, occlusion, perception, planner, controller, dynamics, moveToXY, recording,
the study's own callbacks and actors). Then, in a fresh process, SUMO alone replays the same command
line (same network, routes, options; the ego's slot car stays a SUMO car) and its steps are
timed over the same window. Prints medians, the ratio, the difference (the ego's cost per
step) and the number of vehicles in the sensor's range. Not a test: the figures depend on the
machine; docs/performance.md records them with the command.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import yaml

from oapp_sumo.exec.pool import run_one
from oapp_sumo.sim.callbacks import RunCallback
from oapp_sumo.sim.step import StepRecord
from oapp_sumo.studies.density.run import execute_run
from oapp_sumo.studies.density.schema import load_study
from oapp_sumo.studies.density.specs import expand_runs

ROOT = Path(__file__).resolve().parents[1]


class StepTimer(RunCallback):
    """Wall time between consecutive controlled steps, and vehicles in range."""

    def __init__(self) -> None:
        self.stamps: list[float] = []
        self.times_s: list[float] = []
        self.in_range: list[int] = []

    def on_step(self, record: StepRecord) -> None:
        self.stamps.append(time.perf_counter())
        self.times_s.append(record.time_s)
        self.in_range.append(len(record.around))


def _pure_sumo(job: tuple[list[str], int, int]) -> list[float]:
    """Per-step wall times of SUMO alone for steps ``first .. n_steps - 1`` (args, n, first)."""
    from oapp_sumo.sim.sumo_adapter import SumoAdapter

    args, n_steps, first = job

    sumo = SumoAdapter()
    sumo.start(args)
    out = []
    try:
        for k in range(n_steps):
            t0 = time.perf_counter()
            sumo.step()
            if k >= first:
                out.append(time.perf_counter() - t0)
    finally:
        sumo.close()
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", type=Path, default=ROOT / "scenarios/density-study.yaml")
    ap.add_argument("--density", type=float, default=40.0)
    ap.add_argument("--planner", default=str(ROOT / "controllers/pf-oapp.yaml"))
    ap.add_argument("--seed-index", type=int, default=0)
    args = ap.parse_args()
    st = load_study(args.study)
    with tempfile.TemporaryDirectory(prefix="oapp-ego-") as tmp:
        specs = [
            s
            for s in expand_runs(st, Path(tmp))
            if s.density_veh_per_km_lane == args.density
            and s.seed_index == args.seed_index
            and Path(s.planner).stem == Path(args.planner).stem
        ]
        if not specs:
            raise SystemExit(f"no run with density {args.density} and planner {args.planner}")
        spec = specs[0]
        timer = StepTimer()
        row = execute_run(spec, extra_callbacks=[timer])
        if row.get("status") != "ok":
            raise SystemExit(f"the run failed: {row.get('error')}")
        ours = [b - a for a, b in zip(timer.stamps, timer.stamps[1:], strict=False)]
        dt = st.step_length_s
        first_step = round(timer.times_s[1] / dt) + 1  # SUMO step index of ours[0]
        sumo_args = yaml.safe_load((spec.out_dir / "config.yaml").read_text())["sumo_args"]
        pure = run_one(_pure_sumo, (sumo_args, first_step + len(ours), first_step))
    m_ours, m_pure = statistics.median(ours), statistics.median(pure)
    print(
        f"density {args.density:g} veh/km/lane, planner {Path(args.planner).stem}, "
        f"{len(ours)} controlled steps of {dt} s, vehicles in range: median "
        f"{statistics.median(timer.in_range):.0f} (max {max(timer.in_range)})"
    )
    print("| | median step [ms] |")
    print("|---|---:|")
    print(f"| pure SUMO | {1e3 * m_pure:.3f} |")
    print(f"| co-simulation (SUMO + ego) | {1e3 * m_ours:.3f} |")
    print(f"| ratio | {m_ours / m_pure:.2f}x |")
    print(f"| ego's cost per step | {1e3 * (m_ours - m_pure):.3f} |")


if __name__ == "__main__":
    main()
