"""The zoo of small SUMO highway cases (oapp_sumo/data/zoo): network facts and SUMO's driver.

The network checks read the committed ``.net.xml`` with sumolib. The ``sumo``-marked tests run
the plain ``sumo`` binary (a subprocess) through ``sumo_reference.sumo_driver_reference`` and
check that SUMO's own driver takes the ego to the end of its route.
"""

from __future__ import annotations

import itertools
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import sumolib
from sumo_reference import sumo_driver_reference

ZOO = Path(__file__).resolve().parents[1] / "oapp_sumo" / "data" / "zoo"
CASES = sorted(d.name for d in ZOO.iterdir() if (d / f"{d.name}.sumocfg").is_file())
EXPECTED_CASES = {
    "accel-lane",
    "bend-r250",
    "depart-zero",
    "kinks-35deg",
    "lane-drop",
    "median-disallow",
    "narrow-3p2",
    "offramp-diverge",
    "onramp-merge",
    "two-lane",
}


def net(case: str) -> sumolib.net.Net:
    return sumolib.net.readNet(str(ZOO / case / f"{case}.net.xml"), withInternal=True)


def ego(case: str) -> ET.Element:
    root = ET.parse(ZOO / case / f"{case}.rou.xml").getroot()
    found = [v for v in root.iter("vehicle") if v.get("id") == "ego"]
    assert len(found) == 1, f"{case}: expected one vehicle 'ego'"
    return found[0]


def ego_route(case: str) -> list[str]:
    route = ego(case).find("route")
    assert route is not None
    return route.get("edges", "").split()


def route_length(case: str) -> float:
    n = net(case)
    return sum(n.getEdge(e).getLength() for e in ego_route(case))


def test_all_cases_present() -> None:
    assert set(CASES) == EXPECTED_CASES


@pytest.mark.parametrize("case", CASES)
def test_case_files_and_ego(case: str) -> None:
    d = ZOO / case
    for suffix in (".nod.xml", ".edg.xml", ".net.xml", ".rou.xml", ".sumocfg"):
        assert (d / f"{case}{suffix}").is_file()
    cfg = ET.parse(d / f"{case}.sumocfg").getroot()
    assert cfg.find("./time/begin").get("value") == "0"
    assert float(cfg.find("./time/step-length").get("value")) == pytest.approx(0.1)
    assert cfg.find("output") is None
    assert cfg.find(".//lateral-resolution") is None
    root = ET.parse(d / f"{case}.rou.xml").getroot()
    vtype = next(t for t in root.iter("vType") if t.get("id") == "ego")
    assert {k: float(vtype.get(k)) for k in ("length", "width", "maxSpeed", "accel", "decel")} == {
        "length": 4.5,
        "width": 1.8,
        "maxSpeed": 36.0,
        "accel": 2.6,
        "decel": 4.5,
    }
    veh = ego(case)
    assert veh.get("type") == "ego"
    assert float(veh.get("depart")) <= 5.0
    assert list(root.iter("flow")), "background traffic is given as flows"
    for flow in root.iter("flow"):
        assert flow.get("period") is not None, "fixed departures (period), no random flows"
    # the route is connected and ends at a dead end
    n = net(case)
    edges = [n.getEdge(e) for e in ego_route(case)]
    for a, b in itertools.pairwise(edges):
        assert b in a.getOutgoing(), f"{a.getID()} -> {b.getID()} not connected"
    assert not edges[-1].getOutgoing()
    assert edges[-1].getToNode().getType() == "dead_end"
    assert 1500.0 <= route_length(case) <= 3000.0


def test_narrow_lane_widths() -> None:
    lanes = net("narrow-3p2").getEdge("road").getLanes()
    assert len(lanes) == 3
    assert [lane.getWidth() for lane in lanes] == pytest.approx([3.2, 3.2, 3.2])
    assert net("narrow-3p2").getEdge("road").getLength() == pytest.approx(2000.0)


def test_two_lane() -> None:
    edge = net("two-lane").getEdge("road")
    assert edge.getLaneNumber() == 2
    assert edge.getLength() == pytest.approx(2000.0)


def test_median_lane_disallows_all() -> None:
    n = net("median-disallow")
    for edge_id in ("west", "east"):
        lanes = n.getEdge(edge_id).getLanes()
        assert len(lanes) == 4
        assert all(lane.allows("passenger") for lane in lanes[:3])
        assert not lanes[3].allows("passenger")
        assert not lanes[3].allows("truck")
    assert ego("median-disallow").get("departLane") == "2"


def test_onramp_acceleration_lane() -> None:
    n = net("onramp-merge")
    accel = n.getEdge("accel")
    assert n.getEdge("main_in").getLaneNumber() == 2
    assert accel.getLaneNumber() == 3
    assert n.getEdge("main_out").getLaneNumber() == 2
    assert n.getEdge("ramp").getLaneNumber() == 1
    # the ramp feeds the acceleration lane accel_0, which ends (no successor)
    ramp_targets = [c.getToLane().getID() for c in n.getEdge("ramp").getLanes()[0].getOutgoing()]
    assert ramp_targets == ["accel_0"]
    assert not accel.getLanes()[0].getOutgoing()
    assert ego_route("onramp-merge")[0] == "ramp"


