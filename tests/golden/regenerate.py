"""Regenerate the golden outputs that ``tests/test_golden.py`` compares against.

Run only when a change of behaviour is intended, and say so in the commit message:

    python tests/golden/regenerate.py              # every case
    python tests/golden/regenerate.py CASE ...     # only these (names of CASES)

Each case runs the ``oapp-sumo`` command line exactly as the test does and keeps the
trace (gzip) and the summary with its wall times removed.
"""

from __future__ import annotations

import gzip
import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
#: keys that hold wall-clock times: never compared
WALL_KEYS = frozenset({"wall_time_s", "run_wall_time_s"})

#: case name -> (command-line arguments after ``oapp-sumo``, run folders to keep)
CASES: dict[str, tuple[list[str], list[str]]] = {
    "paper-pf-cs": (["run", "scenarios/paper-occlusion.yaml", "--planner", "paper-pf-cs"], ["."]),
    "paper-pf-sp": (["run", "scenarios/paper-occlusion.yaml", "--planner", "paper-pf-sp"], ["."]),
    "paper-pf-oapp": (
        ["run", "scenarios/paper-occlusion.yaml", "--planner", "paper-pf-oapp"],
        ["."],
    ),
    "curved-pf-oapp": (["run", "scenarios/paper-occlusion-curved.yaml"], ["."]),
    # A user's own SUMO configuration with its own traffic (SUMO's default lane-change model,
    # 0.1 s steps, a 7 km four-lane freeway): the run path that neither the paper scenarios
    # nor the study take.
    "public-i24": (
        ["run", "tests/data/public/flow-i24/i24.sumocfg", "--ego", "ego", "--end", "40"],
        ["."],
    ),
    "study": (
        ["study", "tests/golden/golden-study.yaml", "--workers", "2"],
        ["runs/k30-pf-sp-s000", "runs/k30-pf-oapp-s000"],
    ),
}


def strip_wall(obj):
    """``obj`` without wall-clock keys (recursively)."""
    if isinstance(obj, dict):
        return {k: strip_wall(v) for k, v in obj.items() if k not in WALL_KEYS}
    if isinstance(obj, list):
        return [strip_wall(v) for v in obj]
    return obj


def run_case(name: str, out: Path) -> None:
    """Run case ``name`` with its outputs in ``out`` (which must not exist)."""
    args, _ = CASES[name]
    cmd = [sys.executable, "-m", "oapp_sumo", *args, "--out", str(out), "--quiet"]
    subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True, text=True)


def main(names: list[str]) -> None:
    unknown = sorted(set(names) - set(CASES))
    if unknown:
        sys.exit(f"unknown case {unknown[0]!r}; expected one of {', '.join(CASES)}")
    with tempfile.TemporaryDirectory() as tmp:
        for name, (_, folders) in CASES.items():
            if names and name not in names:
                continue
            out = Path(tmp) / name
            run_case(name, out)
            dst = HERE / name
            shutil.rmtree(dst, ignore_errors=True)
            for folder in folders:
                src = out / folder
                target = dst / folder
                target.mkdir(parents=True, exist_ok=True)
                summary = strip_wall(json.loads((src / "summary.json").read_text("utf-8")))
                (target / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
                with gzip.GzipFile(target / "trace.csv.gz", "wb", mtime=0) as f:
                    f.write((src / "trace.csv").read_bytes())
            print(f"{name}: {', '.join(folders)}")


if __name__ == "__main__":
    main(sys.argv[1:])
