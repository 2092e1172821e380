"""``oapp-sumo reproduce``: the paper's occlusion scenario with PF-CS, PF-SP and PF-OAPP.

Runs the three planners (one process per run: libsumo allows one simulation per process),
draws the paper's figures (:mod:`oapp_sumo.viz.figures`) and writes ``report.md``: the paper's
numbers next to ours, and a PASS/FAIL verdict per claim. It also runs the "paper timing"
variant (:func:`paper_timing`): the sensor range set so that the hidden car is first detected
at the paper's 13.96 s, under the assumption that an undetected car counts as hidden, and
reports its emergence time and alphas next to the nominal run's. With ``sweep=True`` the
scenario is rerun over the training and held-out variants of
:mod:`oapp_sumo.studies.paper.variants`; ``sweep/sweep.csv`` gets one row per variant and
planner and the report gives, per split, the share of variants in which each claim holds with
its 95 % Wilson interval; the sweep also runs the sensitivity study (:func:`sensitivity_tasks`):
every claim's share on the first :data:`N_SENSITIVITY` held-out variants with each free
parameter of the paper set at :data:`SENSITIVITY_FACTORS` times its value, written as
``sensitivity.csv`` and ``sensitivity.png``. Every number of the report is read back from the
runs' own ``summary.json`` and ``trace.csv``, which stay in the folder.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from oapp_sumo.config.resources import SCENARIOS_DIR
from oapp_sumo.config.run_folder import RunFolder, is_run_folder, read_run_folder
from oapp_sumo.config.scenario import Scenario, load_scenario
from oapp_sumo.exec.pool import (
    Background,
    Progress,
    default_workers,
    forks_now,
    run_tasks,
    start_in_background,
)
from oapp_sumo.studies.paper.variants import (
    Variant,
    apply_variant,
    heldout_variants,
    training_variants,
)

PAPER_SCENARIO = SCENARIOS_DIR / "paper-occlusion.yaml"
PLANNERS = ("pf-cs", "pf-sp", "pf-oapp")
LANE_WIDTH_M = 3.5

#: [s] the paper's time of emergence
PAPER_EMERGENCE_S = 13.96
#: [s] how close the paper-timing variant's emergence must come to the paper's
PAPER_TIMING_TOL_S = 0.2

#: multipliers of the sweep's sensitivity study (log-spaced by sqrt(2) around the paper set)
SENSITIVITY_FACTORS = (0.5, 0.71, 1.0, 1.41, 2.0)
#: held-out variants of the sweep's sensitivity study (the first ones of the held-out set)
N_SENSITIVITY = 6


def paper_timing_range_m(t_s: float = PAPER_EMERGENCE_S) -> float:
    """[m] the sensor range at which the hidden car's nearest point enters it at ``t_s``.

    From the paper's initial states at constant speed (Sec. IV): the ego's sensor at its
    front bumper, x = 10 + 2.25 m at 30 m/s; the hidden car's rear bumper at x = 115 - 2.25 m
    at 27 m/s, in the ego's lane once its two-lane change is over (lateral offset 0). The
    gap closes at 3 m/s: 100.5 - 3 t_s, 58.62 m at 13.96 s.
    """
    ego_sensor_x_m, ego_speed_mps = 10.0 + 2.25, 30.0
    hidden_rear_x_m, hidden_speed_mps = 115.0 - 2.25, 27.0
    return (hidden_rear_x_m - ego_sensor_x_m) - (ego_speed_mps - hidden_speed_mps) * t_s


#: [m] sensor range of the paper-timing variant
PAPER_TIMING_RANGE_M = round(paper_timing_range_m(), 2)
#: parameter overrides of the paper-timing variant (the assumption that goes with the range)
PAPER_TIMING_SET = {"perception.hidden_until_detected": True}

#: The numbers the paper reports (Sec. IV), per planner; None where it reports none.
PAPER: dict[str, dict[str, Any]] = {
    "max_lateral_deviation_m": {"pf-cs": 11.46, "pf-sp": 11.07, "pf-oapp": "none"},
    "min_speed_mps": {"pf-cs": None, "pf-sp": 27.12, "pf-oapp": 23.45},
    "emergence_time_s": {"pf-cs": 13.96, "pf-sp": 13.96, "pf-oapp": 13.96},
    "max_abs_sideslip_deg": {"pf-cs": 7.99, "pf-sp": 2.98, "pf-oapp": "about 0"},
    "max_abs_yaw_deg": {"pf-cs": "over 9", "pf-sp": 5.23, "pf-oapp": "under 0.5"},
    "steer_range_deg": {"pf-cs": "hits ±10", "pf-sp": "min -4.51", "pf-oapp": "-1.00 to 0.25"},
    "fx_after_emergence": {"pf-cs": "8.70 → 8.65", "pf-sp": "8.70 → 8.65", "pf-oapp": "→ 8.14"},
    "fy_range": {"pf-cs": "max 1.08", "pf-sp": "max 0.59", "pf-oapp": "-0.02 to 0.05"},
    "alpha1_at_emergence": {"pf-cs": None, "pf-sp": None, "pf-oapp": 1.33},
    "alpha2_at_emergence": {"pf-cs": None, "pf-sp": None, "pf-oapp": "about 0.4"},
    "local_minimum": {"pf-cs": "yes (trapped)", "pf-sp": None, "pf-oapp": None},
}


# --- claims --------------------------------------------------------------------------------
@dataclass(frozen=True)
class Claim:
    """A qualitative claim of the paper that our reproduction must show; ``reported``: a
    statement we report next to the claims (e.g. "PF-CS leaves the road"), not the paper's,
    shown as yes/no instead of PASS/FAIL."""

    key: str
    text: str
    planners: tuple[str, ...]
    check: Callable[[Mapping[str, RunFolder]], tuple[bool, str]]
    reported: bool = False


def _dev(r: RunFolder) -> float:
    return float(r.summary["max_lateral_deviation_m"])


def left_road_at_s(r: RunFolder) -> float | None:
    """[s] when the run's ego first was more than 0.9 m beyond the road's edge, or None.

    Summaries from before ``left_road_at_s`` existed: the last time of a ``left_road`` run.
    """
    s = r.summary
    if "left_road_at_s" in s:
        return None if s["left_road_at_s"] is None else float(s["left_road_at_s"])
    if s.get("end_reason") == "left_road" and len(r.time_s):
        return float(r.time_s[-1])
    return None


def _off_road_note(r: RunFolder) -> str:
    t = left_road_at_s(r)
    return "on the road throughout" if t is None else f"off the road from {t:.2f} s"


def _claim_swerve(planner: str) -> Callable[[Mapping[str, RunFolder]], tuple[bool, str]]:
    """The largest lateral deviation of the whole run, off the road included (the paper's
    11.46 m and 11.07 m lie beyond its road's far edge, 8.75 m from lane 0's centre)."""

    def check(runs: Mapping[str, RunFolder]) -> tuple[bool, str]:
        r = runs[planner]
        d = _dev(r)
        return d >= LANE_WIDTH_M, (
            f"max lateral deviation {d:.2f} m (needs ≥ {LANE_WIDTH_M}); {_off_road_note(r)}"
        )

    return check


def _claim_swerve_on_road(planner: str) -> Callable[[Mapping[str, RunFolder]], tuple[bool, str]]:
    """The earlier measure: the largest lateral deviation up to the step at which the ego was
    first 0.9 m beyond the edge (where a run with ``ego.off_road_end_m: 0.9`` ends)."""

    def check(runs: Mapping[str, RunFolder]) -> tuple[bool, str]:
        s = runs[planner].summary
        d = float(s.get("max_lateral_deviation_on_road_m", s["max_lateral_deviation_m"]))
        return d >= LANE_WIDTH_M, (
            f"max lateral deviation until it leaves the road {d:.2f} m (needs ≥ {LANE_WIDTH_M})"
        )

    return check


def _claim_leaves_road(planner: str) -> Callable[[Mapping[str, RunFolder]], tuple[bool, str]]:
    def check(runs: Mapping[str, RunFolder]) -> tuple[bool, str]:
        r = runs[planner]
        t = left_road_at_s(r)
        if t is None:
            return False, f"stays on the road (max lateral deviation {_dev(r):.2f} m)"
        side = "right" if r.at("d_m", t) < 0.0 else "left"
        return True, (
            f"leaves the road on the {side} at {t:.2f} s (end `{r.summary['end_reason']}`, "
            f"max lateral deviation {_dev(r):.2f} m)"
        )

    return check


def _oapp_in_lane(runs: Mapping[str, RunFolder]) -> tuple[bool, str]:
    d = _dev(runs["pf-oapp"])
    return d <= 0.5, f"max lateral deviation {d:.2f} m (needs ≤ 0.5)"


def _oapp_smooth(runs: Mapping[str, RunFolder]) -> tuple[bool, str]:
    s = runs["pf-oapp"].summary
    yaw, beta, steer = s["max_abs_yaw_deg"], s["max_abs_sideslip_deg"], s["max_abs_steer_deg"]
    ok = yaw <= 0.5 and beta <= 0.2 and steer <= 1.0
    return (
        ok,
        f"max abs yaw {yaw:.2f}° (≤ 0.5), sideslip {beta:.2f}° (≤ 0.2), "
        f"steering {steer:.2f}° (≤ 1)",
    )


def _cs_saturates(runs: Mapping[str, RunFolder]) -> tuple[bool, str]:
    s = runs["pf-cs"].summary
    steer = float(s["max_abs_steer_deg"])
    ok = float(s["steer_saturated_s"]) > 0.0  # time at the controller's hard limit
    return ok, f"max abs steering {steer:.2f}°, {s['steer_saturated_s']:.2f} s at the limit"


def _oapp_slower(runs: Mapping[str, RunFolder]) -> tuple[bool, str]:
    a, b = runs["pf-oapp"].summary["min_speed_mps"], runs["pf-sp"].summary["min_speed_mps"]
    return a < b, f"min speed PF-OAPP {a:.2f} m/s vs PF-SP {b:.2f} m/s"


def _min_speed_on_road_mps(r: RunFolder) -> float:
    """[m/s] the lowest speed up to the step the ego left the road (the whole run if never)."""
    t_off = left_road_at_s(r)
    if t_off is None:
        return float(r.summary["min_speed_mps"])
    return float(r.trace["speed_mps"][r.time_s <= t_off + 1e-9].min())


def _oapp_slower_on_road(runs: Mapping[str, RunFolder]) -> tuple[bool, str]:
    """The earlier measure of "PF-OAPP slows down more than PF-SP": each run's lowest speed
    until it leaves the road (off it, a spinning PF-SP slows for reasons of its own)."""
    a, b = _min_speed_on_road_mps(runs["pf-oapp"]), _min_speed_on_road_mps(runs["pf-sp"])
    return a < b, f"min speed on the road PF-OAPP {a:.2f} m/s vs PF-SP {b:.2f} m/s"


def _oapp_no_collision(runs: Mapping[str, RunFolder]) -> tuple[bool, str]:
    n = int(runs["pf-oapp"].summary["collisions"])
    return n == 0, f"{n} collision(s)"


def _alphas(runs: Mapping[str, RunFolder]) -> tuple[bool, str]:
    r = runs["pf-oapp"]
    t = r.emergence_s
    if t is None:
        return False, "no emergence from the blind area"
    a1, a2 = r.at("alpha1", t), r.at("alpha2", t)
    return (
        a1 > 1.0 and a2 < 0.5,
        f"at t = {t:.2f} s: alpha1 {a1:.3f} (> 1), alpha2 {a2:.3f} (< 0.5)",
    )


CLAIMS: tuple[Claim, ...] = (
    Claim(
        "cs_swerves",
        "PF-CS deviates laterally by a lane or more (off the road included, as in the paper)",
        ("pf-cs",),
        _claim_swerve("pf-cs"),
    ),
    Claim(
        "sp_swerves",
        "PF-SP deviates laterally by a lane or more (off the road included, as in the paper)",
        ("pf-sp",),
        _claim_swerve("pf-sp"),
    ),
    Claim("oapp_in_lane", "PF-OAPP stays in its lane (≤ 0.5 m)", ("pf-oapp",), _oapp_in_lane),
    Claim(
        "oapp_smooth",
        "PF-OAPP is smooth: abs yaw ≤ 0.5°, sideslip ≤ 0.2°, steering ≤ 1°",
        ("pf-oapp",),
        _oapp_smooth,
    ),
    Claim("cs_saturates", "PF-CS reaches the ±10° steering limit", ("pf-cs",), _cs_saturates),
    Claim("oapp_slower", "PF-OAPP slows down more than PF-SP", ("pf-oapp", "pf-sp"), _oapp_slower),
    Claim("oapp_no_collision", "PF-OAPP collides with nothing", ("pf-oapp",), _oapp_no_collision),
    Claim("alphas", "At emergence alpha1 > 1 and alpha2 < 0.5", ("pf-oapp",), _alphas),
    *(
        Claim(
            f"{k}_leaves_road",
            f"{name} leaves the road (centre > 0.9 m beyond the edge line; reported)",
            (p,),
            _claim_leaves_road(p),
            reported=True,
        )
        for k, p, name in (
            ("cs", "pf-cs", "PF-CS"),
            ("sp", "pf-sp", "PF-SP"),
            ("oapp", "pf-oapp", "PF-OAPP"),
        )
    ),
    *(
        Claim(
            f"{k}_swerves_on_road",
            f"{name} deviates by a lane or more before it leaves the road (the earlier "
            "measure; reported)",
            (p,),
            _claim_swerve_on_road(p),
            reported=True,
        )
        for k, p, name in (("cs", "pf-cs", "PF-CS"), ("sp", "pf-sp", "PF-SP"))
    ),
    Claim(
        "oapp_slower_on_road",
        "PF-OAPP slows down more than PF-SP, each until it leaves the road (the earlier "
        "measure; reported)",
        ("pf-oapp", "pf-sp"),
        _oapp_slower_on_road,
        reported=True,
    ),
)


#: the report's note under the claims table (``{end}``: the scenario's road-departure end)
OFF_ROAD_NOTE = (
    'The two "deviates laterally" claims take the largest lateral deviation of the whole '
    "run, off the road included, as the paper does (its 11.46 m and 11.07 m lie beyond its "
    "road's far edge). The \"leaves the road\" lines say whether and when each planner's "
    "centre was first more than 0.9 m beyond the road's edge line, and the \"before it "
    'leaves the road" lines give the earlier measure (the run ending there), so an '
    "excursion off the road is never taken for a lane change. Road-departure end of these "
    "runs: {end}."
)


def _off_road_setting(scenario: Scenario) -> str:
    """The scenario's ``ego.off_road_end_m`` in words."""
    m = scenario.ego.off_road_end_m
    if m is None:
        return "none (`ego.off_road_end_m: null`)"
    return f"{m:g} m beyond the edge (`ego.off_road_end_m: {m:g}`)"


