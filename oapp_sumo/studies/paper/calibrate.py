"""``oapp-sumo reproduce --calibrate``: fit the paper set's free parameters on training variants.

The paper gives no value for five parameters of its PF-OAPP (:data:`FREE`): the obstacle and
divider amplitudes ``A_OB``, ``A_LD`` (Eqs. 3-4), the virtual mass ``M_v`` (Eq. 9), the
heading-rate weight of the tracking controller (its damping) and how long the ``EMERGED`` label
is held. Everything else is fixed by the paper (``lambda * D_p = 8.7``, the paper's ``F_x``
before the encounter; the RSS model and its ad-rss-lib defaults; the ±10° steering limit; the
speed limit) or by the vehicle (bicycle model of a mid-size car).

Procedure (:func:`calibrate`), which cannot overfit one run:

1. Only PF-OAPP runs are scored, on the *training* variants
   (:func:`~oapp_sumo.studies.paper.variants.training_variants`); a baseline's failure never
   counts. :func:`run_score` gives each run points for the paper's properties of PF-OAPP
   and for physical plausibility (:data:`WEIGHTS`), the candidate's score is their mean.
2. Coordinate search from the current paper set: in each round every free parameter in turn
   is multiplied by each factor of the round (:data:`ROUNDS`), the others held; a value is
   kept only if it raises the score by more than :data:`MIN_GAIN`.
3. The chosen set is then judged by ``reproduce --sweep`` on the disjoint *held-out* variants,
   drawn by another seed, which the search never saw.

:func:`sensitivity` reruns all three planners at each free parameter times
:data:`SENSITIVITY_FACTORS` (the others at their chosen values) on a subset of the training
variants and gives every claim's share; :func:`oapp_sumo.viz.sensitivity.sensitivity_figure` draws
it.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from oapp_sumo.config.resources import CONTROLLERS_DIR
from oapp_sumo.config.run_folder import is_run_folder, read_run_folder
from oapp_sumo.config.scenario import Scenario, load_scenario
from oapp_sumo.studies.paper.variants import Variant, apply_variant, training_variants

PAPER_SET_DIR = CONTROLLERS_DIR / "paper"


@dataclass(frozen=True)
class FreeParameter:
    """One parameter the paper leaves open: its key in the paper set and a short label."""

    section: str
    key: str
    label: str

    @property
    def path(self) -> str:
        """``section.key``, as in the YAML file."""
        return f"{self.section}.{self.key}"


FREE: tuple[FreeParameter, ...] = (
    FreeParameter("field", "obstacle_amplitude", "A_OB"),
    FreeParameter("field", "divider_amplitude", "A_LD"),
    FreeParameter("speed", "virtual_mass", "M_v"),
    FreeParameter("controller", "lqr_q_heading_rate_s2prad2", "heading-rate damping"),
    FreeParameter("perception", "emerged_clear_after_s", "label hold [s]"),
)

#: points of a PF-OAPP run (:func:`run_score`); the score of a candidate is their mean
WEIGHTS = {"in_lane": 2.0, "no_collision": 2.0, "smooth": 1.0, "brake_ok": 1.0, "plausible": 1.0}
#: multipliers tried per round of the coordinate search
ROUNDS: tuple[tuple[float, ...], ...] = ((0.5, 0.71, 1.41, 2.0), (0.71, 1.41))
#: smallest score gain for which a new value replaces the current one
MIN_GAIN = 1e-6
#: multipliers of the sensitivity study
SENSITIVITY_FACTORS = (0.5, 1.0, 2.0)
#: [m] PF-OAPP "in lane": largest lateral deviation (the paper's claim, reproduce.py)
IN_LANE_M = 0.5
#: [-] plausible: the ego's lowest speed is at least this share of its start speed
MIN_SPEED_SHARE = 0.5


def paper_values() -> dict[str, float]:
    """The free parameters' values in the packaged paper set ``controllers/paper/pf-oapp.yaml``."""
    data = yaml.safe_load((PAPER_SET_DIR / "pf-oapp.yaml").read_text(encoding="utf-8"))
    return {p.path: float(data[p.section][p.key]) for p in FREE}


def _round(x: float) -> float:
    """3 significant digits (the values go into a YAML file read by people)."""
    if x == 0.0:
        return 0.0
    return float(f"{x:.3g}")


