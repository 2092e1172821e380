"""What SUMO's own driver does with a vehicle: the reference the planner is compared to.

A helper module for the tests (not a test file). ``sumo_driver_reference`` runs the plain
``sumo`` binary (a subprocess, so it never competes with libsumo in the test process) on a
``.sumocfg``, records the FCD of one vehicle only (``--device.fcd.explicit``) and its trip
information, and summarises them.
"""

from __future__ import annotations

import math
import os
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import sumolib

FCD_ATTRIBUTES = "x,y,speed,pos,lane,posLat,odometer"


def _environment(sumo: str) -> dict[str, str]:
    """The subprocess environment; SUMO_HOME from the binary's install if it is not set."""
    env = dict(os.environ)
    if not env.get("SUMO_HOME"):
        home = Path(sumo).resolve().parents[1]
        if (home / "data" / "xsd").is_dir():
            env["SUMO_HOME"] = str(home)
    return env


def sumo_driver_reference(sumocfg: Path, ego_id: str, end_s: float, tmp_dir: Path) -> dict:
    """Run plain SUMO on ``sumocfg`` until ``end_s`` and summarise vehicle ``ego_id``.

    Returns a dict with

    - ``departed`` (bool), ``depart_s`` (float or None): first FCD time stamp of the vehicle;
    - ``arrived`` (bool), ``arrival_s`` (float or None): from the trip information;
    - ``distance_m``: distance travelled, the sum of the position increments along the lanes
      (a lane change keeps the position; an edge change adds the rest of the old lane);
      SUMO's own odometer is given as ``odometer_m`` for comparison;
    - ``route_length_m``: the route length SUMO reports in the trip info (None if unfinished);
    - ``max_lateral_offset_m``: the largest ``|posLat|`` (lateral offset from the lane centre);
    - ``max_speed_mps``, ``samples`` (number of FCD records), ``returncode``, ``errors`` (the
      lines of SUMO's stderr that start with ``Error``), ``teleports`` (warnings about it).

    Raises RuntimeError if SUMO exits with a non-zero code.
    """
    tmp_dir = Path(tmp_dir)
    tmp_dir.mkdir(parents=True, exist_ok=True)
    fcd = tmp_dir / f"{Path(sumocfg).stem}.{ego_id}.fcd.xml"
    trips = tmp_dir / f"{Path(sumocfg).stem}.{ego_id}.tripinfo.xml"
    sumo = sumolib.checkBinary("sumo")
    cmd = [
        sumo,
        "-c",
        str(sumocfg),
        "--end",
        f"{end_s:g}",
        "--device.fcd.explicit",
        ego_id,
        "--fcd-output",
        str(fcd),
        "--fcd-output.attributes",
        FCD_ATTRIBUTES,
        "--tripinfo-output",
        str(trips),
        "--device.tripinfo.explicit",
        ego_id,
        "--no-step-log",
        "true",
    ]
    res = subprocess.run(cmd, capture_output=True, text=True, check=False, env=_environment(sumo))
    if res.returncode != 0:
        raise RuntimeError(f"sumo exited with {res.returncode}:\n{res.stderr[-2000:]}")
    lane_lengths = _lane_lengths(Path(sumocfg))
    times: list[float] = []
    distance = 0.0
    odometer = 0.0
    max_lat = 0.0
    max_speed = 0.0
    prev: tuple[str, float] | None = None
    for _, elem in ET.iterparse(fcd, events=("end",)):
        if elem.tag != "timestep":
            continue
        for veh in elem.iter("vehicle"):
            if veh.get("id") != ego_id:
                continue
            lane = veh.get("lane", "")
            pos = float(veh.get("pos", "0"))
            times.append(float(elem.get("time", "nan")))
            if prev is not None:
                distance += _increment(prev, (lane, pos), lane_lengths)
            prev = (lane, pos)
            odometer = float(veh.get("odometer", odometer))
            max_lat = max(max_lat, abs(float(veh.get("posLat", "0"))))
            max_speed = max(max_speed, float(veh.get("speed", "0")))
        elem.clear()
    arrival_s = None
    route_length = None
    if trips.is_file():
        for info in ET.parse(trips).getroot().iter("tripinfo"):
            if info.get("id") == ego_id and float(info.get("arrival", "-1")) >= 0:
                arrival_s = float(info.get("arrival"))
                route_length = float(info.get("routeLength", "nan"))
    if arrival_s is not None and prev is not None:
        # the last step on the route is not in the FCD: the vehicle left at the lane end
        distance += max(0.0, lane_lengths.get(prev[0], prev[1]) - prev[1])
    stderr = res.stderr.splitlines()
    return {
        "departed": bool(times),
        "depart_s": times[0] if times else None,
        "arrived": arrival_s is not None,
        "arrival_s": arrival_s,
        "distance_m": distance,
        "odometer_m": odometer,
        "route_length_m": route_length,
        "max_lateral_offset_m": max_lat,
        "max_speed_mps": max_speed,
        "samples": len(times),
        "returncode": res.returncode,
        "errors": [line for line in stderr if line.startswith("Error")],
        "teleports": [line for line in stderr if "teleport" in line.lower()],
    }


def _increment(
    prev: tuple[str, float], cur: tuple[str, float], lane_lengths: dict[str, float]
) -> float:
    """Distance along the road between two FCD records (lane id, position on the lane)."""
    (lane0, pos0), (lane1, pos1) = prev, cur
    if lane0 == lane1 or _edge(lane0) == _edge(lane1):
        return max(0.0, pos1 - pos0)
    # moved on to the next lane (possibly through an internal lane)
    rest = lane_lengths.get(lane0, pos0) - pos0
    return max(0.0, rest) + pos1


def _edge(lane_id: str) -> str:
    return lane_id.rsplit("_", 1)[0]


def _lane_lengths(sumocfg: Path) -> dict[str, float]:
    """Lane lengths of the network named in ``sumocfg`` (internal lanes included)."""
    root = ET.parse(sumocfg).getroot()
    net_elem = root.find("./input/net-file")
    if net_elem is None:
        return {}
    net_file = (Path(sumocfg).parent / net_elem.get("value", "")).resolve()
    lengths: dict[str, float] = {}
    for _, elem in ET.iterparse(net_file, events=("end",)):
        if elem.tag == "lane":
            lengths[elem.get("id", "")] = float(elem.get("length", "nan"))
    return {k: v for k, v in lengths.items() if not math.isnan(v)}
