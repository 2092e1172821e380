"""What the benchmarks run in fresh processes (libsumo runs one simulation per process)."""

from __future__ import annotations

import subprocess
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

#: the generated freeway: lanes, lane density [veh/km/lane] and speed limit [m/s]
LANES = 4
DENSITY_VEH_PER_KM_LANE = 25.0
SPEED_LIMIT_MPS = 33.33


def write_freeway(
    folder: Path,
    vehicles: int,
    lanes: int = LANES,
    density_veh_per_km_lane: float = DENSITY_VEH_PER_KM_LANE,
    depart_speed_mps: float = 20.0,
) -> Path:
    """A user's SUMO configuration: a straight freeway of ``lanes`` lanes (four by default)
    long enough to hold ``vehicles`` cars at ``density_veh_per_km_lane`` (25 by default), all
    of them on the road from the first step (the ego, ``ego``, a third of the way along; all
    at ``depart_speed_mps``, 20 by default, slow enough that every one fits in its gap),
    0.1 s steps; returns the .sumocfg."""
    import sumolib

    folder.mkdir(parents=True, exist_ok=True)
    length = max(2000.0, vehicles / (lanes * density_veh_per_km_lane) * 1000.0)
    (folder / "f.nod.xml").write_text(
        f'<nodes><node id="a" x="0" y="0"/><node id="b" x="{length:.1f}" y="0"/></nodes>\n'
    )
    (folder / "f.edg.xml").write_text(
        f'<edges><edge id="road" from="a" to="b" numLanes="{lanes}" '
        f'speed="{SPEED_LIMIT_MPS}"/></edges>\n'
    )
    subprocess.run(
        [
            sumolib.checkBinary("netconvert"),
            "-n",
            "f.nod.xml",
            "-e",
            "f.edg.xml",
            "-o",
            "f.net.xml",
            "--no-turnarounds",
        ],
        cwd=folder,
        check=True,
        capture_output=True,
    )
    per_lane = -(-(vehicles - 1) // lanes)
    spacing = (length - 20.0) / max(per_lane, 1)
    ego_pos = length / 3.0
    rows = []
    k = 0
    for i in range(per_lane):
        for lane in range(lanes):
            if k >= vehicles - 1:
                break
            pos = 10.0 + i * spacing + lane * spacing / lanes
            k += 1
            if lane == 1 and abs(pos - ego_pos) < 40.0:
                continue  # room for the ego to depart
            rows.append((pos, lane, f"h{k}"))
    rows.append((ego_pos, 1, "ego"))
    rows.sort()
    lines = [
        "<routes>",
        '  <vType id="car" length="4.5" width="1.8" maxSpeed="36"/>',
        '  <route id="r" edges="road"/>',
    ]
    for pos, lane, vid in rows:
        lines.append(
            f'  <vehicle id="{vid}" type="car" route="r" depart="0" departLane="{lane}" '
            f'departPos="{pos:.2f}" departSpeed="{depart_speed_mps:g}"/>'
        )
    lines.append("</routes>")
    (folder / "f.rou.xml").write_text("\n".join(lines) + "\n")
    cfg = folder / "freeway.sumocfg"
    cfg.write_text(
        '<configuration>\n  <input><net-file value="f.net.xml"/><route-files value="f.rou.xml"/>'
        '</input>\n  <time><begin value="0"/><end value="3600"/><step-length value="0.1"/>'
        "</time>\n</configuration>\n"
    )
    return cfg


def pure_sumo_steps(job: tuple[str, int, int]) -> dict[str, Any]:
    """SUMO alone on the configuration (console quiet, as in a run): wall and CPU time of
    steps ``skip .. skip + steps`` [s]."""
    from oapp_sumo.sim.sumo_adapter import SumoAdapter

    cfg, steps, skip = job
    sumo = SumoAdapter()
    quiet = ["--no-step-log", "true", "--no-warnings", "true", "--duration-log.disable", "true"]
    sumo.start(["-c", cfg, *quiet])
    wall, cpu = [], []
    try:
        for k in range(skip + steps):
            t0, c0 = time.perf_counter(), time.thread_time()
            sumo.step()
            if k >= skip:
                wall.append(time.perf_counter() - t0)
                cpu.append(time.thread_time() - c0)
    finally:
        sumo.close()
    return {"wall": wall, "cpu": cpu}


def cosim_steps(job: tuple[str, int, int, str] | tuple[str, int, int, str, bool]):
    """``oapp-sumo run CFG --ego ego`` (PF-OAPP) on the configuration: wall and CPU time of
    whole controlled steps ``skip .. skip + steps`` [s], vehicles, the ego's CPU, vehicles in
    the context subscription and in the sensor's range, and the CPU time of each phase; with
    a fifth item True the steps alternate kernels and references (``compiled``)."""
    from oapp_sumo.config.parameter_sets import resolve_planner
    from oapp_sumo.config.scenario import scenario_from_sumocfg
    from oapp_sumo.sim.callbacks import RunCallback
    from oapp_sumo.sim.runner import Simulation
    from oapp_sumo.sim.timing import PHASES, StepTimer

    cfg, steps, skip, out = job[:4]
    alternate = len(job) > 4 and job[4]
    counts: list[int] = []
    sensed: list[int] = []

    class Around(RunCallback):
        def on_step(self, record: Any) -> None:
            counts.append(len(record.around))
            labels = record.perception.labels
            sensed.append(int(labels.size - np.count_nonzero(labels == 3)))  # not OUT_OF_RANGE

    sc = scenario_from_sumocfg(Path(cfg), "ego", "pf-oapp")
    timer = alternating_timer() if alternate else StepTimer()
    with tempfile.TemporaryDirectory(dir=Path(out).parent) as tmp:
        Simulation(
            sc,
            resolve_planner("pf-oapp"),
            Path(tmp) / "run",
            end_s=(skip + steps + 1) * 0.1,
            callbacks=[Around()],
            progress=False,
            step_timer=timer,
        ).run()
    wall = np.sum([timer.times[p] for p in PHASES], axis=0)[skip:]
    cpu = np.sum([timer.cpu_times[p] for p in PHASES], axis=0)[skip:]
    ego_cpu = cpu - np.asarray(timer.cpu_times["sumo_step"])[skip:]
    vehicles = _vehicles_in(cfg)
    return {
        "wall": wall.tolist(),
        "cpu": cpu.tolist(),
        "in_range": float(np.median(counts[skip:])) if counts[skip:] else 0.0,
        "in_sensor_range": float(np.median(sensed[skip:])) if sensed[skip:] else 0.0,
        "vehicles": vehicles,
        "ego_cpu_ms": float(np.median(ego_cpu) * 1e3) if ego_cpu.size else 0.0,
        "ego_cpu": ego_cpu.tolist(),
        "phases_cpu": {p: list(timer.cpu_times[p][skip:]) for p in PHASES},
        "compiled": timer.compiled[skip:] if alternate else None,
    }


def _vehicles_in(cfg: str) -> int:
    text = (Path(cfg).parent / "f.rou.xml").read_text()
    return text.count("<vehicle ")


def alternating_timer() -> Any:
    """A StepTimer that runs every other controlled step on the Python references instead of
    the compiled kernels (oapp_sumo.core.kernels; both give the same floats, so the run is the
    same run) and remembers which: ``compiled[k]`` of committed step k."""
    from oapp_sumo.core import kernels
    from oapp_sumo.sim.timing import StepTimer

    module = kernels.compiled
    if module is None:
        raise RuntimeError("the compiled kernels are not loaded: nothing to compare")

    class Alternating(StepTimer):
        def __init__(self) -> None:
            super().__init__()
            self.compiled: list[bool] = []
            self._on = True

        def start(self) -> None:
            kernels.compiled = module if self._on else None
            super().start()

        def commit(self) -> None:
            super().commit()
            self.compiled.append(self._on)
            self._on = not self._on

    return Alternating()


def timed_study_run(job: tuple[str, bool, float, str] | tuple[str, bool, float, str, bool]):
    """One density-study run (seed 0) with a StepTimer: per-phase wall and CPU times [s];
    with a fifth item True, the steps alternate the kernels and their references
    (:func:`alternating_timer`) and ``compiled`` says which each step ran."""
    from oapp_sumo.sim.callbacks import RunCallback
    from oapp_sumo.sim.timing import PHASES, StepTimer
    from oapp_sumo.studies.density.run import execute_run
    from oapp_sumo.studies.density.schema import load_study
    from oapp_sumo.studies.density.specs import expand_runs

    study_file, quick, density, planner = job[:4]
    alternate = len(job) > 4 and job[4]
    st = load_study(Path(study_file), quick=quick)
    in_range: list[int] = []

    class Around(RunCallback):
        def on_step(self, record: Any) -> None:
            in_range.append(
                int(record.perception.labels.size - np.count_nonzero(record.perception.labels == 3))
            )  # in the sensor's range (not OUT_OF_RANGE)

    with tempfile.TemporaryDirectory(prefix="oapp-bench-step-") as tmp:
        spec = next(
            s
            for s in expand_runs(st, Path(tmp))
            if s.density_veh_per_km_lane == density
            and s.seed_index == 0
            and Path(s.planner).stem == planner
        )
        timer = alternating_timer() if alternate else StepTimer()
        row = execute_run(spec, extra_callbacks=[Around()], step_timer=timer)
    if row.get("status") != "ok":
        raise RuntimeError(f"the run failed: {row.get('error')}")
    wall = {p: timer.times[p] for p in PHASES}
    cpu = {p: timer.cpu_times[p] for p in PHASES}
    others = [p for p in PHASES if p != "sumo_step"]
    own = [p for p in others if p != "actors"]
    return {
        "phases": list(PHASES),
        "wall": wall,
        "cpu": cpu,
        "ego_wall": np.sum([wall[p] for p in others], axis=0).tolist(),
        "ego_cpu": np.sum([cpu[p] for p in others], axis=0).tolist(),
        "ego_own_wall": np.sum([wall[p] for p in own], axis=0).tolist(),
        "ego_own_cpu": np.sum([cpu[p] for p in own], axis=0).tolist(),
        "in_range": in_range,
        "compiled": getattr(timer, "compiled", None),
    }
