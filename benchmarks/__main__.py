"""The benchmark suite: ``python -m benchmarks [--quick] [--only NAME ...] [--out DIR]``.

Runs each benchmark of :mod:`benchmarks.suite` (step breakdown, co-simulation vs pure SUMO,
occlusion and perception scaling, the paper scenario and ``reproduce`` as whole processes,
study throughput with 1 and 2 workers, the compiled kernels against their Python
references in alternate steps of one run), prints its Markdown table and writes
``DIR/<name>.json`` and ``DIR/suite.json`` (the machine, the command, the load average
before and after). ``--quick`` runs every benchmark at a small size (a check that the suite
works, not figures to quote). Run it under ``nice`` on a shared machine.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

from benchmarks.suite import BENCHMARKS, ROOT


def _machine() -> dict[str, object]:
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        import libsumo

        sumo = str(libsumo.getVersion()[1])
    except Exception:  # the version is information only
        sumo = None
    import numpy

    return {
        "cores": os.cpu_count(),
        "cpu": model,
        "system": platform.platform(),
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "sumo": sumo,
    }


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="every benchmark at a small size")
    ap.add_argument("--only", nargs="+", choices=sorted(BENCHMARKS), help="run only these")
    ap.add_argument(
        "--out",
        type=Path,
        default=None,
        help="folder for the JSON files (default runs/benchmarks-<time>)",
    )
    args = ap.parse_args(argv)
    out = args.out or ROOT / "runs" / time.strftime("benchmarks-%Y%m%d-%H%M%S")
    out.mkdir(parents=True, exist_ok=True)
    names = args.only or list(BENCHMARKS)
    suite = {
        "command": "python -m benchmarks " + " ".join(argv if argv is not None else sys.argv[1:]),
        "quick": args.quick,
        "machine": _machine(),
        "load_average_before": os.getloadavg(),
        "benchmarks": {},
    }
    print(f"machine: {suite['machine']}; load average {os.getloadavg()[0]:.2f}")
    for name in names:
        t0 = time.perf_counter()
        data, table = BENCHMARKS[name](args.quick)
        data["benchmark_wall_s"] = round(time.perf_counter() - t0, 3)
        (out / f"{name}.json").write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")
        suite["benchmarks"][name] = f"{name}.json"
        print(f"\n## {name}\n\n{table}\n", flush=True)
    suite["load_average_after"] = os.getloadavg()
    (out / "suite.json").write_text(json.dumps(suite, indent=1) + "\n", encoding="utf-8")
    print(f"written: {out}")


if __name__ == "__main__":
    main()
