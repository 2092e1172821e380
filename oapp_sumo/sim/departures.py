"""Departures SUMO delayed: with its warnings off, SUMO silently holds back a vehicle whose
place is taken when it should depart (overlapping departures), so a scenario may not be what
its route file says. :class:`DepartureWatch` counts them for ``summary.json``; the CLI warns
in one line."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from oapp_sumo.sim.callbacks import Actor
from oapp_sumo.sim.step import StepRecord

if TYPE_CHECKING:
    from oapp_sumo.sim.runner import Run


class DepartureWatch(Actor):
    """Every vehicle that departed more than ``tolerance_s`` [s] after its planned time.

    Adds to ``summary.json``: ``delayed_departures`` (how many), ``delayed_departure_max_s``
    [s] (the longest delay, None: none) and ``delayed_departure_first`` (the first such
    vehicle's id, None: none).
    """

    def __init__(self, tolerance_s: float = 0.0) -> None:
        self.tolerance_s = tolerance_s
        self.count = 0
        self.max_s: float | None = None
        self.first: str | None = None

    def _check(self, run: Run) -> None:
        sumo = run.sumo
        assert sumo is not None
        for vid in sumo.departed():
            delay = sumo.depart_delay_s(vid)
            if delay > self.tolerance_s + 1e-9:
                self.count += 1
                self.max_s = delay if self.max_s is None else max(self.max_s, delay)
                if self.first is None:
                    self.first = vid

    def before_ego(self, run: Run, time_s: float) -> None:
        self._check(run)

    def act(self, run: Run, record: StepRecord) -> None:
        self._check(run)

    def on_end(self, summary: dict[str, Any]) -> None:
        summary["delayed_departures"] = self.count
        summary["delayed_departure_max_s"] = None if self.max_s is None else round(self.max_s, 6)
        summary["delayed_departure_first"] = self.first
