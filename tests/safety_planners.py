"""``module:Class`` planners for the safety tests (``--planner safety_planners:X``).

Imported by the CLI in a subprocess whose working directory is ``tests/``.
"""

from __future__ import annotations

from dataclasses import replace

from oapp_sumo.planning.planner import PerceivedObstacles, PFPlanner, PlannerInput, PlannerOutput


class Blind(PFPlanner):
    """Plans as if the road were empty: it keeps its lane and speed into whatever is there."""

    name = "blind"

    def plan(self, inp: PlannerInput) -> PlannerOutput:
        return super().plan(replace(inp, obstacles=PerceivedObstacles.empty()))
