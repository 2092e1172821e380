"""The runs of a study: :class:`RunSpec`, their ids and seeds, :func:`expand_runs`.

Every (density, planner, seed index) is one run with a key ``run_id``. Its random streams are
derived from the key with SHA-256 (:func:`derive_seed`): the traffic (route file), SUMO's
``--seed`` and the forced lane changes, each from (study seed, density, seed index), so the
planners of a cell meet the same traffic (common random numbers) and a run gives the same
result wherever and whenever it runs.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

from oapp_sumo.studies.density.schema import Study, planner_label
from oapp_sumo.studies.density.traffic import (
    EGO_VTYPES,
    TRAFFIC_VTYPES,
)


def derive_seed(study_seed: int, stream: str, density: float, seed_index: int) -> int:
    """A 31-bit seed from the run key (SHA-256, stable across processes and machines)."""
    text = f"oapp-sumo|{study_seed}|{stream}|{density:.9g}|{seed_index}"
    return int.from_bytes(hashlib.sha256(text.encode()).digest()[:4], "big") & 0x7FFF_FFFF


@dataclass(frozen=True)
class RunSpec:
    """One run of a study (picklable): the study, the key and where to put the outputs."""

    study: Study
    density_veh_per_km_lane: float
    planner: str
    seed_index: int
    out_dir: Path
    network: Path
    vtype_files: tuple[Path, ...]

    @property
    def run_id(self) -> str:
        return run_id(self.density_veh_per_km_lane, self.planner, self.seed_index)

    def seed_of(self, stream: str) -> int:
        return derive_seed(self.study.seed, stream, self.density_veh_per_km_lane, self.seed_index)


def run_id(density: float, planner: str, seed_index: int) -> str:
    return f"k{density:g}-{planner_label(planner)}-s{seed_index:03d}"


def expand_runs(study: Study, out_dir: Path) -> list[RunSpec]:
    """Every run of the study, in the canonical order (density, planner, seed index)."""
    vtypes = [EGO_VTYPES, Path(study.traffic.vtypes or TRAFFIC_VTYPES)]
    files = tuple(dict.fromkeys(p.resolve() for p in vtypes))
    return [
        RunSpec(
            study=study,
            density_veh_per_km_lane=k,
            planner=planner,
            seed_index=i,
            out_dir=out_dir / "runs" / run_id(k, planner, i),
            network=Path(study.road.network),
            vtype_files=files,
        )
        for k in study.densities_veh_per_km_lane
        for planner in study.planners
        for i in range(study.seeds)
    ]