def verdict_word(claim: Claim, ok: bool) -> str:
    """PASS/FAIL for a claim of the paper, yes/no for a reported statement."""
    if claim.reported:
        return "yes" if ok else "no"
    return "PASS" if ok else "FAIL"


def check_claims(runs: Mapping[str, RunFolder]) -> dict[str, tuple[bool, str]]:
    """Verdict and evidence of every claim on one set of three runs."""
    out = {}
    for c in CLAIMS:
        try:
            out[c.key] = c.check(runs)
        except (KeyError, TypeError, ValueError) as exc:  # a run missing or failed
            out[c.key] = (False, f"not evaluable: {exc}")
    return out


# --- running -------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Task:
    scenario: Scenario
    planner: str
    out_dir: Path
    record_encounter: bool


def _run_task(task: _Task) -> dict[str, Any]:
    from oapp_sumo.sim.runner import RunJob, run_job

    callbacks: tuple[Any, ...] = ()
    if task.record_encounter:
        from oapp_sumo.sim.recording import EncounterRecorder

        callbacks = (EncounterRecorder,)
    summary, _ = run_job(RunJob(task.scenario, task.planner, task.out_dir, callbacks=callbacks))
    return summary


def _preload_runs() -> None:
    """Import what a run needs here, once, so that the runs forked from this process have it
    (not where they would be new interpreters, which import it themselves)."""
    if not forks_now():
        return
    from oapp_sumo.sim import recording, runner, sumo_adapter  # noqa: F401

    sumo_adapter.preload()


