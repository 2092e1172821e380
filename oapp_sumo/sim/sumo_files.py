"""SUMO's files: networks read with sumolib, vehicle types and route files read and written.

The one place (with the adapter and the command line of :mod:`oapp_sumo.sim.sumo_cli`) that
knows SUMO's file formats. Positions in route files are SUMO's: lane positions of the front
bumper along each edge [m]; speeds [m/s].
"""

from __future__ import annotations

import itertools
import math
import xml.etree.ElementTree as ET
from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING
from xml.sax.saxutils import quoteattr

from oapp_sumo.config.loader import UserError

if TYPE_CHECKING:
    from oapp_sumo.config.scenario import Scenario


@dataclass(frozen=True)
class Road:
    """The road of a study: a chain of edges with the same lanes, used up to ``length_m``.

    Attributes:
        edges: edge ids along the route.
        edge_lengths_m: their lengths [m] (SUMO lane positions run along each edge).
        lane_count: lanes per edge.
        lane_width_m: width of lane 0 [m].
        speed_limit_mps: speed limit of the first edge [m/s].
        length_m: used length from the route's start [m]; human vehicles leave there.
    """

    edges: tuple[str, ...]
    edge_lengths_m: tuple[float, ...]
    lane_count: int
    lane_width_m: float
    speed_limit_mps: float
    length_m: float

    @property
    def route_length_m(self) -> float:
        return float(sum(self.edge_lengths_m))

    def locate(self, pos_m: float) -> tuple[int, float]:
        """(edge index, position on that edge [m]) of a route position [m]."""
        start = 0.0
        for i, length in enumerate(self.edge_lengths_m):
            if pos_m <= start + length or i == len(self.edge_lengths_m) - 1:
                return i, pos_m - start
            start += length
        raise AssertionError("unreachable")  # pragma: no cover


def read_road(
    network: Path, edges: Sequence[str] = (), length_m: float | None = None, source: str = ""
) -> Road:
    """Read the study road from a SUMO network with sumolib.

    Without ``edges`` the network must be one chain of edges (one edge without predecessor,
    each with at most one successor), which is then the route.
    """
    import sumolib

    where = f"{source}: " if source else ""
    try:
        net = sumolib.net.readNet(str(network))
    except Exception as exc:  # sumolib raises plain exceptions on malformed XML
        raise UserError(f"{where}key 'road.network': cannot read {network}: {exc}") from None
    by_id = {e.getID(): e for e in net.getEdges() if e.getFunction() != "internal"}
    if edges:
        for i, eid in enumerate(edges):
            if eid not in by_id:
                raise UserError(
                    f"{where}key 'road.edges[{i}]': value {eid!r} is not an edge of {network}"
                )
        chain = [by_id[e] for e in edges]
        for a, b in itertools.pairwise(chain):
            if b not in a.getOutgoing():
                raise UserError(
                    f"{where}key 'road.edges': {b.getID()!r} does not follow {a.getID()!r}"
                )
    else:
        starts = [e for e in by_id.values() if not e.getIncoming()]
        if len(starts) != 1:
            raise UserError(
                f"{where}key 'road.edges': the network has {len(starts)} start edges; "
                "list the route's edges"
            )
        chain = [starts[0]]
        while True:
            nxt = list(chain[-1].getOutgoing())
            if not nxt:
                break
            if len(nxt) > 1 or nxt[0] in chain:
                raise UserError(
                    f"{where}key 'road.edges': the network branches after "
                    f"{chain[-1].getID()!r}; list the route's edges"
                )
            chain.append(nxt[0])
    lanes = {e.getLaneNumber() for e in chain}
    if len(lanes) != 1:
        raise UserError(f"{where}key 'road.edges': all edges need the same number of lanes")
    lengths = tuple(float(e.getLength()) for e in chain)
    total = float(sum(lengths))
    used = total if length_m is None else float(length_m)
    if used > total + 1e-6:
        raise UserError(
            f"{where}key 'road.length_m': value {length_m!r} is not allowed; expected at most "
            f"the route length {total:.1f} m"
        )
    return Road(
        edges=tuple(e.getID() for e in chain),
        edge_lengths_m=lengths,
        lane_count=int(lanes.pop()),
        lane_width_m=float(chain[0].getLanes()[0].getWidth()),
        speed_limit_mps=float(chain[0].getSpeed()),
        length_m=used,
    )


@dataclass(frozen=True)
class VehicleType:
    """What the generator needs of a SUMO vType (SUMO's defaults where not given).

    ``attrib`` keeps every attribute of the vType element as written.
    """

    id: str
    length_m: float = 5.0
    width_m: float = 1.8
    min_gap_m: float = 2.5
    max_speed_mps: float = 55.55
    tau_s: float = 1.0
    attrib: tuple[tuple[str, str], ...] = ()


