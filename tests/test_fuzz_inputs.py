"""Fuzzing the inputs: generated scenario, study and parameter-set documents (random keys,
values and types, truncated or garbled YAML text) never end in a traceback or a hang.

The loaders either load a document or raise :class:`UserError`; the command line answers in
at most one line on stderr with exit status 0, 1 or 2 within a time limit. Documents are
made by mutating a valid one (so that the mutations reach the deep checks), then dumped to
YAML and sometimes cut short or garbled. Examples are derandomized (``tests/conftest.py``).
"""

from __future__ import annotations

import copy
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from oapp_sumo.config.loader import UserError
from oapp_sumo.config.parameter_sets import load_parameter_set
from oapp_sumo.config.scenario import load_scenario
from oapp_sumo.studies.density.schema import load_study

ROOT = Path(__file__).resolve().parents[1]

SCENARIO: dict[str, Any] = {
    "name": "fuzz",
    "network": str(ROOT / "networks/straight/straight.net.xml"),
    "additional": [str(ROOT / "routes/vtypes.add.xml")],
    "routes": [str(ROOT / "routes/paper-occlusion.rou.xml")],
    "step_length_s": 0.05,
    "duration_s": 2.0,
    "seed": 42,
    "ego": {"id": "ego", "planner": "pf-oapp"},
    "sensor": {"range_m": 200.0, "fov_deg": 360.0, "mount_x_m": 2.2, "mount_y_m": 0.0},
    "events": [{"vehicle": "hidden", "action": "lane_change", "when": {"at_s": 1.0}, "to_lane": 0}],
    "lateral_resolution_m": 0.25,
    "sumo_options": [],
}
STUDY: dict[str, Any] = {
    "name": "fuzz-study",
    "road": {"network": str(ROOT / "networks/straight/straight.net.xml"), "length_m": 600.0},
    "densities_veh_per_km_lane": [10],
    "planners": ["pf-oapp"],
    "seeds": 1,
    "warmup_s": 0.5,
    "duration_s": 0.5,
    "traffic": {"truck_share": 0.1},
    "lane_changes": {"rate_per_veh_h": 10.0},
    "ego": {"start_pos_m": 100.0, "lane": 1},
    "outputs": {"fcd": "none"},
}
PLANNER: dict[str, Any] = yaml.safe_load(
    (ROOT / "controllers/pf-oapp.yaml").read_text(encoding="utf-8")
)

#: any value a YAML document may hold, of every type, including absurd magnitudes
scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, -1, 1e-9, 1e9, 1e300, -1e300, 0.0001, 2**31, "1.0e6", "nan", ""]),
    st.text(max_size=12),
)
values = st.recursive(
    scalars,
    lambda inner: (
        st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=6), inner, max_size=3)
    ),
    max_leaves=6,
)


def _paths(doc: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every key path into ``doc`` (dict keys and list indices)."""
    out = [prefix] if prefix else []
    if isinstance(doc, dict):
        for k, v in doc.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            out += _paths(v, (*prefix, i))
    return out


@st.composite
def mutated(draw: st.DrawFn, base: dict[str, Any]) -> dict[str, Any]:
    """``base`` with one to three mutations: a value replaced, a key removed or added."""
    doc = copy.deepcopy(base)
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(doc)
        kind = draw(st.sampled_from(["replace", "replace", "delete", "add"]))
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = doc
        for k in path[:-1]:
            parent = parent[k]
        if kind == "replace":
            parent[path[-1]] = draw(values)
        elif kind == "delete":
            del parent[path[-1]]
        elif isinstance(parent, dict):
            parent[draw(st.text(min_size=1, max_size=8))] = draw(values)
    return doc


@st.composite
def yaml_text(draw: st.DrawFn, base: dict[str, Any]) -> str:
    """A mutated document as YAML, sometimes cut short, garbled or replaced by noise."""
    text = yaml.safe_dump(draw(mutated(base)), sort_keys=False, allow_unicode=True)
    how = draw(st.sampled_from(["whole", "whole", "truncated", "garbled", "noise"]))
    if how == "truncated":
        text = text[: draw(st.integers(0, len(text)))]
    elif how == "garbled":
        at = draw(st.integers(0, len(text)))
        text = text[:at] + draw(st.text(max_size=8)) + text[at:]
    elif how == "noise":
        text = draw(st.text(max_size=200))
    return text


def _load(loader: Any, text: str) -> None:
    with tempfile.TemporaryDirectory(prefix="oapp-fuzz-") as tmp:
        path = Path(tmp) / "doc.yaml"
        path.write_text(text, encoding="utf-8", errors="surrogatepass")
        try:
            loader(path)
        except UserError as exc:
            assert "\n" not in str(exc).strip(), str(exc)  # one line


LOADER_SETTINGS = settings(
    max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)


@LOADER_SETTINGS
@given(yaml_text(SCENARIO))
def test_scenario_loader_loads_or_says_why_in_one_line(text: str) -> None:
    _load(load_scenario, text)


@settings(LOADER_SETTINGS, max_examples=60)  # each reads the network with sumolib
@given(yaml_text(STUDY))
def test_study_loader_loads_or_says_why_in_one_line(text: str) -> None:
    _load(load_study, text)


@LOADER_SETTINGS
@given(yaml_text(PLANNER))
def test_parameter_set_loader_loads_or_says_why_in_one_line(text: str) -> None:
    _load(load_parameter_set, text)


def _cli(args: list[str], cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "oapp_sumo.cli.main", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=120,  # a hang fails the test
    )


def _assert_clean(proc: subprocess.CompletedProcess[str]) -> None:
    assert "Traceback" not in proc.stderr, proc.stderr
    assert proc.returncode in (0, 1, 2), proc.stderr
    assert len(proc.stderr.strip().splitlines()) <= 1, proc.stderr
    if proc.returncode != 0:
        assert proc.stderr.startswith("oapp-sumo: "), proc.stderr


#: each example is a process of its own (about a second): few, to keep the CI time down
CLI_SETTINGS = settings(max_examples=10, deadline=None)


@CLI_SETTINGS
@given(yaml_text(SCENARIO))
def test_run_answers_any_scenario_document_in_one_line(text: str) -> None:
    with tempfile.TemporaryDirectory(prefix="oapp-fuzz-") as tmp:
        path = Path(tmp) / "doc.yaml"
        path.write_text(text, encoding="utf-8", errors="surrogatepass")
        args = ["run", str(path), "--end", "0.5", "--quiet", "--out", str(Path(tmp) / "o")]
        _assert_clean(_cli(args, Path(tmp)))


@settings(CLI_SETTINGS, max_examples=6)
@given(yaml_text(STUDY))
def test_study_answers_any_bad_study_document_in_one_line(text: str) -> None:
    with tempfile.TemporaryDirectory(prefix="oapp-fuzz-") as tmp:
        path = Path(tmp) / "doc.yaml"
        path.write_text(text, encoding="utf-8", errors="surrogatepass")
        try:
            load_study(path)
        except UserError:
            pass
        else:
            return  # a valid study would run its runs: the study tests cover those
        proc = _cli(["study", str(path), "--quiet", "--out", str(Path(tmp) / "o")], Path(tmp))
        _assert_clean(proc)
        assert proc.returncode == 2, proc.stderr