def _run_all(
    tasks: Sequence[_Task],
    workers: int,
    progress: bool,
    desc: str,
    after: tuple[int, Callable[[], None]] | None = None,
) -> dict[Path, str | None]:
    """Run tasks, one fresh process each; returns folder -> error text (None: success).

    A failed run is recorded (``error.txt`` in its folder) and the others go on. With
    ``after = (n, fn)``, ``fn()`` is called once the first ``n`` tasks have ended (while the
    others may still run), at the latest when all have.
    """
    errors: dict[Path, str | None] = {}
    bar = Progress(desc=desc, leave=False) if progress else None
    waiting = set(range(after[0])) if after is not None else set()
    called = False
    for res in run_tasks(_run_task, tasks, workers=workers, progress=bar):
        errors[res.arg.out_dir] = res.error
        if res.error is not None:  # recorded, the study goes on
            res.arg.out_dir.mkdir(parents=True, exist_ok=True)
            (res.arg.out_dir / "error.txt").write_text(res.error + "\n", encoding="utf-8")
        waiting.discard(res.index)
        if after is not None and not waiting and not called:
            called = True
            after[1]()
    if after is not None and not called:
        after[1]()
    return errors


#: the figures drawn in each of two processes (about equal drawing times: 2.3-2.4 s of CPU)
FIGURE_GROUPS = (("gif", "fig5", "fig8", "fig9"), ("fig2", "fig3", "fig4", "fig6", "fig7"))


