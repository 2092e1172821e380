"""Variants of the paper's occlusion scenario for the robustness sweep of ``reproduce --sweep``.

A variant shifts the hidden car's lane-change start, sets its lateral speed and offsets the
initial speeds of the ego, the occluder and the hidden car. The 27 variants of
:func:`sweep_variants` are a three-level fractional factorial design (3^(5-2), resolution
III): the start shift, the lateral speed and the ego's speed run through all 27 combinations
and the occluder's and hidden car's speed offsets follow from them by modular sums, so every
level of every factor appears nine times and every pair of levels of two factors equally
often. The nominal scenario is one of the 27.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from oapp_sumo.config.scenario import EventTrigger, Scenario
from oapp_sumo.sim.sumo_files import shift_depart_speeds

#: Levels of the sweep: index -1, 0, +1 of each factor.
START_SHIFT_S = (-1.5, 0.0, 1.5)
LATERAL_SPEED_MPS = (1.5, 2.25, 3.0)
SPEED_OFFSET_MPS = (-1.0, 0.0, 1.0)


@dataclass(frozen=True)
class Variant:
    """One variant; offsets are relative to the nominal scenario.

    Attributes:
        name: short label, e.g. ``"v07"``.
        start_shift_s: shift of the hidden car's lane-change start [s].
        lateral_speed_mps: lateral speed of its two-lane change [m/s] (None: nominal).
        ego_dv_mps, occluder_dv_mps, hidden_dv_mps: initial-speed offsets [m/s].
    """

    name: str
    start_shift_s: float = 0.0
    lateral_speed_mps: float | None = None
    ego_dv_mps: float = 0.0
    occluder_dv_mps: float = 0.0
    hidden_dv_mps: float = 0.0


def _level(i: int) -> int:
    """Map a residue 0, 1, 2 onto the level index 1, 2, 0 (centre, high, low)."""
    return (1, 2, 0)[i % 3]


def sweep_variants() -> tuple[Variant, ...]:
    """The 27 variants of the robustness sweep (see the module docstring)."""
    out = []
    for a in range(3):
        for b in range(3):
            for c in range(3):
                d, e = (a + b) % 3, (a + c + b) % 3
                out.append(
                    Variant(
                        name=f"v{len(out):02d}",
                        start_shift_s=START_SHIFT_S[_level(a)],
                        lateral_speed_mps=LATERAL_SPEED_MPS[_level(b)],
                        ego_dv_mps=SPEED_OFFSET_MPS[_level(c)],
                        occluder_dv_mps=SPEED_OFFSET_MPS[_level(d)],
                        hidden_dv_mps=SPEED_OFFSET_MPS[_level(e)],
                    )
                )
    return tuple(out)


SPEED_LIMIT_MPS = 33.33  # speed limit of the networks' lanes (departSpeed / speedFactor)


def apply_variant(
    base: Scenario,
    variant: Variant,
    work_dir: Path,
    *,
    hidden_id: str = "hidden",
    occluder_id: str = "occluder",
) -> Scenario:
    """The scenario of ``variant``: route files rewritten into ``work_dir``, the event moved."""
    work_dir.mkdir(parents=True, exist_ok=True)
    dv = {
        base.ego.id: variant.ego_dv_mps,
        occluder_id: variant.occluder_dv_mps,
        hidden_id: variant.hidden_dv_mps,
    }
    routes = []
    for i, r in enumerate(base.routes):
        dst = work_dir / f"{i}-{Path(r).name}"
        shift_depart_speeds(Path(r), dst, dv, SPEED_LIMIT_MPS)
        routes.append(str(dst.resolve()))
    events = []
    for ev in base.events:
        if ev.vehicle == hidden_id and ev.action == "lane_change" and ev.when.at_s is not None:
            ev = replace(
                ev,
                when=EventTrigger(at_s=max(0.0, ev.when.at_s + variant.start_shift_s)),
                lateral_speed_mps=variant.lateral_speed_mps or ev.lateral_speed_mps,
            )
        events.append(ev)
    return replace(base, routes=tuple(routes), events=tuple(events))


__all__ = ["Variant", "apply_variant", "sweep_variants"]
