"""Study throughput: runs per minute of ``oapp-sumo study`` with 1 and with 2 workers.

    python benchmarks/study_throughput.py                      # benchmarks/throughput-study.yaml
    python benchmarks/study_throughput.py --study FILE --quick --workers 1 2 4

Runs the same study once per worker count into a temporary folder through
:func:`oapp_sumo.studies.density.run.run_study` (the report is not timed), checks that
every count gave the
same rows (apart from wall times) and prints a Markdown table with runs/min, the speed-up
over the first count, the CPU time of the run processes and the load average before each
pass (other work on the machine spoils the speed-up). Not a test: the figures depend on the
machine; docs/performance.md records them with the command.
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import sys
import tempfile
import time
from pathlib import Path

from oapp_sumo.studies.density.columns import WALL_TIME_COLUMNS
from oapp_sumo.studies.density.run import run_study
from oapp_sumo.studies.density.schema import load_study

HERE = Path(__file__).resolve().parent


def _comparable(rows: list[dict]) -> list[dict]:
    return [{k: v for k, v in r.items() if k not in WALL_TIME_COLUMNS} for r in rows]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", type=Path, default=HERE / "throughput-study.yaml")
    ap.add_argument("--quick", action="store_true", help="use the study's quick variant")
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    args = ap.parse_args()
    st = load_study(args.study, quick=args.quick)
    results = []
    reference = None
    with tempfile.TemporaryDirectory(prefix="oapp-bench-") as tmp:
        for n in args.workers:
            load = os.getloadavg()[0]
            cpu0 = resource.getrusage(resource.RUSAGE_CHILDREN)
            t0 = time.perf_counter()
            outcome = run_study(st, Path(tmp) / f"w{n}", workers=n, progress=False)
            wall = time.perf_counter() - t0
            cpu1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu = (cpu1.ru_utime - cpu0.ru_utime) + (cpu1.ru_stime - cpu0.ru_stime)
            if outcome.failed:
                sys.exit(f"{outcome.failed} runs failed with {n} workers")
            rows = _comparable(outcome.rows)
            if reference is None:
                reference = rows
            elif rows != reference:
                sys.exit(f"{n} workers gave different results from {args.workers[0]}")
            results.append((n, outcome.total, wall, cpu, load))
    cpu = platform.processor() or platform.machine()
    print(
        f"study {st.name}: {results[0][1]} runs; {os.cpu_count()} cores ({cpu}); "
        f"Python {platform.python_version()}"
    )
    print()
    print("| workers | runs | wall [s] | runs/min | speed-up | run CPU [s] | load before |")
    print("|---:|---:|---:|---:|---:|---:|---:|")
    base = results[0][1] / results[0][2]
    for n, total, wall, cpu, load in results:
        rate = total / wall
        print(
            f"| {n} | {total} | {wall:.1f} | {60 * rate:.1f} | {rate / base:.2f}x | "
            f"{cpu:.1f} | {load:.2f} |"
        )


if __name__ == "__main__":
    main()