def _draw_figures(job: tuple[Path, Path, tuple[str, ...]]) -> dict[str, Path]:
    """The figures ``job[2]`` into ``job[0]`` from the nominal runs in ``job[1]``."""
    from oapp_sumo.viz.figures import make_all

    out_dir, runs_dir, keys = job
    return make_all(out_dir, _read_set(runs_dir), keys)


class _FigureDrawing:
    """The paper's figures, drawn from the nominal runs in two processes of their own while
    the other runs go on (so this process keeps one thread, and its runs may be forks of it:
    then the drawing processes also have matplotlib, imported here once)."""

    def __init__(self, out_dir: Path, runs_dir: Path) -> None:
        self._folders = (out_dir, runs_dir)
        self._drawing: list[Background] = []
        self._error: str | None = "not started"

    def start(self) -> None:
        try:
            from oapp_sumo.viz import figures  # noqa: F401  (once, for both)
        except Exception as exc:  # the report says so; the runs go on
            self._error = f"{type(exc).__name__}: {exc}"
            return
        self._error = None
        for keys in FIGURE_GROUPS:
            self._drawing.append(start_in_background(_draw_figures, (*self._folders, keys)))

    def result(self) -> tuple[dict[str, Path], str | None]:
        """Wait for the drawing: the figures (key -> file) and why they were not drawn."""
        if self._error is not None:
            return {}, self._error
        drawn: dict[str, Path] = {}
        errors = []
        for res in [d.result() for d in self._drawing]:
            drawn.update(res.value or {})
            if res.error:
                errors.append(res.error)
        from oapp_sumo.viz.figures import FIGURES

        figures = {k: drawn[k] for k in FIGURES if k in drawn}  # in the paper's order
        return figures, "; ".join(errors) or None

    def kill(self) -> None:
        """Abandon the drawing (an interrupted reproduction)."""
        for d in self._drawing:
            d.kill()


@dataclass(frozen=True)
class Reproduction:
    """What :func:`reproduce` made: the report's path, the nominal runs and each claim's verdict."""

    report: Path
    runs: Mapping[str, RunFolder]
    verdicts: Mapping[str, tuple[bool, str]]

    @property
    def passed(self) -> int:
        """How many of the paper's claims hold (the reported statements not counted)."""
        return sum(1 for c in CLAIMS if not c.reported and self.verdicts[c.key][0])

    @property
    def claims(self) -> int:
        """How many of the paper's claims there are (the reported statements not counted)."""
        return sum(1 for c in CLAIMS if not c.reported)


def _read_set(folder: Path) -> dict[str, RunFolder]:
    runs = {}
    for p in PLANNERS:
        if is_run_folder(folder / p):
            runs[p] = read_run_folder(folder / p, p)
    return runs