def read_vtype(path: Path, vtype_id: str, key: str, source: str = "") -> VehicleType:
    """Read vType ``vtype_id`` from a SUMO additional file."""
    where = f"{source}: " if source else ""
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError) as exc:
        raise UserError(f"{where}key '{key}': cannot read {path}: {exc}") from None
    for el in root.iter("vType"):
        if el.get("id") == vtype_id:
            a = el.attrib
            try:
                return VehicleType(
                    id=vtype_id,
                    length_m=float(a.get("length", 5.0)),
                    width_m=float(a.get("width", 1.8)),
                    min_gap_m=float(a.get("minGap", 2.5)),
                    max_speed_mps=float(a.get("maxSpeed", 55.55)),
                    tau_s=float(a.get("tau", 1.0)),
                    attrib=tuple(a.items()),
                )
            except ValueError:
                raise UserError(
                    f"{where}key '{key}': vType {vtype_id!r} in {path.name} has a non-numeric "
                    "size or speed"
                ) from None
    raise UserError(f"{where}key '{key}': vType {vtype_id!r} not found in {path.name}")


@dataclass(frozen=True)
class RouteVehicle:
    """One vehicle of the route file (positions are front bumpers, SUMO's convention)."""

    id: str
    vtype: str
    depart_s: float
    lane: int
    depart_pos_m: float | None  # route position [m]; None: the road's start ("base")
    speed_factor: float
    arrival_speed_mps: float | None = None  # speed to leave the road with [m/s]


def vtype_xml(attrib: Mapping[str, str]) -> str:
    """A ``<vType …/>`` element with these attributes, in their order."""
    body = " ".join(f"{k}={quoteattr(v)}" for k, v in attrib.items())
    return f"<vType {body}/>"


def routes_xml(
    vehicles: Sequence[RouteVehicle],
    road: Road,
    *,
    types_xml: Sequence[str] = (),
    whole_route_id: str = "route.whole",
    whole_route_vehicles: Collection[str] = (),
    comment: str = "",
) -> str:
    """A SUMO route file (text): vehicle types, the routes, the vehicles in the given order.

    Vehicles in ``whole_route_vehicles`` drive the whole route (``whole_route_id``) from their
    route position on; the others leave at ``road.length_m`` (``arrivalPos``) and start on the
    route ``road.<i>`` beginning at the edge of their depart position.
    """
    last, arrival = road.locate(road.length_m)
    full = abs(road.length_m - road.route_length_m) < 1e-6
    arrival_attr = "" if full else f' arrivalPos="{arrival:.2f}"'
    out = ['<?xml version="1.0" encoding="UTF-8"?>']
    if comment:
        out.append(f"<!-- {comment.replace('--', '- -')} -->")
    out.append("<routes>")
    out += [f"    {xml}" for xml in types_xml]
    out.append(f'    <route id="{whole_route_id}" edges="{" ".join(road.edges)}"/>')
    for first in range(last + 1):
        out.append(
            f'    <route id="road.{first}" edges="{" ".join(road.edges[first : last + 1])}"/>'
        )
    for v in vehicles:
        first, on_edge = (0, 0.0) if v.depart_pos_m is None else road.locate(v.depart_pos_m)
        pos_attr = "base" if v.depart_pos_m is None else f"{on_edge:.2f}"
        if v.id in whole_route_vehicles:
            route, leave = whole_route_id, ""
            pos_attr = f"{v.depart_pos_m:.2f}"
        else:
            route, leave = f"road.{first}", arrival_attr
        if v.arrival_speed_mps is not None:
            leave += f' arrivalSpeed="{v.arrival_speed_mps:.2f}"'
        out.append(
            f"    <vehicle id={quoteattr(v.id)} type={quoteattr(v.vtype)} route={quoteattr(route)}"
            f' depart="{v.depart_s:.2f}" departLane="{v.lane}" departPos="{pos_attr}"'
            f' departPosLat="center" departSpeed="max"{leave} speedFactor="{v.speed_factor:.4f}"/>'
        )
    out.append("</routes>")
    return "\n".join(out) + "\n"


def shift_depart_speeds(
    src: Path, dst: Path, dv_mps: Mapping[str, float], speed_limit_mps: float
) -> None:
    """Copy route file ``src`` to ``dst``, adding ``dv_mps[vid]`` [m/s] to each named vehicle's
    ``departSpeed`` and setting its ``speedFactor`` so that it keeps that speed on lanes of
    ``speed_limit_mps``. A named vehicle with a non-zero change that is missing is an error."""
    tree = ET.parse(src)
    found = set()
    for veh in tree.getroot().iter("vehicle"):
        vid = veh.get("id", "")
        if vid in dv_mps and dv_mps[vid] != 0.0:
            v0 = float(veh.get("departSpeed", "0")) + dv_mps[vid]
            veh.set("departSpeed", repr(round(v0, 6)))
            veh.set("speedFactor", repr(round(v0 / speed_limit_mps, 12)))
            found.add(vid)
    missing = {k for k, v in dv_mps.items() if v != 0.0} - found
    if missing:
        raise UserError(f"{src}: vehicles {sorted(missing)} not found for the variant")
    tree.write(dst, encoding="UTF-8", xml_declaration=True)