def write_parameter_sets(folder: Path, values: Mapping[str, Any]) -> dict[str, Path]:
    """PF-CS, PF-SP and PF-OAPP sets in ``folder``: the paper set with ``values`` overridden.

    ``pf-oapp.yaml`` extends the packaged paper set and changes only the keys of ``values``
    (``"section.key"``); ``pf-sp.yaml`` and ``pf-cs.yaml`` extend it with the paper's own
    switches, so the three planners share every parameter (the fairness rule). Returns
    planner name -> file.
    """
    folder.mkdir(parents=True, exist_ok=True)
    over: dict[str, dict[str, Any]] = {}
    for path, v in values.items():
        section, key = path.split(".", 1)
        over.setdefault(section, {})[key] = v if isinstance(v, bool) else float(v)
    files = {}
    oapp = {"extends": str((PAPER_SET_DIR / "pf-oapp.yaml").resolve()), **over}
    files["pf-oapp"] = folder / "pf-oapp.yaml"
    files["pf-oapp"].write_text(yaml.safe_dump(oapp, sort_keys=False), encoding="utf-8")
    for name in ("pf-sp", "pf-cs"):
        own = yaml.safe_load((PAPER_SET_DIR / f"{name}.yaml").read_text(encoding="utf-8"))
        own["extends"] = "pf-oapp.yaml"
        files[name] = folder / f"{name}.yaml"
        files[name].write_text(yaml.safe_dump(own, sort_keys=False), encoding="utf-8")
    return files


# --- scoring -------------------------------------------------------------------------------
def run_properties(
    summary: Mapping[str, Any],
    min_accel_des_mps2: float,
    brake_max_mps2: float,
    start_speed_mps: float,
) -> dict[str, bool]:
    """The scored properties of one PF-OAPP run.

    ``in_lane``: largest lateral deviation <= :data:`IN_LANE_M`; ``smooth``: the paper's
    |yaw| <= 0.5°, |sideslip| <= 0.2°, |steering| <= 1°; ``no_collision``; ``brake_ok``: the
    desired deceleration of Eqs. 9-10 never reaches ``brake_max`` (it is clipped there, so
    reaching it means the field asked for more than the car may brake); ``plausible``: the
    ego stays on the road to the end (runs to ``end_time`` and never leaves the road,
    ``left_road_at_s`` None), never saturates its steering and keeps at least
    :data:`MIN_SPEED_SHARE` of its start speed (a car that stops on a motorway for a cut-in
    is not the paper's behaviour, however safe).
    """
    return {
        "in_lane": float(summary["max_lateral_deviation_m"]) <= IN_LANE_M,
        "smooth": float(summary["max_abs_yaw_deg"]) <= 0.5
        and float(summary["max_abs_sideslip_deg"]) <= 0.2
        and float(summary["max_abs_steer_deg"]) <= 1.0,
        "no_collision": int(summary["collisions"]) == 0,
        "brake_ok": min_accel_des_mps2 > -brake_max_mps2 + 1e-6,
        "plausible": summary["end_reason"] == "end_time"
        and summary.get("left_road_at_s") is None
        and float(summary["steer_saturated_s"]) == 0.0
        and float(summary["min_speed_mps"]) >= MIN_SPEED_SHARE * start_speed_mps,
    }


def run_score(props: Mapping[str, bool]) -> float:
    """Points of one run: the :data:`WEIGHTS` of the properties it has, over their sum (0..1)."""
    return sum(WEIGHTS[k] for k, ok in props.items() if ok) / sum(WEIGHTS.values())


def read_properties(run_dir: Path) -> dict[str, bool] | None:
    """:func:`run_properties` of a finished PF-OAPP run folder (None: the run failed)."""
    if not is_run_folder(run_dir):
        return None
    r = read_run_folder(run_dir, "pf-oapp")
    cfg = yaml.safe_load((run_dir / "config.yaml").read_text(encoding="utf-8"))
    brake_max = float(_find(cfg, "brake_max_mps2", section="speed"))
    tr = r.trace
    return run_properties(
        r.summary, float(tr["accel_des_mps2"].min()), brake_max, float(tr["speed_mps"][0])
    )


