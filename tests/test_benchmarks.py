"""The benchmark suite runs end to end: ``python -m benchmarks --quick`` writes one JSON file
per benchmark with the keys docs/performance.md quotes (the figures are not checked: they
depend on the machine, and speed goals are never asserted in tests)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PHASES = (
    "sumo_step",
    "read",
    "state",
    "perception",
    "planner",
    "control",
    "move",
    "actors",
    "record",
)


@pytest.mark.sumo
@pytest.mark.slow
def test_quick_suite_writes_every_benchmark(tmp_path: Path) -> None:
    out = tmp_path / "bench"
    proc = subprocess.run(
        [sys.executable, "-m", "benchmarks", "--quick", "--out", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert proc.returncode == 0, proc.stderr
    suite = json.loads((out / "suite.json").read_text())
    assert suite["quick"] is True
    assert {"cores", "cpu", "python", "sumo"} <= suite["machine"].keys()
    assert set(suite["benchmarks"]) == {
        "step_breakdown",
        "step_breakdown_dense",
        "cosim_vs_sumo",
        "occlusion",
        "processes",
        "study_throughput",
        "kernels",
    }
    for name in suite["benchmarks"]:
        assert f"## {name}" in proc.stdout  # each prints its table

    step = json.loads((out / "step_breakdown.json").read_text())
    assert set(step["phases"]) == set(PHASES)
    for phase in step["phases"].values():
        for clock in ("wall", "cpu"):
            assert phase[clock]["median_ms"] >= 0.0 and phase[clock]["p95_ms"] >= 0.0
    assert {"ego", "ego_own"} <= step["totals"].keys()
    assert step["steps"] > 0 and step["vehicles_in_range_median"] > 0

    dense = json.loads((out / "step_breakdown_dense.json").read_text())
    assert set(dense["phases"]) == set(PHASES)
    assert dense["ego_cpu"]["median_ms"] > 0.0
    assert dense["vehicles_in_sensor_range_median"] > 100  # the dense case it is there for

    cosim = json.loads((out / "cosim_vs_sumo.json").read_text())
    assert cosim["sizes"]
    for entry in cosim["sizes"].values():
        for clock in ("wall", "cpu"):
            assert {"pure_sumo_ms", "cosim_ms", "ratio"} <= entry[clock].keys()
            assert entry[clock]["ratio"] > 0.0
        assert entry["vehicles"] > 0

    ker = json.loads((out / "kernels.json").read_text())
    for run in ("study", "dense"):
        assert set(ker[run]) == {*PHASES, "ego pipeline (own)"}
        for entry in ker[run].values():
            assert entry["reference_ms"] >= 0.0 and entry["kernels_ms"] >= 0.0
            assert entry["reference_p95_ms"] >= 0.0 and entry["kernels_p95_ms"] >= 0.0
    assert ker["study_steps"] > 1 and ker["dense_steps"] > 1

    occ = json.loads((out / "occlusion.json").read_text())
    assert set(occ["boxes"]) == {"10", "50", "200", "500"}
    for entry in occ["boxes"].values():
        assert {"occlusion", "perception"} == entry.keys()

    proc_data = json.loads((out / "processes.json").read_text())
    assert proc_data["run"]["wall_s"] > 0.0 and proc_data["run"]["cpu_s"] > 0.0
    assert proc_data["reproduce"] is None  # not in --quick

    study = json.loads((out / "study_throughput.json").read_text())
    assert [p["workers"] for p in study["passes"]] == [1, 2]
    assert study["speed_up_2_workers"] > 0.0