def network_file(network: str | None, sumocfg: str | None) -> Path:
    """The ``.net.xml`` a run uses: ``network``, else the ``net-file`` of the SUMO
    configuration ``sumocfg`` (relative to its folder, as SUMO reads it)."""
    if network:
        return Path(network)
    if not sumocfg:
        raise UserError("the scenario names neither a network nor a SUMO configuration")
    try:
        root = ET.parse(sumocfg).getroot()
    except (ET.ParseError, OSError) as exc:
        raise UserError(f"{sumocfg}: cannot read the SUMO configuration: {exc}") from None
    for el in root.iter():
        if el.tag in ("net-file", "n"):
            value = el.get("value", "").split(",")[0].strip()
            if value:
                path = Path(value)
                return path if path.is_absolute() else Path(sumocfg).parent / path
    raise UserError(f"{sumocfg}: key 'net-file': missing; a SUMO configuration needs a network")


#: SUMO's words for a departure speed instead of a number (``departSpeed``)
DEPART_SPEED_WORDS = ("random", "max", "desired", "speedLimit", "last", "avg")
#: elements of a route file that define vehicles (a flow's vehicles are ``<flow id>.<n>``)
_VEHICLE_TAGS = ("vehicle", "trip")
_FLOW_TAGS = ("flow",)


def _demand_files(
    network: str | None, routes: Sequence[str], additional: Sequence[str], sumocfg: str | None
) -> list[Path]:
    """The route and additional files SUMO reads for a run (a configuration's own, relative
    to its folder)."""
    if sumocfg is None:
        return [Path(p) for p in (*routes, *additional)]
    from oapp_sumo.config.scenario import sumo_config_options

    opts = sumo_config_options(Path(sumocfg))
    files = []
    for name in ("route-files", "additional-files"):
        for value in opts.get(name, "").split(","):
            if value.strip():
                p = Path(value.strip())
                files.append(p if p.is_absolute() else Path(sumocfg).parent / p)
    return files


def check_demand(scenario: Scenario) -> None:
    """Check the scenario's route files before SUMO starts (a one-line UserError each):

    - the ego's ``departSpeed`` is a speed >= 0 [m/s] or one of SUMO's words
      (:data:`DEPART_SPEED_WORDS`): SUMO itself takes ``nan`` and puts a car with no speed;
    - every event's vehicle is defined (a ``vehicle``/``trip`` id, or ``<flow>.<n>`` of a
      flow), so an event never silently does nothing.

    Files that cannot be parsed are left to SUMO, which names the problem when it starts.
    """
    files = _demand_files(scenario.network, scenario.routes, scenario.additional, scenario.sumocfg)
    ids: set[str] = set()
    flows: set[str] = set()
    ego = scenario.ego.id
    all_read = True
    for path in files:
        try:
            for _, el in ET.iterparse(path, events=("end",)):
                tag = el.tag.rpartition("}")[2]
                vid = el.get("id")
                if vid is not None and tag in _VEHICLE_TAGS:
                    ids.add(vid)
                    if vid == ego:
                        _check_depart_speed(path, vid, el.get("departSpeed"))
                        if not scenario.events:
                            return  # nothing else to look for
                elif vid is not None and tag in _FLOW_TAGS:
                    flows.add(vid)
                if tag in (*_VEHICLE_TAGS, *_FLOW_TAGS):
                    el.clear()
        except (ET.ParseError, OSError):
            all_read = False  # SUMO says what is wrong with it when it starts
    for i, ev in enumerate(scenario.events if all_read else ()):
        v = ev.vehicle
        if v in ids or v.rpartition(".")[0] in flows:
            continue
        known = ", ".join(sorted(ids)[:8]) + (", ..." if len(ids) > 8 else "")
        raise UserError(
            f"scenario '{scenario.name}': key 'events[{i}].vehicle': value {v!r} is not a "
            f"vehicle of the route files (vehicles: {known or 'none'}"
            f"{'; flows: ' + ', '.join(sorted(flows)) if flows else ''})"
        )


def _check_depart_speed(path: Path, vid: str, text: str | None) -> None:
    if text is None or text in DEPART_SPEED_WORDS:
        return
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value >= 0.0):
        raise UserError(
            f"{path}: vehicle {vid!r}: departSpeed {text!r} is not allowed; expected a speed "
            f">= 0 [m/s] or one of {', '.join(DEPART_SPEED_WORDS)}"
        )