def _find(cfg: Any, key: str, section: str) -> Any:
    """``cfg[...][section][key]`` wherever the section sits in a run's ``config.yaml``."""
    if isinstance(cfg, Mapping):
        if section in cfg and isinstance(cfg[section], Mapping) and key in cfg[section]:
            return cfg[section][key]
        for v in cfg.values():
            got = _find(v, key, section)
            if got is not None:
                return got
    return None


# --- running -------------------------------------------------------------------------------
def _key(values: Mapping[str, float]) -> str:
    return "_".join(f"{values[p.path]:g}" for p in FREE)


@dataclass
class Evaluator:
    """Runs candidates on variants (PF-OAPP only, or all three planners) and caches them."""

    base: Scenario
    variants: Sequence[Variant]
    work_dir: Path
    workers: int
    progress: bool = False

    def __post_init__(self) -> None:
        self.cache: dict[str, dict[str, Any]] = {}
        self.runs = 0

    def run(self, values: Mapping[str, float], planners: Sequence[str]) -> Path:
        """Run the candidate on every variant; returns its folder (``<variant>/<planner>``)."""
        from oapp_sumo.studies.paper.reproduce import _run_all, _Task

        folder = self.work_dir / _key(values)
        sets = write_parameter_sets(folder / "sets", values)
        tasks = []
        for v in self.variants:
            sc = apply_variant(self.base, v, folder / v.name / "inputs")
            for p in planners:
                if not is_run_folder(folder / v.name / p):
                    tasks.append(_Task(sc, str(sets[p]), folder / v.name / p, False))
        if tasks:
            _run_all(tasks, self.workers, self.progress, "calibrate")
            self.runs += len(tasks)
        return folder

    def score(self, values: Mapping[str, float]) -> dict[str, Any]:
        """Mean :func:`run_score` of PF-OAPP over the variants, and the property shares."""
        k = _key(values)
        if k in self.cache:
            return self.cache[k]
        folder = self.run(values, ("pf-oapp",))
        props = [read_properties(folder / v.name / "pf-oapp") for v in self.variants]
        n = len(props)
        shares = {name: sum(1 for p in props if p is not None and p[name]) / n for name in WEIGHTS}
        score = sum(run_score(p) for p in props if p is not None) / n
        out = {
            "values": dict(values),
            "score": score,
            "shares": shares,
            "failed_runs": sum(1 for p in props if p is None),
        }
        self.cache[k] = out
        return out


def coordinate_search(
    ev: Evaluator, start: Mapping[str, float], log: list[dict[str, Any]]
) -> dict[str, float]:
    """The coordinate search of the module docstring, from ``start``; ``log`` gets each step."""
    best = dict(start)
    best_s = ev.score(best)
    log.append({"round": 0, "parameter": None, **best_s})
    for rnd, factors in enumerate(ROUNDS, start=1):
        for p in FREE:
            centre = best[p.path]
            for f in factors:
                cand = dict(best)
                cand[p.path] = _round(centre * f)
                got = ev.score(cand)
                log.append({"round": rnd, "parameter": p.path, "factor": f, **got})
                if got["score"] > best_s["score"] + MIN_GAIN:
                    best, best_s = cand, got
    return best


def sensitivity(ev: Evaluator, centre: Mapping[str, float]) -> list[dict[str, Any]]:
    """Every claim's share with each free parameter at :data:`SENSITIVITY_FACTORS` × centre.

    All three planners run (the claims compare them); returns one row per parameter and
    factor: ``parameter``, ``factor``, ``value`` and ``<claim key>`` -> share in [0, 1].
    """
    from oapp_sumo.studies.paper.reproduce import _read_set, claim_shares

    rows = []
    for p in FREE:
        for f in SENSITIVITY_FACTORS:
            cand = dict(centre)
            cand[p.path] = _round(centre[p.path] * f) if f != 1.0 else centre[p.path]
            folder = ev.run(cand, ("pf-cs", "pf-sp", "pf-oapp"))
            shares = claim_shares([_read_set(folder / v.name) for v in ev.variants])
            rows.append({"parameter": p.path, "factor": f, "value": cand[p.path], **shares})
    return rows


@dataclass(frozen=True)
class Calibration:
    """What :func:`calibrate` found: chosen values, the search log, the sensitivity rows."""

    start: dict[str, float]
    chosen: dict[str, float]
    log: list[dict[str, Any]]
    sensitivity: list[dict[str, Any]]
    runs: int
    cpu_s: float
    folder: Path


