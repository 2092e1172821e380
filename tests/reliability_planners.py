"""``module:Class`` planners that misbehave on purpose (``--planner reliability_planners:X``).

Imported by the CLI in a subprocess whose working directory is ``tests/``.
"""

from __future__ import annotations

import time

from oapp_sumo.planning.planner import PFPlanner, PlannerInput, PlannerOutput

#: planner calls before a misbehaving planner acts up (2.5 s at 0.05 s steps)
CALLS_BEFORE = 50


class _Counting(PFPlanner):
    def reset(self) -> None:
        super().reset()
        self.calls = 0

    def plan(self, inp: PlannerInput) -> PlannerOutput:
        self.calls += 1
        if self.calls > CALLS_BEFORE:
            self.act_up()
        return super().plan(inp)

    def act_up(self) -> None:
        raise NotImplementedError


class ExitsZero(_Counting):
    name = "exits-zero"

    def act_up(self) -> None:
        raise SystemExit(0)


class Interrupts(_Counting):
    name = "interrupts"

    def act_up(self) -> None:
        raise KeyboardInterrupt


class Sleeps(PFPlanner):
    """Takes 50 ms of wall time per plan."""

    name = "sleeps"

    def plan(self, inp: PlannerInput) -> PlannerOutput:
        time.sleep(0.05)
        return super().plan(inp)
