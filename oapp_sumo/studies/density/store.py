"""The study folder: one JSON row per run (written atomically the moment it ends), the
consolidated ``results.csv`` / ``results.parquet``, the run folders, and
:func:`prepare_folder` (create, or reopen for ``--resume`` after checking it holds the same
study).

Study folder::

    .lock                    held (flock) by the study running in the folder
    study.yaml               the resolved study (what was run; --resume checks it)
    results/<run_id>.json    one row per finished run, written atomically the moment it ends
    events/<run_id>.json     the run's emergence events (oapp_sumo.sim.emergence), written
                             atomically just before its row
    results.csv              all rows in study order (and results.parquet with pyarrow),
                             rewritten atomically after a finished run (at most every
                             CONSOLIDATE_EVERY_S) and at the end
    events.csv               one row per emergence event with its run_id, in study order,
                             rewritten atomically with results.csv
    runs/<run_id>/           summary.json, config.yaml, traffic.rou.xml, lane_changes.json,
                             on request trace.csv, ssm.xml, fcd.xml.gz / fcd.parquet
    aggregate.csv, summary.md, plots/*.png   (oapp_sumo.studies.density.aggregate)
"""

from __future__ import annotations

import contextlib
import csv
import fcntl
import io
import json
import math
import re
import shutil
import time
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from oapp_sumo.config.files import atomic_write_bytes
from oapp_sumo.config.loader import (
    UserError,
    to_plain,
)
from oapp_sumo.studies.density.columns import (
    BOOL_COLUMNS,
    EVENT_COLUMNS,
    EVENTS_KEY,
    INT_COLUMNS,
    STR_COLUMNS,
    csv_cell,
    ordered_columns,
    parse_cell,
)
from oapp_sumo.studies.density.schema import Study

CONSOLIDATE_EVERY_S = 2.0
"""[s] shortest time between two rebuilds of results.csv / results.parquet during a study."""


class ResultStore:
    """The study folder: one JSON row per run, consolidated CSV/Parquet, run folders."""

    def __init__(self, root: Path) -> None:
        self.root = Path(root)
        self.rows_dir = self.root / "results"
        self.runs_dir = self.root / "runs"
        self.events_dir = self.root / "events"
        self._last_consolidated = -math.inf
        self._cache: dict[str, dict[str, Any]] | None = None

    def clean_partial(self) -> None:
        """Remove temporary files a killed study left behind."""
        for folder in (self.root, self.rows_dir, self.runs_dir, self.events_dir):
            if folder.is_dir():
                for p in folder.glob(".*.tmp"):
                    p.unlink(missing_ok=True)
                for p in folder.glob(".*.row.json"):
                    p.unlink(missing_ok=True)

    def rows(self) -> dict[str, dict[str, Any]]:
        """Every stored row by run id (read from ``results/`` once, then kept up to date)."""
        if self._cache is None:
            self._cache = self._read_rows()
        return dict(self._cache)

    def _read_rows(self) -> dict[str, dict[str, Any]]:
        out = {}
        if self.rows_dir.is_dir():
            for p in sorted(self.rows_dir.glob("*.json")):
                if p.name.startswith("."):
                    continue
                row = _read_json(p, "row")
                if not isinstance(row, dict) or row.get("run_id") != p.stem:
                    raise UserError(
                        f"{p}: damaged row (not a row of run {p.stem!r}); delete it to run "
                        "that run again with --resume"
                    )
                out[row["run_id"]] = row
        return out

    def write_row(self, row: Mapping[str, Any]) -> None:
        """Write the run's events (the row's ``EVENTS_KEY``, none if absent), then its row."""
        row = dict(row)
        events = row.pop(EVENTS_KEY, None) or []
        data = json.dumps(events, indent=1, allow_nan=False, default=_json_default)
        atomic_write_bytes(self.events_dir / f"{row['run_id']}.json", (data + "\n").encode())
        data = json.dumps(row, indent=1, allow_nan=False, default=_json_default)
        atomic_write_bytes(self.rows_dir / f"{row['run_id']}.json", (data + "\n").encode())
        if self._cache is not None:
            self._cache[row["run_id"]] = json.loads(data)

    def write_run_files(self, rid: str, files: Mapping[str, bytes]) -> None:
        folder = self.runs_dir / rid
        if folder.exists():
            shutil.rmtree(folder)
        for name, data in files.items():
            p = folder / name
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_bytes(data)

    def consolidate(self, order: Sequence[str] | None = None, force: bool = True) -> list[dict]:
        """Rebuild results.csv (and results.parquet) from the rows, in ``order`` of run ids."""
        now = time.monotonic()
        if not force and now - self._last_consolidated < CONSOLIDATE_EVERY_S:
            return []
        self._last_consolidated = now
        by_id = self.rows()
        ids = [r for r in order if r in by_id] if order else sorted(by_id, key=_row_sort_key)
        ids += sorted(set(by_id) - set(ids))
        rows = [by_id[r] for r in ids]
        write_table(self.root, rows)
        write_events(self.root, [e for r in ids for e in self._events(r)])
        return rows

    def _events(self, rid: str) -> list[dict[str, Any]]:
        p = self.events_dir / f"{rid}.json"
        if not p.is_file():
            return []
        events = _read_json(p, "event list")
        if not (isinstance(events, list) and all(isinstance(e, dict) for e in events)):
            raise UserError(
                f"{p}: damaged event list (expected a JSON list of events); delete it and "
                f"results/{rid}.json to run that run again with --resume"
            )
        return events