def calibrate(
    out_dir: Path,
    *,
    workers: int = 2,
    progress: bool = True,
    scenario_path: Path | None = None,
    variants: Sequence[Variant] | None = None,
    start: Mapping[str, float] | None = None,
    n_sensitivity: int = 2,
    search: bool = True,
) -> Calibration:
    """Calibrate into ``out_dir``: ``calibration.json``, ``calibration.md``, ``sensitivity.csv``
    and ``sensitivity.png``. ``start`` defaults to the packaged paper set's values; with
    ``search=False`` only the sensitivity study around ``start`` runs. The sensitivity study
    uses the first ``n_sensitivity`` training variants (0: none).
    """
    import resource

    from oapp_sumo.studies.paper.reproduce import PAPER_SCENARIO

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    base = load_scenario(scenario_path or PAPER_SCENARIO)
    variants = tuple(variants) if variants is not None else training_variants()
    start = dict(start) if start is not None else paper_values()
    ev = Evaluator(base, variants, out_dir / "runs", workers, progress)
    log: list[dict[str, Any]] = []
    chosen = coordinate_search(ev, start, log) if search else dict(start)
    sens_rows: list[dict[str, Any]] = []
    if n_sensitivity > 0:
        sev = Evaluator(base, variants[:n_sensitivity], out_dir / "runs", workers, progress)
        sens_rows = sensitivity(sev, chosen)
        ev.runs += sev.runs
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    result = Calibration(start, chosen, log, sens_rows, ev.runs, ru.ru_utime + ru.ru_stime, out_dir)
    _write(result, variants, n_sensitivity)
    return result


def _write(c: Calibration, variants: Sequence[Variant], n_sens: int) -> None:
    import csv

    data = {
        "free_parameters": [p.path for p in FREE],
        "weights": WEIGHTS,
        "rounds": [list(r) for r in ROUNDS],
        "training_variants": [v.name for v in variants],
        "sensitivity_variants": [v.name for v in variants[:n_sens]],
        "start": c.start,
        "chosen": c.chosen,
        "runs": c.runs,
        "children_cpu_s": round(c.cpu_s, 1),
        "log": c.log,
    }
    (c.folder / "calibration.json").write_text(json.dumps(data, indent=1), encoding="utf-8")
    if c.sensitivity:
        with (c.folder / "sensitivity.csv").open("w", newline="", encoding="utf-8") as f:
            w = csv.DictWriter(f, fieldnames=list(c.sensitivity[0]))
            w.writeheader()
            w.writerows(c.sensitivity)
        from oapp_sumo.studies.paper.reproduce import CLAIMS
        from oapp_sumo.viz.sensitivity import sensitivity_figure

        sensitivity_figure(
            c.sensitivity,
            c.folder / "sensitivity.png",
            [v.name for v in variants[:n_sens]],
            {k.key: k.text for k in CLAIMS},
        )
    lines = [
        "# Calibration of the paper set's free parameters",
        "",
        f"Training variants: {', '.join(v.name for v in variants)}. Score: mean over the "
        "PF-OAPP runs of the weighted properties "
        + ", ".join(f"{k} ({w:g})" for k, w in WEIGHTS.items())
        + f". {c.runs} runs, {c.cpu_s / 60:.1f} CPU-minutes in the runs.",
        "",
        "| parameter | start | chosen |",
        "|---|---|---|",
    ]
    lines += [
        f"| `{p.path}` ({p.label}) | {c.start[p.path]:g} | {c.chosen[p.path]:g} |" for p in FREE
    ]
    lines += [
        "",
        "| round | parameter | factor | score | " + " | ".join(WEIGHTS) + " |",
        "|---" * (4 + len(WEIGHTS)) + "|",
    ]
    for e in c.log:
        lines.append(
            f"| {e['round']} | {e.get('parameter') or 'start'} | {e.get('factor', '')} | "
            f"{e['score']:.3f} | " + " | ".join(f"{e['shares'][k]:.2f}" for k in WEIGHTS) + " |"
        )
    (c.folder / "calibration.md").write_text("\n".join(lines) + "\n", encoding="utf-8")


__all__ = [
    "FREE",
    "Calibration",
    "FreeParameter",
    "calibrate",
    "paper_values",
    "run_properties",
    "run_score",
    "write_parameter_sets",
]
