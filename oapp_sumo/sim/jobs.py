"""What a run in a process of its own is given: :class:`RunJob`.

Its own module, light to import, so that a parent process that only starts and supervises
runs (``oapp-sumo run``) does not import the simulation (:mod:`oapp_sumo.sim.runner`, which
re-exports it, carries the job out).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from oapp_sumo.config.scenario import Scenario
    from oapp_sumo.sim.callbacks import Actor, RunCallback

__all__ = ["RunJob"]


@dataclass(frozen=True)
class RunJob:
    """One run to carry out in a process of its own (picklable).

    ``planner`` is a ``--planner`` spec resolved in the child; ``callbacks`` and ``actors``
    are picklable factories (e.g. classes) of callbacks and actors, whose ``result()`` values
    come back with the summary (callbacks first, then actors).
    """

    scenario: Scenario
    planner: str
    out_dir: Path
    seed: int | None = None
    end_s: float | None = None
    fcd_path: Path | None = None
    callbacks: tuple[Callable[[], RunCallback], ...] = ()
    base_dir: Path | None = None
    actors: tuple[Callable[[], Actor], ...] = ()
    #: [s] wall time after which the run ends with ``end_reason = "timeout"`` (None: no limit)
    timeout_s: float | None = None
    #: show a progress bar on stderr
    progress: bool = False
