"""``module:Class`` planners that misbehave on purpose (``--planner reliability_planners:X``).

Imported by the CLI in a subprocess whose working directory is ``tests/``.
"""

from __future__ import annotations

import dataclasses
import math
import time

from oapp_sumo.planning.planner import PFPlanner, Planner, PlannerInput, PlannerOutput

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


class Slow(PFPlanner):
    """Takes 10 ms more wall time per plan: a run of the two-lane zoo lasts over 15 s, so a
    signal sent once its first rows are out finds it running however busy the machine."""

    name = "slow"

    def plan(self, inp: PlannerInput) -> PlannerOutput:
        time.sleep(0.01)
        return super().plan(inp)


# -- planners whose class cannot be used (refused before the run, exit 2) -----------------
class Abstract(Planner):
    """Does not implement plan()."""


class NeedsArguments(PFPlanner):
    def __init__(self, gain: float) -> None:
        super().__init__()


class RaisesWhenBuilt(PFPlanner):
    def __init__(self) -> None:
        raise RuntimeError("no licence for this planner")


NotAClass = 42


# -- planners that fail mid-run (the planner's fault, exit 1) ------------------------------
class RaisesMidRun(_Counting):
    name = "raises-mid-run"

    def act_up(self) -> None:
        raise ZeroDivisionError("division by zero in my planner")


class _Returns(_Counting):
    """After CALLS_BEFORE calls returns ``self.bad(output)`` instead of its plan."""

    def plan(self, inp: PlannerInput) -> PlannerOutput:
        out = PFPlanner.plan(self, inp)
        self.calls += 1
        return self.bad(out) if self.calls > CALLS_BEFORE else out

    def bad(self, out: PlannerOutput) -> object:
        raise NotImplementedError


class ReturnsNaNSpeed(_Returns):
    name = "nan-speed"

    def bad(self, out: PlannerOutput) -> object:
        return dataclasses.replace(out, speed_ref_mps=math.nan)


class ReturnsInfSpeed(_Returns):
    name = "inf-speed"

    def bad(self, out: PlannerOutput) -> object:
        return dataclasses.replace(out, speed_ref_mps=math.inf)


class ReturnsNaNPath(_Returns):
    name = "nan-path"

    def bad(self, out: PlannerOutput) -> object:
        path = dataclasses.replace(out.path, y_m=out.path.y_m * math.nan)
        return dataclasses.replace(out, path=path)


class ReturnsText(_Returns):
    name = "returns-text"

    def bad(self, out: PlannerOutput) -> object:
        return "turn left"


class ReturnsNone(_Returns):
    name = "returns-none"

    def bad(self, out: PlannerOutput) -> object:
        return None


class ReturnsTextSpeed(_Returns):
    name = "text-speed"

    def bad(self, out: PlannerOutput) -> object:
        return dataclasses.replace(out, speed_ref_mps="fast")
