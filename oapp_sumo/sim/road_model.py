"""Road model of a vehicle's route read from a SUMO network file with :mod:`sumolib`.

This module only reads: it checks the route against the network, collects the route's lanes
(those of the route edges and the junction lanes of the connections between them) and their
connections as plain data, and hands them to :meth:`oapp_sumo.core.route_road.RouteRoad.from_lanes`,
which builds the model (the frames, the reference line and the cross-section are described
there). The queries and the planner's view are re-exported from
:mod:`oapp_sumo.core.route_road`.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import sumolib

from oapp_sumo.core import route_road
from oapp_sumo.core.route_road import (
    CORRIDOR_STEP_M,
    PREPARE_M,
    PREPARE_S,
    URGENT_M,
    URGENT_S,
    Connection,
    CrossSection,
    Lane,
    RouteView,
    lane_problem,
    route_view,
    speed_ahead_mps,
)

__all__ = [
    "CORRIDOR_STEP_M",
    "PREPARE_M",
    "PREPARE_S",
    "URGENT_M",
    "URGENT_S",
    "CrossSection",
    "RouteRoad",
    "RouteView",
    "lane_problem",
    "route_view",
    "speed_ahead_mps",
]


class RouteRoad(route_road.RouteRoad):
    """:class:`oapp_sumo.core.route_road.RouteRoad` with a constructor from a SUMO network."""

    @classmethod
    def from_net(
        cls,
        net_file: Path,
        route_edges: Sequence[str],
        vclass: str = "passenger",
        depart_lane: int | None = None,
        *,
        step_m: float = 1.0,
        smoothing_sigma_m: float = 10.0,
        grid_step_m: float = 1.0,
    ) -> RouteRoad:
        """Road model of ``route_edges`` in the SUMO network ``net_file``.

        Args:
            net_file: a ``.net.xml`` file (read with its internal junction lanes).
            route_edges: the route's (normal) edge ids in driving order.
            vclass: the SUMO vehicle class that decides which lanes are drivable.
            depart_lane: SUMO lane index on the first edge whose centre is d = 0; None: the
                rightmost lane allowing ``vclass``.
            step_m: sampling step [m] of the raw reference and of the projected lanes.
            smoothing_sigma_m: standard deviation [m] of the Gaussian smoothing.
            grid_step_m: spacing [m] of the precomputed cross-section grid.
        """
        route_edges = tuple(route_edges)
        net_file = Path(net_file)
        if not route_edges:
            raise ValueError("route_edges is empty")
        if not net_file.is_file():
            raise FileNotFoundError(f"SUMO network not found: {net_file}")
        net = sumolib.net.readNet(str(net_file), withInternal=True)
        edges = []
        for eid in route_edges:
            if not net.hasEdge(eid):
                raise ValueError(f"route edge {eid!r} is not in the network")
            edge = net.getEdge(eid)
            if edge.getFunction() == "internal":
                raise ValueError(f"route edge {eid!r} is an internal (junction) edge")
            edges.append(edge)
        for a, b in itertools.pairwise(edges):
            if not a.getConnections(b):
                raise ValueError(f"route edge {b.getID()!r} is not connected from {a.getID()!r}")

        first = edges[0]
        if depart_lane is None:
            allowed = [ln.getIndex() for ln in first.getLanes() if ln.allows(vclass)]
            if not allowed:
                raise ValueError(f"no lane of edge {first.getID()!r} allows vClass {vclass!r}")
            depart_lane = int(min(allowed))
        if not 0 <= depart_lane < first.getLaneNumber():
            raise ValueError(
                f"depart_lane {depart_lane} out of range for edge {first.getID()!r} "
                f"with {first.getLaneNumber()} lanes"
            )
        lanes, pieces, conns = _collect(net, edges, vclass)
        return cls.from_lanes(
            lanes,
            pieces,
            conns,
            route_edges,
            depart_lane,
            step_m=step_m,
            smoothing_sigma_m=smoothing_sigma_m,
            grid_step_m=grid_step_m,
        )


# ------------------------------------------------------------------ reading the network
def _make_lane(lane, edge_pos: int, internal: bool, vclass: str) -> Lane:
    return Lane(
        lane_id=lane.getID(),
        edge_pos=edge_pos,
        internal=internal,
        lane_index=int(lane.getIndex()),
        width_m=float(lane.getWidth()),
        speed_mps=float(lane.getSpeed()),
        drivable=bool(lane.allows(vclass)),
        shape=np.asarray([(p[0], p[1]) for p in lane.getShape()], dtype=float),
    )


def _collect(net, edges, vclass):
    """Lanes by id, pieces (lists of lane ids in driving order) and route connections."""
    lanes: dict[str, Lane] = {}
    pieces: list[list[str]] = []
    conns: list[list[Connection]] = []
    for i, edge in enumerate(edges):
        ids = []
        for lane in edge.getLanes():
            lanes[lane.getID()] = _make_lane(lane, i, False, vclass)
            ids.append(lane.getID())
        pieces.append(ids)
        if i + 1 == len(edges):
            break
        nxt = edges[i + 1]
        levels: list[list[str]] = []
        route_conns = []
        for c in edge.getConnections(nxt):
            vias: list[str] = []
            via = c.getViaLaneID()
            while via:
                vlane = net.getLane(via)
                if via not in lanes:
                    lanes[via] = _make_lane(vlane, i, True, vclass)
                level = len(vias)
                while len(levels) <= level:
                    levels.append([])
                if via not in levels[level]:
                    levels[level].append(via)
                vias.append(via)
                onward = [o for o in vlane.getOutgoing() if o.getTo() is nxt]
                via = onward[0].getViaLaneID() if onward else ""
            route_conns.append(
                Connection(c.getFromLane().getID(), tuple(vias), c.getToLane().getID())
            )
        conns.append(route_conns)
        pieces.extend(levels)
    return lanes, pieces, conns
