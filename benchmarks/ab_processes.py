"""Two source trees of the package, whole processes against each other, alternating.

    python benchmarks/ab_processes.py --base ../main --branch . --what run --rounds 10
    python benchmarks/ab_processes.py --base ../main --branch . --what reproduce --rounds 5
    python benchmarks/ab_processes.py --base ../main --branch . --what study --rounds 3

Each round runs the command once per tree (``python -m oapp_sumo`` with ``PYTHONPATH`` set
to the tree and the tree as working directory), the order swapped every round so that a
machine whose speed drifts hits both alike. Per process: wall time and CPU time of the
process tree (``RUSAGE_CHILDREN``: user + system). Prints every process and the medians,
and writes them to ``--json``. On a VM whose speed moves from minute to minute, only such
alternating comparisons say whether a change made a process cheaper; docs/performance.md
records the figures with the command. Not a test.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

COMMANDS = {
    "run": ["run", "paper-occlusion", "--quiet", "--out"],
    "reproduce": ["reproduce", "--quiet", "--out"],
    # 24 short runs on 2 workers (benchmarks/throughput-study.yaml)
    "study": ["study", "benchmarks/throughput-study.yaml", "--workers", "2", "--quiet", "--out"],
}


def _children_cpu_s() -> float:
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def one_process(tree: Path, what: str) -> dict[str, float]:
    """Wall and CPU time [s] of one ``oapp-sumo <what>`` from ``tree``."""
    tmp = Path(tempfile.mkdtemp(prefix="oapp-ab-"))
    try:
        env = {**os.environ, "PYTHONPATH": str(tree)}
        args = [sys.executable, "-m", "oapp_sumo", *COMMANDS[what], str(tmp / "out")]
        c0, t0 = _children_cpu_s(), time.perf_counter()
        subprocess.run(args, env=env, cwd=tree, check=True, capture_output=True)
        return {"wall_s": time.perf_counter() - t0, "cpu_s": _children_cpu_s() - c0}
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", type=Path, required=True, help="the tree compared against")
    ap.add_argument("--branch", type=Path, required=True, help="the tree with the change")
    ap.add_argument("--what", choices=sorted(COMMANDS), default="run")
    ap.add_argument("--rounds", type=int, default=10)
    ap.add_argument("--json", type=Path, default=None, help="write every figure here")
    a = ap.parse_args(argv)
    trees = {"base": a.base.resolve(), "branch": a.branch.resolve()}
    for name, tree in trees.items():
        if not (tree / "oapp_sumo" / "__init__.py").is_file():
            ap.error(f"--{name} {tree}: no oapp_sumo package in it")
    res: dict[str, list[dict[str, float]]] = {k: [] for k in trees}
    for r in range(a.rounds):
        for side in list(trees) if r % 2 == 0 else list(trees)[::-1]:
            t = one_process(trees[side], a.what)
            res[side].append(t)
            print(f"round {r} {side:6s} wall {t['wall_s']:.2f} s  CPU {t['cpu_s']:.2f} s")
    med = {
        side: {k: statistics.median(t[k] for t in ts) for k in ("wall_s", "cpu_s")}
        for side, ts in res.items()
    }
    print(f"\n| tree | `{a.what}` processes | wall median [s] | CPU median [s] |")
    print("|---|---:|---:|---:|")
    for side in trees:
        m = med[side]
        print(f"| {side} | {len(res[side])} | {m['wall_s']:.3f} | {m['cpu_s']:.3f} |")
    # the ratio within each round (the two processes ran a few seconds apart), then its median
    paired = {
        k: statistics.median(b[k] / a_[k] for a_, b in zip(res["base"], res["branch"], strict=True))
        for k in ("wall_s", "cpu_s")
    }
    wins = sum(b["wall_s"] < a_["wall_s"] for a_, b in zip(res["base"], res["branch"], strict=True))
    print(
        f"branch / base, the median of the rounds' ratios: wall {paired['wall_s']:.3f}, "
        f"CPU {paired['cpu_s']:.3f}; branch faster in {wins} of {a.rounds} rounds"
    )
    if a.json:
        out = {"what": a.what, "trees": {k: str(v) for k, v in trees.items()}}
        out |= {"processes": res, "medians": med, "paired_ratio_medians": paired}
        a.json.write_text(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
