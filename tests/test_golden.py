"""Golden outputs: the command line's traces and summaries stay what they were.

The golden files in ``tests/golden/`` were written by ``tests/golden/regenerate.py``; a change
of behaviour that is intended regenerates them in its own commit. Numbers must agree to 1e-9
relative or 1e-6 absolute (in the file's units: m, m/s, deg, N), everything else exactly;
wall-clock times are ignored.

Why 1e-6 absolute: the last bits of floating point differ between CPUs (numpy picks SIMD
kernels for the CPU it runs on), and the closed loop amplifies them. On a second machine
(2026-12-24) the paper cases differed by at most one unit of the trace's 9th decimal, but the
40 s traffic run ``public-i24`` by up to 3.7e-8 deg/s in ``yaw_rate_dps`` (rel. 7e-7) and its
``rel_lat_mps`` of 2 mm/s by 2.6e-12 (rel. 1.4e-9). Any change of behaviour moves these
numbers by orders of magnitude more; a change that must be bit-exact (an optimisation) is
checked bit for bit against a trace from the same machine, as ``docs/performance.md`` says.
"""

from __future__ import annotations

import csv
import gzip
import io
import json
import math
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent / "golden"))
from regenerate import CASES, HERE, run_case, strip_wall

REL_TOL = 1e-9
ABS_TOL = 1e-6


def _same(a: object, b: object) -> bool:
    if isinstance(a, float) or isinstance(b, float):
        if not isinstance(a, int | float) or not isinstance(b, int | float):
            return False
        return math.isclose(a, b, rel_tol=REL_TOL, abs_tol=ABS_TOL) or (
            math.isnan(a) and math.isnan(b)
        )
    return a == b


def _diff_json(a: object, b: object, path: str = "") -> str | None:
    if isinstance(a, dict) and isinstance(b, dict):
        if a.keys() != b.keys():
            return f"{path or '.'}: keys {sorted(a.keys() ^ b.keys())} differ"
        for k in a:
            d = _diff_json(a[k], b[k], f"{path}.{k}")
            if d:
                return d
        return None
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return f"{path}: length {len(a)} != {len(b)}"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            d = _diff_json(x, y, f"{path}[{i}]")
            if d:
                return d
        return None
    return None if _same(a, b) else f"{path}: {a!r} != {b!r}"


def _cell(text: str) -> object:
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


def _diff_csv(expected: str, got: str) -> str | None:
    exp = list(csv.reader(io.StringIO(expected)))
    new = list(csv.reader(io.StringIO(got)))
    if exp[0] != new[0]:
        return f"columns differ: {exp[0]} != {new[0]}"
    if len(exp) != len(new):
        return f"{len(exp) - 1} rows expected, got {len(new) - 1}"
    for i, (r1, r2) in enumerate(zip(exp[1:], new[1:], strict=True), start=1):
        for col, x, y in zip(exp[0], r1, r2, strict=True):
            if not _same(_cell(x), _cell(y)):
                return f"row {i} column {col}: {x} != {y}"
    return None


@pytest.mark.sumo
@pytest.mark.parametrize("case", sorted(CASES))
def test_outputs_match_golden(case: str, tmp_path: Path) -> None:
    out = tmp_path / case
    run_case(case, out)
    for folder in CASES[case][1]:
        gold = HERE / case / folder
        got = out / folder
        expected_summary = json.loads((gold / "summary.json").read_text("utf-8"))
        summary = strip_wall(json.loads((got / "summary.json").read_text("utf-8")))
        assert _diff_json(expected_summary, summary) is None, _diff_json(expected_summary, summary)
        with gzip.open(gold / "trace.csv.gz", "rt", encoding="utf-8") as f:
            expected_trace = f.read()
        diff = _diff_csv(expected_trace, (got / "trace.csv").read_text("utf-8"))
        assert diff is None, f"{case}/{folder}: {diff}"


def test_comparison_catches_a_change() -> None:
    """The comparison itself has teeth: a 1e-5 change, a 1e-8 relative change of a large
    number, or a new key is caught; cross-CPU noise (1e-7 absolute) is not."""
    assert _diff_csv("a,b\n1.0,x\n", "a,b\n1.00001,x\n") is not None
    assert _diff_csv("a,b\n1000.0,x\n", "a,b\n1000.00001,x\n") is not None
    assert _diff_csv("a,b\n1.0,x\n", "a,b\n1.0000001,x\n") is None
    assert _diff_csv("a,b\n0.615314794,x\n", "a,b\n0.615314793,x\n") is None
    assert _diff_json({"a": 1.0}, {"a": 1.0, "b": 2}) is not None
    assert _diff_json({"a": [1.0]}, {"a": [1.1]}) is not None