def _read_json(path: Path, what: str) -> Any:
    """A JSON file of the study folder; a one-line UserError if it is damaged."""
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise UserError(
            f"{path}: damaged {what} (not JSON: {exc}); delete it to run that run again "
            "with --resume"
        ) from None


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def _row_sort_key(rid: str) -> tuple[float, str, int]:
    m = re.match(r"^k([^-]+)-(.*)-s(\d+)$", rid)
    if not m:
        return (math.inf, rid, 0)
    return (float(m.group(1)), m.group(2), int(m.group(3)))


def _clean_float(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_table(root: Path, rows: Sequence[Mapping[str, Any]]) -> None:
    """Write ``results.csv`` and, with pyarrow, ``results.parquet`` atomically."""
    columns = ordered_columns(rows)
    _write_csv(root / "results.csv", columns, rows)
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return
    arrays = {}
    for c in columns:
        values = [_clean_float(r.get(c)) for r in rows]
        if c in STR_COLUMNS:
            typ = pa.string()
        elif c in BOOL_COLUMNS:
            typ = pa.bool_()
        elif c in INT_COLUMNS:
            typ = pa.int64()
        elif all(v is None or isinstance(v, int | float) for v in values):
            typ = pa.float64()
            values = [None if v is None else float(v) for v in values]
        else:
            typ = pa.string()
            values = [None if v is None else str(v) for v in values]
        arrays[c] = pa.array(values, type=typ)
    sink = pa.BufferOutputStream()
    pq.write_table(pa.table(arrays), sink)
    atomic_write_bytes(root / "results.parquet", sink.getvalue().to_pybytes())


def write_events(root: Path, events: Sequence[Mapping[str, Any]]) -> None:
    """Write ``events.csv`` (columns :data:`EVENT_COLUMNS`) atomically."""
    _write_csv(root / "events.csv", EVENT_COLUMNS, events)


def _write_csv(path: Path, columns: Sequence[str], rows: Sequence[Mapping[str, Any]]) -> None:
    """Write ``rows`` as CSV with these ``columns`` (cells by :func:`csv_cell`), atomically."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    for r in rows:
        writer.writerow([csv_cell(r.get(c)) for c in columns])
    atomic_write_bytes(path, buf.getvalue().encode())


def read_table(path: Path) -> list[dict[str, Any]]:
    """Rows of a ``results.csv`` (typed as documented); a damaged table is a one-line
    :class:`UserError` (``--report`` rebuilds it from ``results/`` once it is deleted)."""
    try:
        with path.open(newline="", encoding="utf-8") as f:
            reader = csv.DictReader(f)
            rows = []
            for r in reader:
                if None in r or None in r.values():  # more or fewer cells than columns
                    raise ValueError(f"line {reader.line_num} has the wrong number of cells")
                rows.append({k: parse_cell(k, v) for k, v in r.items()})
    except (UnicodeDecodeError, ValueError, csv.Error) as exc:
        raise UserError(
            f"{path}: damaged results table ({exc}); delete it and run --report again to "
            "rebuild it from results/"
        ) from None
    if rows and "run_id" not in rows[0]:
        raise UserError(f"{path}: damaged results table (no column run_id)")
    return rows


def _study_record(study: Study) -> dict[str, Any]:
    """The resolved study, and what its files hold (``inputs``), for ``--resume`` to check:
    a planner, network or vType file edited at the same path is a different study."""
    return {**to_plain(study), "inputs": input_fingerprints(study)}


def _sha256(path: Path) -> str:
    import hashlib

    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def input_fingerprints(study: Study) -> dict[str, Any]:
    """Per planner its resolved parameters and the SHA-256 of each file it reads; the
    SHA-256 of the network and of the vType files."""
    from oapp_sumo.config.parameter_sets import planner_files, resolve_planner
    from oapp_sumo.studies.density.traffic import EGO_VTYPES, TRAFFIC_VTYPES

    planners = {}
    for spec in study.planners:
        planners[spec] = {
            "parameters": to_plain(resolve_planner(spec).resolved()),
            "files": {str(p): _sha256(p) for p in planner_files(spec)},
        }
    vtypes = dict.fromkeys(
        Path(p).resolve() for p in (EGO_VTYPES, study.traffic.vtypes or TRAFFIC_VTYPES)
    )
    return {
        "planners": planners,
        "network": {study.road.network: _sha256(Path(study.road.network))},
        "vtypes": {str(p): _sha256(p) for p in vtypes},
    }


def _first_difference(a: Any, b: Any, prefix: str = "") -> str | None:
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            d = _first_difference(a.get(k), b.get(k), f"{prefix}{k}.")
            if d:
                return d
        return None
    return None if a == b else prefix.rstrip(".") or "(top level)"


def _check_inputs(
    out_dir: Path,
    study: Study,
    old: dict[str, Any],
    new: dict[str, Any],
    rows: Mapping[str, Mapping[str, Any]],
) -> None:
    """Refuse a ``--resume`` whose inputs changed for a planner that has results (a row with
    status ``ok``): its runs would mix two planners under one label. A planner with only
    failed rows may change (it was fixed; ``--retry-failed`` runs it again)."""
    from oapp_sumo.studies.density.schema import planner_label

    shared = _first_difference(
        {k: old.get(k) for k in ("network", "vtypes")},
        {k: new.get(k) for k in ("network", "vtypes")},
        "inputs.",
    )
    for spec in study.planners:
        before = (old.get("planners") or {}).get(spec)
        diff = shared or _first_difference(
            before, new["planners"][spec], f"inputs.planners.{spec}."
        )
        if not diff:
            continue
        label = planner_label(spec)
        if any(r.get("planner") == label and r.get("status") == "ok" for r in rows.values()):
            raise UserError(
                f"--resume: {out_dir} was run with other inputs: "
                f"{_describe_input(diff, study.planners)} changed since, and planner "
                f"{label!r} has results; restore it, or run the study into another --out"
            )


def _describe_input(diff: str, specs: Sequence[str]) -> str:
    """``inputs.planners.<spec>.files.<path>`` -> ``planner '<spec>': file <path>``."""
    _, kind, rest = diff.split(".", 2)
    if kind == "planners":
        for spec in sorted(specs, key=len, reverse=True):
            if rest.startswith(spec + "."):
                what = rest[len(spec) + 1 :]
                if what.startswith("files."):
                    return f"planner {spec!r}: file {what.removeprefix('files.')}"
                return f"planner {spec!r}: its resolved parameters ({what})"
        return f"a planner ({rest})"
    return f"the {'network' if kind == 'network' else 'vType file'} {rest}"


LOCK_FILE = ".lock"


@contextlib.contextmanager
def study_lock(out_dir: Path) -> Iterator[None]:
    """Hold the study folder for one study: a second one gets a :class:`UserError`.

    An ``flock`` on ``out_dir/.lock``; the system releases it when the process ends, however
    it ends, so a killed study leaves no stale lock.
    """
    out_dir = Path(out_dir)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        f = (out_dir / LOCK_FILE).open("a+")
    except OSError as exc:
        raise UserError(f"--out: {out_dir}: cannot be a study folder ({exc.strerror})") from None
    with f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise UserError(
                f"--out: {out_dir} is in use by another study; wait for it to end or choose "
                "another --out"
            ) from None
        yield


def prepare_folder(study: Study, out_dir: Path, resume: bool) -> ResultStore:
    """Create or reopen the study folder; refuse to mix two studies in one folder."""
    store = ResultStore(out_dir)
    record = _study_record(study)
    meta = out_dir / "study.yaml"
    has_rows = store.rows_dir.is_dir() and any(store.rows_dir.glob("*.json"))
    if resume:
        if meta.is_file():
            try:
                old = yaml.safe_load(meta.read_text(encoding="utf-8"))
            except (UnicodeDecodeError, yaml.YAMLError):
                old = None
            if not isinstance(old, dict):
                raise UserError(
                    f"--resume: {meta} is damaged (not the YAML mapping a study writes); "
                    "restore it, or run the study into another --out"
                )
            old_inputs = old.pop("inputs", None)
            diff = _first_difference(old, {k: v for k, v in record.items() if k != "inputs"})
            if diff:
                raise UserError(
                    f"--resume: {out_dir} holds a different study (key '{diff}' differs); "
                    "use another --out"
                )
            if isinstance(old_inputs, dict):  # folders of older versions recorded none
                _check_inputs(out_dir, study, old_inputs, record["inputs"], store.rows())
        elif has_rows:
            raise UserError(f"--resume: {out_dir} has results but no study.yaml")
    elif has_rows or meta.is_file():
        raise UserError(
            f"--out: {out_dir} already holds a study; add --resume to continue it, or choose "
            "another --out"
        )
    out_dir.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(meta, yaml.safe_dump(record, sort_keys=False).encode())
    store.clean_partial()
    return store