def reproduce(
    out_dir: Path,
    *,
    sweep: bool = False,
    workers: int | None = None,
    progress: bool = True,
    scenario_path: Path = PAPER_SCENARIO,
    variants: Sequence[Variant] | None = None,
    sensitivity_variants: int = N_SENSITIVITY,
) -> Reproduction:
    """Run the reproduction into ``out_dir``; returns where the report is and its verdicts.

    With ``sweep``, the sensitivity study runs on the first ``sensitivity_variants`` held-out
    variants of the sweep (0: none; without held-out variants, the first of ``variants``).
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    workers = workers or default_workers()
    base = load_scenario(scenario_path)
    runs_dir = out_dir / "runs"
    tasks = [_Task(base, f"paper-{p}", runs_dir / p, True) for p in PLANNERS]
    timing_dir = out_dir / "paper-timing"
    timing_sc, timing_sets = paper_timing(base, timing_dir / "sets")
    tasks += [_Task(timing_sc, str(timing_sets[p]), timing_dir / p, False) for p in PLANNERS]
    # The figures need the nominal runs only: drawn (two processes) while the paper-timing
    # runs run.
    drawing = _FigureDrawing(out_dir, runs_dir)
    _preload_runs()
    try:
        errors = _run_all(
            tasks, workers, progress, "reproduce", after=(len(PLANNERS), drawing.start)
        )
        runs = _read_set(runs_dir)
        timing_runs = _read_set(timing_dir)
        figures, figure_error = drawing.result()
    except BaseException:
        drawing.kill()
        raise

    sweep_rows: list[dict[str, Any]] | None = None
    sens: Sensitivity | None = None
    if sweep:
        variants = (
            tuple(variants) if variants is not None else training_variants() + heldout_variants()
        )
        sweep_dir = out_dir / "sweep"
        vtasks = []
        for v in variants:
            sc = apply_variant(base, v, sweep_dir / v.name / "inputs")
            vtasks += [_Task(sc, f"paper-{p}", sweep_dir / v.name / p, False) for p in PLANNERS]
        sens_variants = _sensitivity_variants(variants, sensitivity_variants)
        sens_points = sensitivity_points() if sens_variants else []
        sens_dir = out_dir / "sensitivity"
        vtasks += sensitivity_tasks(base, sens_points, sens_variants, sens_dir)
        errors.update(_run_all(vtasks, workers, progress, "sweep"))
        if sens_variants:
            sens = _write_sensitivity(
                out_dir,
                sensitivity_rows(sens_points, sens_variants, sens_dir, sweep_dir),
                sens_variants,
            )
        sweep_rows = []
        for v in variants:
            vr = _read_set(sweep_dir / v.name)
            row: dict[str, Any] = {"variant": v, "runs": vr}
            row["claims"] = check_claims(vr)
            sweep_rows.append(row)
        _write_sweep_csv(sweep_dir / "sweep.csv", sweep_rows)

    report = out_dir / "report.md"
    report.write_text(
        render_report(
            base, runs, figures, out_dir, errors, sweep_rows, figure_error, timing_runs, sens
        ),
        encoding="utf-8",
    )
    return Reproduction(report, runs, check_claims(runs))


# --- sensitivity ---------------------------------------------------------------------------
@dataclass(frozen=True)
class SensitivityPoint:
    """One free parameter at ``factor`` times its paper-set value (the others unchanged)."""

    parameter: str
    factor: float
    value: float

    @property
    def name(self) -> str:
        """Folder name of the point, e.g. ``field.obstacle_amplitude-x0.71``."""
        return f"{self.parameter}-x{self.factor:g}"


def sensitivity_points(
    factors: Sequence[float] = SENSITIVITY_FACTORS,
) -> list[SensitivityPoint]:
    """Every free parameter (:data:`~oapp_sumo.studies.paper.calibrate.FREE`) at every factor,
    its value rounded to 3 significant digits (factor 1: the paper set's value itself)."""
    from oapp_sumo.studies.paper.calibrate import FREE, _round, paper_values

    centre = paper_values()
    return [
        SensitivityPoint(p.path, f, centre[p.path] if f == 1.0 else _round(centre[p.path] * f))
        for p in FREE
        for f in factors
    ]


def _sensitivity_variants(variants: Sequence[Variant], n: int) -> tuple[Variant, ...]:
    """The first ``n`` held-out variants of ``variants`` (the first ``n`` if none is held out)."""
    held = [v for v in variants if v.split == "held-out"]
    return tuple((held or list(variants))[: max(n, 0)])


def sensitivity_tasks(
    base: Scenario,
    points: Sequence[SensitivityPoint],
    variants: Sequence[Variant],
    sens_dir: Path,
) -> list[_Task]:
    """Runs of the sensitivity study: every point but factor 1 (the sweep's own runs are the
    paper set), every variant, every planner, in ``sens_dir/<point>/<variant>/<planner>``."""
    from oapp_sumo.studies.paper.calibrate import write_parameter_sets

    tasks = []
    for pt in points:
        if pt.factor == 1.0:
            continue
        sets = write_parameter_sets(sens_dir / pt.name / "sets", {pt.parameter: pt.value})
        for v in variants:
            sc = apply_variant(base, v, sens_dir / pt.name / v.name / "inputs")
            tasks += [
                _Task(sc, str(sets[p]), sens_dir / pt.name / v.name / p, False) for p in PLANNERS
            ]
    return tasks


def claim_shares(sets: Sequence[Mapping[str, RunFolder]]) -> dict[str, float]:
    """claim key -> share [0, 1] of the run sets (one per variant) in which the claim holds."""
    verdicts = [check_claims(runs) for runs in sets]
    return {c.key: sum(1 for vd in verdicts if vd[c.key][0]) / len(verdicts) for c in CLAIMS}


def sensitivity_rows(
    points: Sequence[SensitivityPoint],
    variants: Sequence[Variant],
    sens_dir: Path,
    sweep_dir: Path,
) -> list[dict[str, Any]]:
    """One row per point: ``parameter``, ``factor``, ``value`` and every claim's share over
    ``variants``; factor 1 is read from the sweep's runs, the others from ``sens_dir``."""
    rows = []
    for pt in points:
        folder = sweep_dir if pt.factor == 1.0 else sens_dir / pt.name
        shares = claim_shares([_read_set(folder / v.name) for v in variants])
        rows.append({"parameter": pt.parameter, "factor": pt.factor, "value": pt.value, **shares})
    return rows


@dataclass(frozen=True)
class Sensitivity:
    """The sweep's sensitivity study: its rows, variants and figure (None: not drawn, why)."""

    rows: Sequence[Mapping[str, Any]]
    variants: tuple[str, ...]
    figure: Path | None
    figure_error: str | None = None


def _write_sensitivity(
    out_dir: Path, rows: Sequence[Mapping[str, Any]], variants: Sequence[Variant]
) -> Sensitivity:
    """``sensitivity.csv`` and ``sensitivity.png`` in ``out_dir``."""
    with (out_dir / "sensitivity.csv").open("w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    names = tuple(v.name for v in variants)
    try:
        from oapp_sumo.viz.sensitivity import sensitivity_figure

        png = sensitivity_figure(
            rows,
            out_dir / "sensitivity.png",
            names,
            {c.key: c.text for c in CLAIMS},
            dashed={c.key for c in CLAIMS if c.reported},
        )
    except Exception as exc:  # the report still gets written
        return Sensitivity(rows, names, None, f"{type(exc).__name__}: {exc}")
    return Sensitivity(rows, names, png)


def paper_timing(base: Scenario, sets_dir: Path) -> tuple[Scenario, dict[str, Path]]:
    """The paper-timing variant: ``base`` with the sensor range :data:`PAPER_TIMING_RANGE_M`
    and the paper sets with :data:`PAPER_TIMING_SET` (written into ``sets_dir``)."""
    from oapp_sumo.studies.paper.calibrate import write_parameter_sets

    sc = replace(base, sensor=replace(base.sensor, range_m=PAPER_TIMING_RANGE_M))
    return sc, write_parameter_sets(sets_dir, PAPER_TIMING_SET)


VARIANT_FIELDS = (
    "start_shift_s",
    "lateral_speed_mps",
    "ego_dv_mps",
    "occluder_dv_mps",
    "hidden_dv_mps",
)


def _scalar_metrics(rows: Sequence[dict[str, Any]]) -> list[str]:
    """Every summary key holding a number, bool or string (lists and mappings left out)."""
    keys: dict[str, None] = {}
    for r in rows:
        for run in r["runs"].values():
            for k, v in run.summary.items():
                if v is None or isinstance(v, (bool, int, float, str)):
                    keys.setdefault(k)
    return list(keys)


def _write_sweep_csv(path: Path, rows: Sequence[dict[str, Any]]) -> None:
    """``sweep.csv``: one row per variant and planner (a failed run: empty metrics).

    Columns: ``split``, ``variant``, the variant's inputs, ``planner``, ``first_emergence_s``,
    every scalar summary metric, and ``claim.<key>`` (1/0: the claim holds in this variant;
    the same on the variant's three rows).
    """
    fixed = ["split", "variant", *VARIANT_FIELDS, "planner", "first_emergence_s"]
    metrics = [m for m in _scalar_metrics(rows) if m not in fixed]  # summary's "planner" too
    head = [*fixed, *metrics]
    head += [f"claim.{c.key}" for c in CLAIMS]
    with path.open("w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(head)
        for r in rows:
            v: Variant = r["variant"]
            for p in PLANNERS:
                run = r["runs"].get(p)
                s = run.summary if run is not None else {}
                em = run.emergence_s if run is not None else None
                line: list[Any] = [v.split, v.name, *(getattr(v, k) for k in VARIANT_FIELDS), p]
                line.append("" if em is None else em)
                line += ["" if s.get(m) is None else s.get(m) for m in metrics]
                line += [int(r["claims"][c.key][0]) for c in CLAIMS]
                w.writerow(line)


def wilson_interval(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95 % Wilson score interval of a share ``k / n`` (``(nan, nan)`` for n = 0)."""
    if n == 0:
        return float("nan"), float("nan")
    p = k / n
    den = 1.0 + z * z / n
    mid = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1.0 - p) / n + z * z / (4 * n * n)) / den
    return max(0.0, mid - half), min(1.0, mid + half)


# --- the report ----------------------------------------------------------------------------
def _f(x: Any, nd: int = 2) -> str:
    if x is None:
        return "–"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, float):
        return "–" if math.isnan(x) else f"{x:.{nd}f}"
    return str(x)


def _ours(r: RunFolder) -> dict[str, str]:
    s, t_em = r.summary, r.emergence_s
    steer = r.trace["steer_deg"]
    fx_after, fy = r.after("fx", t_em), r.trace["fy"]
    a1 = r.at("alpha1", t_em) if t_em is not None else float("nan")
    a2 = r.at("alpha2", t_em) if t_em is not None else float("nan")
    fx0 = r.at("fx", t_em) if t_em is not None else float("nan")
    return {
        "max_lateral_deviation_m": _f(s["max_lateral_deviation_m"]),
        "min_speed_mps": _f(s["min_speed_mps"]),
        "emergence_time_s": _f(t_em),
        "max_abs_sideslip_deg": _f(s["max_abs_sideslip_deg"]),
        "max_abs_yaw_deg": _f(s["max_abs_yaw_deg"]),
        "steer_range_deg": f"{steer.min():.2f} to {steer.max():.2f}" if steer.size else "–",
        "fx_after_emergence": f"{fx0:.2f} → min {fx_after.min():.2f}" if fx_after.size else "–",
        "fy_range": f"{fy.min():.2f} to {fy.max():.2f}" if fy.size else "–",
        "alpha1_at_emergence": _f(a1, 3) if r.name == "pf-oapp" else "(1: off)",
        "alpha2_at_emergence": _f(a2, 3) if r.name == "pf-oapp" else "(1: off)",
        "local_minimum": _f(bool(s["local_minimum"])),
    }


ROW_LABELS = {
    "max_lateral_deviation_m": "max lateral deviation [m]",
    "min_speed_mps": "min longitudinal speed [m/s]",
    "emergence_time_s": "time of emergence [s]",
    "max_abs_sideslip_deg": "max abs sideslip [deg]",
    "max_abs_yaw_deg": "max abs yaw [deg]",
    "steer_range_deg": "front steering range [deg]",
    "fx_after_emergence": "longitudinal virtual force F_x after emergence",
    "fy_range": "lateral virtual force F_y range",
    "alpha1_at_emergence": "alpha1 at emergence",
    "alpha2_at_emergence": "alpha2 at emergence",
    "local_minimum": "trapped in a local minimum",
}

FIGURE_TITLES = {
    "fig2": "Fig. 2 — universal potential field of the road and one obstacle",
    "fig3": "Fig. 3 — the scenario with the blind area",
    "fig4": "Fig. 4 — virtual forces at emergence, conventional PF vs PF-OAPP",
    "fig5": "Fig. 5 — trajectories",
    "fig6": "Fig. 6 — sideslip, yaw, front steering and speed",
    "fig7": "Fig. 7 — longitudinal and lateral virtual force",
    "fig8": "Fig. 8 — alpha1 and alpha2 of PF-OAPP",
    "fig9": "Fig. 9 — occlusion flag",
    "gif": "Animated top-down view of the encounter",
}


def render_report(
    scenario: Scenario,
    runs: Mapping[str, RunFolder],
    figures: Mapping[str, Path],
    out_dir: Path,
    errors: Mapping[Path, str | None],
    sweep_rows: Sequence[dict[str, Any]] | None,
    figure_error: str | None = None,
    timing_runs: Mapping[str, RunFolder] | None = None,
    sensitivity: Sensitivity | None = None,
) -> str:
    """``report.md``: the paper's numbers next to ours, claims, paper timing, sweep,
    sensitivity, figures."""
    lines = [
        "# Reproduction of PF-OAPP (Lin et al.) in SUMO",
        "",
        f"Scenario `{scenario.name}`, seed {scenario.seed}, step {scenario.step_length_s} s, "
        f"{scenario.duration_s} s. Every number below is read from the runs' own "
        "`summary.json` and `trace.csv` in `runs/<planner>/`.",
        "",
    ]
    failed = {k: v for k, v in errors.items() if v}
    if failed:
        lines += ["**Failed runs** (recorded in their folders as `error.txt`):", ""]
        lines += [f"- `{k.relative_to(out_dir)}`: {v}" for k, v in sorted(failed.items())]
        lines.append("")
    lines += ["## Paper vs ours", ""]
    head = "| quantity | " + " | ".join(f"paper {p} | ours {p}" for p in PLANNERS) + " |"
    lines += [head, "|---" * (1 + 2 * len(PLANNERS)) + "|"]
    ours = {p: _ours(runs[p]) for p in PLANNERS if p in runs}
    for key, label in ROW_LABELS.items():
        cells = []
        for p in PLANNERS:
            cells.append(_f(PAPER[key][p]))
            cells.append(ours[p][key] if p in ours else "(run failed)")
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "Extra (ours only): "
        + "; ".join(
            f"{p}: collisions {runs[p].summary['collisions']}, min TTC "
            f"{_f(runs[p].summary.get('min_ttc_s'))} s, RSS violation "
            f"{_f(runs[p].summary['rss_violation_s'])} s, end `{runs[p].summary['end_reason']}`"
            for p in PLANNERS
            if p in runs
        ),
        "",
        "## Claims",
        "",
        "| claim | verdict | evidence |",
        "|---|---|---|",
    ]
    verdicts = check_claims(runs)
    for c in CLAIMS:
        ok, why = verdicts[c.key]
        lines.append(f"| {c.text} | {verdict_word(c, ok)} | {why} |")
    lines += [
        "",
        OFF_ROAD_NOTE.format(end=_off_road_setting(scenario)),
        "",
    ]
    if timing_runs is not None:
        lines += _render_timing(runs, timing_runs)
    if sweep_rows is not None:
        lines += _render_sweep(sweep_rows)
    if sensitivity is not None:
        lines += _render_sensitivity(sensitivity, out_dir)
    lines += ["## Figures", ""]
    if figure_error:
        lines += [f"Figures could not be drawn: {figure_error}", ""]
    for key, path in figures.items():
        title = next((v for k, v in FIGURE_TITLES.items() if key.startswith(k)), key)
        rel = Path(path).resolve().relative_to(out_dir.resolve())
        lines += [f"### {title}", "", f"![{title}]({rel.as_posix()})", ""]
    lines += [
        "## Notes",
        "",
        "- The nominal emergence time differs from the paper's 13.96 s by construction: with "
        "the paper's initial positions and speeds the hidden car cannot stay inside the "
        "occluder's blind area after about 9.3–9.8 s (the occluder's shadow no longer covers "
        "lane 2 at the hidden car's distance), so it emerges shortly after its lane change "
        "starts. The paper-timing variant above tests the one hypothesis that gives 13.96 s. "
        "See docs/reproduction.md.",
        "- The paper's lateral deviations (11.46 m, 11.07 m) exceed the 8.75 m from the "
        "centre of the first lane to the far edge of its three-lane road (3.5 m lanes; "
        "9.38 m with 3.75 m lanes): its cars drove on off the road. The paper scenario "
        "therefore sets `ego.off_road_end_m: null` (leaving the road does not end the run), "
        "and the report says per planner whether and when it left the road. Our deviation "
        "is the largest distance of the ego's centre from the centre of the lane it "
        "started in.",
        "",
    ]
    return "\n".join(lines)


def _alpha_at_emergence(r: RunFolder | None) -> tuple[float | None, float, float]:
    """(first emergence [s] or None, alpha1, alpha2 there; NaN without an emergence)."""
    if r is None or r.emergence_s is None:
        return None, float("nan"), float("nan")
    t = r.emergence_s
    return t, r.at("alpha1", t), r.at("alpha2", t)


def _render_timing(runs: Mapping[str, RunFolder], timing: Mapping[str, RunFolder]) -> list[str]:
    lines = [
        "## Paper timing",
        "",
        f"Assumption (not in the paper): detection also needs a range of "
        f"{PAPER_TIMING_RANGE_M:.2f} m, the distance at which the hidden car's nearest point, "
        f"from the paper's initial states at constant speeds, is reached at "
        f"{PAPER_EMERGENCE_S} s; and a car hidden by the occluder counts as hidden until it is "
        "first detected (`perception.hidden_until_detected: true`), so its detection is an "
        "emergence. Same planners and parameters as the nominal run otherwise; runs in "
        "`paper-timing/<planner>/`.",
        "",
        f"| planner | emergence, nominal [s] | emergence, paper timing [s] | "
        f"within {PAPER_TIMING_TOL_S} s of {PAPER_EMERGENCE_S} s |",
        "|---|---|---|---|",
    ]
    for p in PLANNERS:
        tn = runs[p].emergence_s if p in runs else None
        tt = timing[p].emergence_s if p in timing else None
        ok = tt is not None and abs(tt - PAPER_EMERGENCE_S) <= PAPER_TIMING_TOL_S + 1e-9
        within = "–" if tt is None else f"{'yes' if ok else 'no'} ({tt - PAPER_EMERGENCE_S:+.2f} s)"
        lines.append(f"| {p} | {_f(tn)} | {_f(tt)} | {within} |")
    _, a1n, a2n = _alpha_at_emergence(runs.get("pf-oapp"))
    _, a1t, a2t = _alpha_at_emergence(timing.get("pf-oapp"))

    def closer(nominal: float, timed: float, paper: float) -> str:
        if math.isnan(nominal) or math.isnan(timed):
            return "–"
        return "paper timing" if abs(timed - paper) < abs(nominal - paper) else "nominal"

    lines += [
        "",
        "| PF-OAPP at emergence | paper | nominal | paper timing | closer to the paper |",
        "|---|---|---|---|---|",
        f"| alpha1 | 1.33 | {_f(a1n, 3)} | {_f(a1t, 3)} | {closer(a1n, a1t, 1.33)} |",
        f"| alpha2 | about 0.4 | {_f(a2n, 3)} | {_f(a2t, 3)} | {closer(a2n, a2t, 0.4)} |",
        "",
        "| claim | nominal | paper timing |",
        "|---|---|---|",
    ]
    vn, vt = check_claims(runs), check_claims(timing)
    for c in CLAIMS:
        lines.append(
            f"| {c.text} | {verdict_word(c, vn[c.key][0])} | "
            f"{verdict_word(c, vt[c.key][0])}: {vt[c.key][1]} |"
        )
    lines.append("")
    return lines


def sweep_shares(rows: Sequence[dict[str, Any]]) -> dict[str, dict[str, tuple[int, int]]]:
    """split -> claim key -> (variants where it holds, variants), over ``rows``."""
    out: dict[str, dict[str, tuple[int, int]]] = {}
    for split in dict.fromkeys(r["variant"].split for r in rows):
        sel = [r for r in rows if r["variant"].split == split]
        out[split] = {
            c.key: (sum(1 for r in sel if r["claims"][c.key][0]), len(sel)) for c in CLAIMS
        }
    return out


def _render_sweep(rows: Sequence[dict[str, Any]]) -> list[str]:
    n = len(rows)
    shares = sweep_shares(rows)
    splits = list(shares)
    names = {s or "(no split)": s for s in splits}
    lines = [
        f"## Robustness sweep ({n} variants)",
        "",
        "Each variant shifts the hidden car's lane-change start (−1.5 to +1.5 s), sets its "
        "lateral speed (1.5 to 3 m/s) and offsets the initial speeds of ego, occluder and "
        "hidden car (−1 to +1 m/s each). The training set (calibration of the free parameters, "
        "`reproduce --calibrate`) and the held-out set (never seen by the calibration) are Latin "
        "hypercubes drawn by different seeds (`oapp_sumo/studies/paper/variants.py`); the "
        "parameters in `controllers/paper/*.yaml` are the same for all. Intervals: 95 % Wilson. "
        "Per variant and planner: `sweep/sweep.csv`.",
        "",
        "| claim | " + " | ".join(f"{label}" for label in names) + " |",
        "|---|" + "---|" * len(names),
    ]
    for c in CLAIMS:
        cells = []
        for split in splits:
            k, m = shares[split][c.key]
            lo, hi = wilson_interval(k, m)
            cells.append(f"{k}/{m} ({100.0 * k / m:.0f} %, {100 * lo:.0f}–{100 * hi:.0f} %)")
        lines.append(f"| {c.text} | " + " | ".join(cells) + " |")
    lines += ["", "| planner | runs | collisions | runs with a collision | failed runs |"]
    lines.append("|---|---|---|---|---|")
    for p in PLANNERS:
        got = [r["runs"][p] for r in rows if p in r["runs"]]
        coll = [int(g.summary["collisions"]) for g in got]
        lines.append(
            f"| {p} | {len(got)} | {sum(coll)} | {sum(1 for c in coll if c)} | {n - len(got)} |"
        )
    lines.append("")
    return lines


def _render_sensitivity(sens: Sensitivity, out_dir: Path) -> list[str]:
    n = len(sens.variants)
    keys = [c.key for c in CLAIMS]
    factors = ", ".join(f"{f:g}" for f in dict.fromkeys(r["factor"] for r in sens.rows))
    lines = [
        f"## Sensitivity ({n} held-out variants)",
        "",
        f"Each free parameter of the paper set at {factors} times its value, the others "
        f"unchanged, all three planners, on the held-out variants {', '.join(sens.variants)}. "
        "Factor 1 is the sweep's own runs; the others are in "
        "`sensitivity/<parameter>-x<factor>/<variant>/<planner>/`. Each cell: the number of "
        f"the {n} variants in which the claim holds. Data: `sensitivity.csv` (shares 0–1).",
        "",
    ]
    if sens.figure is not None:
        rel = Path(sens.figure).resolve().relative_to(out_dir.resolve()).as_posix()
        lines += [f"![Sensitivity of the claims to the free parameters]({rel})", ""]
    else:
        lines += [f"The figure could not be drawn: {sens.figure_error}", ""]
    lines += [
        "| parameter | factor | value | " + " | ".join(f"`{k}`" for k in keys) + " |",
        "|---|---|---|" + "---|" * len(keys),
    ]
    for r in sens.rows:
        cells = [f"{round(r[k] * n)}" for k in keys]
        lines.append(
            f"| `{r['parameter']}` | {r['factor']:g} | {r['value']:g} | " + " | ".join(cells) + " |"
        )
    lines += ["", "Claims: " + "; ".join(f"`{c.key}`: {c.text}" for c in CLAIMS) + ".", ""]
    return lines
