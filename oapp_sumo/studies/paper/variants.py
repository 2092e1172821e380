"""Variants of the paper's occlusion scenario: the training and held-out sets of the sweep.

A variant shifts the hidden car's lane-change start, sets its lateral speed and offsets the
initial speeds of the ego, the occluder and the hidden car. ``reproduce --sweep`` and
``reproduce --calibrate`` use two disjoint sets, each a Latin hypercube over the ranges of
:data:`RANGES` drawn by its own seed (:func:`draw_variants`): the *training* set
(:func:`training_variants`, seed :data:`TRAIN_SEED`), on which the paper set's free
parameters are calibrated, and the *held-out* set (:func:`heldout_variants`, seed
:data:`HELDOUT_SEED`), on which the claims are judged. In a Latin hypercube of n variants
each factor's range is cut into n equal strata and every stratum holds exactly one variant.

The three-level fractional factorial design of the earlier sweep (3^(5-2), 27 variants) is
kept as :func:`sweep_variants`. Its centre level has the lateral speed 2.25 m/s, the nominal
scenario 2.5 m/s: the nominal run is *not* one of its 27 variants (nor of the drawn sets).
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

#: Ranges [low, high] of the drawn variants, the same as the factorial design's levels.
RANGES: dict[str, tuple[float, float]] = {
    "start_shift_s": (START_SHIFT_S[0], START_SHIFT_S[-1]),
    "lateral_speed_mps": (LATERAL_SPEED_MPS[0], LATERAL_SPEED_MPS[-1]),
    "ego_dv_mps": (SPEED_OFFSET_MPS[0], SPEED_OFFSET_MPS[-1]),
    "occluder_dv_mps": (SPEED_OFFSET_MPS[0], SPEED_OFFSET_MPS[-1]),
    "hidden_dv_mps": (SPEED_OFFSET_MPS[0], SPEED_OFFSET_MPS[-1]),
}
TRAIN_SEED = 1  #: seed of the training set
HELDOUT_SEED = 2  #: seed of the held-out set (another seed: the two sets are disjoint)
N_TRAIN = 10  #: variants in the training set
N_HELDOUT = 24  #: variants in the held-out set


@dataclass(frozen=True)
class Variant:
    """One variant; offsets are relative to the nominal scenario.

    Attributes:
        name: short label, e.g. ``"v07"``.
        start_shift_s: shift of the hidden car's lane-change start [s].
        lateral_speed_mps: lateral speed of its two-lane change [m/s] (None: nominal).
        ego_dv_mps, occluder_dv_mps, hidden_dv_mps: initial-speed offsets [m/s].
        split: the set it belongs to: ``"train"``, ``"held-out"`` or ``""`` (none).
    """

    name: str
    start_shift_s: float = 0.0
    lateral_speed_mps: float | None = None
    ego_dv_mps: float = 0.0
    occluder_dv_mps: float = 0.0
    hidden_dv_mps: float = 0.0
    split: str = ""


def _level(i: int) -> int:
    """Map a residue 0, 1, 2 onto the level index 1, 2, 0 (centre, high, low)."""
    return (1, 2, 0)[i % 3]


def sweep_variants() -> tuple[Variant, ...]:
    """The 27 variants of the earlier factorial sweep (see the module docstring)."""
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


def draw_variants(n: int, seed: int, prefix: str, split: str = "") -> tuple[Variant, ...]:
    """``n`` variants of a Latin hypercube over :data:`RANGES`, drawn by ``seed``.

    Every factor's range is cut into ``n`` equal strata; each stratum holds one variant, at a
    uniformly drawn point inside it, and the strata of the factors are paired by independent
    random permutations. Values are rounded to 3 decimals (ms, mm/s). Deterministic in
    ``seed``; names are ``f"{prefix}{i:02d}"``.
    """
    import numpy as np

    if n < 1:
        raise ValueError(f"n must be >= 1, got {n}")
    rng = np.random.default_rng(seed)
    cols = {}
    for key, (lo, hi) in RANGES.items():
        u = (rng.permutation(n) + rng.uniform(size=n)) / n
        cols[key] = np.round(lo + (hi - lo) * u, 3)
    return tuple(
        Variant(name=f"{prefix}{i:02d}", split=split, **{k: float(c[i]) for k, c in cols.items()})
        for i in range(n)
    )


def training_variants(n: int = N_TRAIN) -> tuple[Variant, ...]:
    """The training set: ``n`` variants drawn by :data:`TRAIN_SEED` (names ``t00``...)."""
    return draw_variants(n, TRAIN_SEED, "t", "train")


def heldout_variants(n: int = N_HELDOUT) -> tuple[Variant, ...]:
    """The held-out set: ``n`` variants drawn by :data:`HELDOUT_SEED` (names ``h00``...)."""
    return draw_variants(n, HELDOUT_SEED, "h", "held-out")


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


__all__ = [
    "Variant",
    "apply_variant",
    "draw_variants",
    "heldout_variants",
    "sweep_variants",
    "training_variants",
]
