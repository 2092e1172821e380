"""The scenario's scripted events as an actor: lane changes and speed changes of other cars."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from oapp_sumo.config.loader import UserError
from oapp_sumo.config.scenario import Event
from oapp_sumo.sim.callbacks import Actor
from oapp_sumo.sim.step import StepRecord

if TYPE_CHECKING:
    from oapp_sumo.sim.runner import Run


class EventScheduler(Actor):
    """Fires each of the scenario's events once, when its trigger is due.

    ``fired`` lists what happened (for ``summary.json``): the time [s], the vehicle and the
    action, or ``skipped`` when the vehicle was not in the simulation.
    """

    def __init__(self, events: Sequence[Event]) -> None:
        self._pending = list(events)
        self.fired: list[dict[str, Any]] = []

    def before_ego(self, run: Run, time_s: float) -> None:
        self._poll(run, time_s, None, {})

    def act(self, run: Run, record: StepRecord) -> None:
        s_of = dict(zip(record.around.ids, record.around_s_m, strict=True))
        self._poll(run, record.time_s, record.s_m, s_of)

    def _poll(self, run: Run, t: float, ego_s: float | None, s_of: dict[str, float]) -> None:
        sumo = run.sumo
        assert sumo is not None
        for ev in list(self._pending):
            w = ev.when
            due = (w.at_s is not None and t >= w.at_s - 1e-9) or (
                w.ahead_of_ego_below_m is not None
                and ego_s is not None
                and ev.vehicle in s_of
                and 0.0 <= s_of[ev.vehicle] - ego_s < w.ahead_of_ego_below_m
            )
            if not due:
                continue
            self._pending.remove(ev)
            if not sumo.has_vehicle(ev.vehicle):
                self.fired.append({"time_s": t, "vehicle": ev.vehicle, "skipped": "not present"})
                continue
            if ev.action == "lane_change":
                try:
                    sumo.start_lane_change(
                        ev.vehicle, int(ev.to_lane or 0), ev.lateral_speed_mps, ev.lateral_offset_m
                    )
                except ValueError as exc:  # a lane the road does not have: the user's input
                    raise UserError(f"key 'events': {exc}") from None
            else:
                sumo.set_desired_speed(ev.vehicle, float(ev.speed_mps or 0.0))
            self.fired.append({"time_s": t, "vehicle": ev.vehicle, "action": ev.action})
