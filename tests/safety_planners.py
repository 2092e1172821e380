"""``module:Class`` planners for the safety tests (``--planner safety_planners:X``).

Imported by the CLI in a subprocess whose working directory is ``tests/``.
"""

from __future__ import annotations

import os
import signal
import time
from dataclasses import replace

from oapp_sumo.planning.planner import PerceivedObstacles, PFPlanner, PlannerInput, PlannerOutput

#: planner calls before :class:`Segfaults` kills its process (2.5 s at 0.05 s steps)
CALLS_BEFORE_CRASH = 50


class Blind(PFPlanner):
    """Plans as if the road were empty: it keeps its lane and speed into whatever is there."""

    name = "blind"

    def plan(self, inp: PlannerInput) -> PlannerOutput:
        return super().plan(replace(inp, obstacles=PerceivedObstacles.empty()))


class Segfaults(PFPlanner):
    """Kills its own process with SIGSEGV after 2.5 s, as a crashing SUMO does."""

    name = "segfaults"

    def reset(self) -> None:
        super().reset()
        self.calls = 0

    def plan(self, inp: PlannerInput) -> PlannerOutput:
        self.calls += 1
        if self.calls > CALLS_BEFORE_CRASH:
            os.kill(os.getpid(), signal.SIGSEGV)
        return super().plan(inp)


class Hangs(PFPlanner):
    """Hangs in its first plan, deaf to SIGTERM/SIGINT (a run that cannot stop at --timeout)."""

    name = "hangs"

    def plan(self, inp: PlannerInput) -> PlannerOutput:
        signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGTERM, signal.SIGINT})
        time.sleep(3600.0)
        return super().plan(inp)
