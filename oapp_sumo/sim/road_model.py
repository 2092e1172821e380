"""Road model of a vehicle's route read from a SUMO network file with :mod:`sumolib`.

This module only reads: it checks the route against the network, collects the route's lanes
(those of the route edges and the junction lanes of the connections between them) and their
connections as plain data, and hands them to :meth:`oapp_sumo.core.route_road.RouteRoad.from_lanes`,
which builds the model (the frames, the reference line and the cross-section are described
there). The queries and the planner's view are re-exported from
:mod:`oapp_sumo.core.route_road`.

Building a model costs 0.2 s for the paper's 4 km road and about 2 s for I-24's route, at
every run; :func:`road_cache_dir` names a folder where built models are kept
(``OAPP_SUMO_CACHE``), keyed by everything the build reads: the network file's bytes, the
route and the arguments, the source of the modules that build it, the versions of Python,
numpy and sumolib, the machine and numpy's enabled CPU features (its SIMD kernels differ in
the last bits). A model loaded from there is the one the build returns, bit for bit
(``tests/test_road_model.py``).
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import itertools
import os
import pickle
import platform
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import sumolib

from oapp_sumo.config.files import atomic_write_bytes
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
    "road_cache_dir",
    "route_view",
    "speed_ahead_mps",
]

#: environment variable: the folder of cached road models; "off" (or "0", "") builds every
#: time. Unset: ``$XDG_CACHE_HOME/oapp-sumo/roads`` (``~/.cache/oapp-sumo/roads``)
CACHE_ENV = "OAPP_SUMO_CACHE"
#: how many cached models are kept (the least recently used go first): I-24's is 16 MB
CACHE_KEEP = 32
_CACHE_SUFFIX = ".road.pickle"
#: [s] a file still being written (``.NAME.*.tmp``) this long is taken as left by a killed run
PART_STALE_S = 3600.0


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
        cache_dir: Path | None = None,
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
            cache_dir: a folder of built models (:func:`road_cache_dir`): the model is read
                from there if it was built before from the same inputs, else built and kept
                there. None: built.
        """
        route_edges = tuple(route_edges)
        net_file = Path(net_file)
        if not route_edges:
            raise ValueError("route_edges is empty")
        if not net_file.is_file():
            raise FileNotFoundError(f"SUMO network not found: {net_file}")
        args = (route_edges, vclass, depart_lane, step_m, smoothing_sigma_m, grid_step_m)
        cached = None if cache_dir is None else _cache_file(cache_dir, net_file, args)
        if cached is not None and isinstance(road := _load(cached), cls):
            return road
        road = cls._build_from_net(net_file, *args)
        if cached is not None:
            _store(road, cached)
        return road

    @classmethod
    def _build_from_net(
        cls,
        net_file: Path,
        route_edges: tuple[str, ...],
        vclass: str,
        depart_lane: int | None,
        step_m: float,
        smoothing_sigma_m: float,
        grid_step_m: float,
    ) -> RouteRoad:
        """:meth:`from_net` without the cache."""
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


# ------------------------------------------------------------------ the cache of built models
def road_cache_dir() -> Path | None:
    """The folder of cached road models (``OAPP_SUMO_CACHE``), or None: build every time."""
    value = os.environ.get(CACHE_ENV)
    if value is not None:
        return None if value.strip().lower() in ("", "0", "off") else Path(value)
    base = os.environ.get("XDG_CACHE_HOME")
    if not base:
        try:
            home = Path.home()
        except RuntimeError:  # no home directory (Python 3.12+)
            return None
        if not home.is_absolute():  # Python 3.11 gives "~" then
            return None
        base = str(home / ".cache")
    return Path(base) / "oapp-sumo" / "roads"


@functools.cache
def _code_digest() -> bytes:
    """What else decides a built model: the building modules' source and the versions."""
    h = hashlib.sha256()
    core = Path(route_road.__file__ or "").parent  # the pure code the build runs: all of it
    for source in (*sorted(core.glob("*.py")), Path(__file__)):
        h.update(source.name.encode() + b"\0" + source.read_bytes())
    # numpy picks its SIMD kernels by CPU, and their last bits differ (a cache folder shared
    # by several machines must not hand one machine's model to another)
    try:
        from numpy._core._multiarray_umath import __cpu_features__ as cpu
    except ImportError:  # numpy 1.x
        from numpy.core._multiarray_umath import __cpu_features__ as cpu

    features = sorted(k for k, on in cpu.items() if on)
    versions = (sys.version, np.__version__, getattr(sumolib, "__version__", "?"))
    h.update(repr((versions, platform.machine(), features)).encode())
    return h.digest()


def _cache_file(folder: Path, net_file: Path, args: tuple) -> Path | None:
    """The cache file of a model, or None if the network cannot be read (the build says
    why)."""
    h = hashlib.sha256(_code_digest())
    try:
        h.update(net_file.read_bytes())
    except OSError:
        return None
    h.update(repr(args).encode())
    return folder / f"{h.hexdigest()[:32]}{_CACHE_SUFFIX}"


def _load(path: Path) -> object:
    """The model kept in ``path``, or None (not there, unreadable or damaged)."""
    try:
        with path.open("rb") as f:
            road = pickle.load(f)
    except OSError:  # not there, or not ours to read: built (and kept if we may)
        return None
    except Exception:  # damaged (cut short, a flipped byte): built again
        with contextlib.suppress(OSError):
            path.unlink()
        return None
    with contextlib.suppress(OSError):
        os.utime(path)  # recently used: pruned last
    return road


def _store(road: RouteRoad, path: Path) -> None:
    """Keep ``road`` in ``path`` (written whole, then renamed: runs in parallel may share the
    folder); a folder that cannot be written is no error, the model is built next time."""
    try:
        atomic_write_bytes(path, pickle.dumps(road, protocol=pickle.HIGHEST_PROTOCOL))
        kept = sorted(path.parent.glob(f"*{_CACHE_SUFFIX}"), key=_mtime, reverse=True)
        stale = time.time() - PART_STALE_S  # left by a run killed while it wrote one
        parts = [p for p in path.parent.glob(f".*{_CACHE_SUFFIX}.*.tmp") if _mtime(p) < stale]
        for old in (*kept[CACHE_KEEP:], *parts):
            with contextlib.suppress(OSError):
                old.unlink()
    except OSError:
        pass


def _mtime(path: Path) -> float:
    try:
        return path.stat().st_mtime
    except OSError:
        return 0.0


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