def test_offramp_diverge() -> None:
    n = net("offramp-diverge")
    assert n.getEdge("main_in").getLaneNumber() == 3
    assert n.getEdge("offramp").getLaneNumber() == 1
    assert ego_route("offramp-diverge")[-1] == "offramp"
    assert ego("offramp-diverge").get("departLane") in ("1", "2")
    # only the rightmost lane of the deceleration edge leads to the off-ramp
    decel = n.getEdge("decel")
    to_ramp = [
        lane.getIndex()
        for lane in decel.getLanes()
        if any(c.getTo().getID() == "offramp" for c in lane.getOutgoing())
    ]
    assert to_ramp == [0]


def test_lane_drop() -> None:
    n = net("lane-drop")
    three, two = n.getEdge("three"), n.getEdge("two")
    assert (three.getLaneNumber(), two.getLaneNumber()) == (3, 2)
    assert not three.getLanes()[0].getOutgoing()
    assert ego("lane-drop").get("departLane") == "0"


def test_accel_lane_counts() -> None:
    n = net("accel-lane")
    assert [n.getEdge(e).getLaneNumber() for e in ego_route("accel-lane")] == [2, 3, 2]
    # the added lane is on the right (index 0) and ends
    assert not n.getEdge("b").getLanes()[0].getOutgoing()


def test_bend_radius() -> None:
    """The edge reference line (left border, default spreadType) is a 250 m circle."""
    n = net("bend-r250")
    bend = n.getEdge("bend")
    assert bend.getLaneNumber() == 3
    centre = (500.0, 250.0)
    for lane in bend.getLanes():
        shape = lane.getShape()
        assert len(shape) > 100, "finely sampled"
        # lane i centre: 250 m + (number of lanes to its left + 0.5) lane widths
        expect = 250.0 + (2 - lane.getIndex() + 0.5) * lane.getWidth()
        radii = [math.dist(p, centre) for p in shape]
        assert min(radii) == pytest.approx(expect, abs=0.02)
        assert max(radii) == pytest.approx(expect, abs=0.02)
    # 90 degrees: the exit runs along +y
    (x0, y0), (x1, y1) = n.getNode("b1").getCoord(), n.getNode("n1").getCoord()
    assert x1 - x0 == pytest.approx(0.0) and y1 - y0 > 0


def test_kinks_35deg() -> None:
    n = net("kinks-35deg")
    route = ego_route("kinks-35deg")
    assert len(route) >= 4
    headings = []
    for e in route:
        (x0, y0), (x1, y1) = (
            n.getEdge(e).getFromNode().getCoord(),
            n.getEdge(e).getToNode().getCoord(),
        )
        headings.append(math.degrees(math.atan2(y1 - y0, x1 - x0)))
        assert n.getEdge(e).getLaneNumber() == 3
    kinks = [abs(b - a) for a, b in itertools.pairwise(headings)]
    assert kinks == pytest.approx([35.0] * len(kinks), abs=0.01)


def test_depart_zero() -> None:
    assert ego("depart-zero").get("departSpeed") == "0"


@pytest.mark.sumo
@pytest.mark.parametrize("case", CASES)
def test_sumo_driver_arrives(case: str, tmp_path: Path) -> None:
    ref = sumo_driver_reference(ZOO / case / f"{case}.sumocfg", "ego", 150.0, tmp_path)
    assert ref["errors"] == []
    assert ref["teleports"] == []
    assert ref["departed"] and ref["depart_s"] <= 5.0
    assert ref["arrived"], f"{case}: SUMO's driver did not bring the ego to the end"
    assert ref["distance_m"] == pytest.approx(route_length(case), rel=0.01)
    assert ref["route_length_m"] == pytest.approx(ref["distance_m"], rel=0.01)


PUBLIC = Path(__file__).resolve().parent / "data" / "public"
PUBLIC_EGOS = {
    "flow-i210": ("i210.sumocfg", "ego"),
    "flow-i24": ("i24.sumocfg", "ego"),
    "sumo-game-highway": ("highway.sumocfg", "highway.0"),
}


@pytest.mark.parametrize("name", sorted(PUBLIC_EGOS))
def test_public_scenario_documented(name: str) -> None:
    origin = (PUBLIC / name / "ORIGIN.md").read_text()
    cfg, ego_id = PUBLIC_EGOS[name]
    assert "licence" in origin.lower() and "commit" in origin.lower()
    assert ego_id in origin
    root = ET.parse(PUBLIC / name / cfg).getroot()
    assert root.find("output") is None
    assert root.find("gui_only") is None


@pytest.mark.sumo
@pytest.mark.parametrize("name", sorted(PUBLIC_EGOS))
def test_public_scenario_runs(name: str, tmp_path: Path) -> None:
    cfg, ego_id = PUBLIC_EGOS[name]
    ref = sumo_driver_reference(PUBLIC / name / cfg, ego_id, 120.0, tmp_path)
    assert ref["errors"] == []
    assert ref["departed"]
    assert ref["distance_m"] > 1000.0
