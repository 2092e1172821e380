"""Wall time of each phase of the co-simulation loop, per controlled step (for benchmarks).

:class:`StepTimer` is handed to :class:`oapp_sumo.sim.runner.Simulation` (``step_timer=``);
the loop and :func:`oapp_sumo.sim.step.ego_step` call :meth:`StepTimer.lap` after each phase.
Without a timer the loop does no timing at all. Each phase gets its wall time
(``time.perf_counter``) and the CPU time of this thread (``time.thread_time``; libsumo runs
SUMO in this thread), both in seconds: on a machine shared with other work the wall time
also counts the time the process waited for a core, the CPU time does not.
"""

from __future__ import annotations

import time

#: the phases of one controlled step, in the loop's order
PHASES = (
    "sumo_step",  # SUMO's own step (simulationStep)
    "read",  # SUMO's collisions and the context subscription, converted to our frame
    "state",  # road-frame state of the ego and the others, ground-truth RSS
    "perception",  # occlusion and labels
    "planner",  # the road ahead, the desired speed and the planner
    "control",  # tracking controller and vehicle dynamics over the step's sub-steps
    "move",  # the ego's next pose checked against the road and put into SUMO (moveToXY)
    "actors",  # the scenario's events and the study's actors
    "record",  # collision check, trace.csv, metrics and the other callbacks
)


class StepTimer:
    """Per-phase times [s] of each controlled step: wall ``times[phase][k]``, CPU
    ``cpu_times[phase][k]``."""

    def __init__(self) -> None:
        self.times: dict[str, list[float]] = {p: [] for p in PHASES}
        self.cpu_times: dict[str, list[float]] = {p: [] for p in PHASES}
        self._now: dict[str, tuple[float, float]] = {}
        self._t = 0.0
        self._c = 0.0

    def start(self) -> None:
        """A step begins (before SUMO's step)."""
        self._now = {}
        self._t = time.perf_counter()
        self._c = time.thread_time()

    def lap(self, phase: str) -> None:
        """``phase`` ended now (its time is added to the phase's time of this step)."""
        t = time.perf_counter()
        c = time.thread_time()
        w0, c0 = self._now.get(phase, (0.0, 0.0))
        self._now[phase] = (w0 + (t - self._t), c0 + (c - self._c))
        self._t, self._c = t, c

    def commit(self) -> None:
        """The step was a controlled step: keep its times (phases not reached count 0)."""
        for p in PHASES:
            w, c = self._now.get(p, (0.0, 0.0))
            self.times[p].append(w)
            self.cpu_times[p].append(c)
        self._now = {}

    @property
    def steps(self) -> int:
        return len(self.times[PHASES[0]])
