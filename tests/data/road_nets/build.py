"""Build the small SUMO networks of ``tests/test_road_model.py`` with netconvert.

The networks are committed next to this script, so the tests need neither netconvert nor
the time to run it. Rebuild them (after a change here, or to check them against another
SUMO version) from the repository's root with::

    python tests/data/road_nets/build.py

netconvert runs in a temporary folder on relative file names, so the header comment of each
``.net.xml`` names no path of the machine it was built on.
"""

from __future__ import annotations

import math
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import sumolib

HERE = Path(__file__).resolve().parent
W = 3.5  # lane width [m]


def _nodes(*xy: tuple[str, float, float]) -> str:
    return "".join(f'<node id="{n}" x="{x}" y="{y}"/>' for n, x, y in xy)


def _shape(pts) -> str:
    return " ".join(f"{x:.3f},{y:.3f}" for x, y in pts)


def networks() -> dict[str, tuple[str, str, str]]:
    """Name -> (nodes, edges, connections) as plain XML element strings."""
    out: dict[str, tuple[str, str, str]] = {}
    out["straight"] = (
        _nodes(("a", 0, 0), ("b", 600, 0), ("c", 1200, 0)),
        f'<edge id="E1" from="a" to="b" numLanes="3" width="{W}" speed="33.33"/>'
        f'<edge id="E2" from="b" to="c" numLanes="3" width="{W}" speed="33.33"/>',
        "",
    )
    out["default_width"] = (
        _nodes(("a", 0, 0), ("b", 500, 0)),
        '<edge id="E" from="a" to="b" numLanes="2" speed="27.78"/>',
        "",
    )
    three_edges = _nodes(("a", 0, 0), ("b", 300, 0), ("c", 600, 0), ("d", 1000, 0))
    two_three_two = (
        f'<edge id="A" from="a" to="b" numLanes="2" width="{W}"/>'
        f'<edge id="B" from="b" to="c" numLanes="3" width="{W}"/>'
        f'<edge id="C" from="c" to="d" numLanes="2" width="{W}"/>'
    )
    out["accel"] = (
        three_edges,
        two_three_two,
        '<connection from="A" to="B" fromLane="0" toLane="1"/>'
        '<connection from="A" to="B" fromLane="1" toLane="2"/>'
        '<connection from="B" to="C" fromLane="1" toLane="0"/>'
        '<connection from="B" to="C" fromLane="2" toLane="1"/>',
    )
    out["merge"] = (
        three_edges,
        two_three_two,
        '<connection from="A" to="B" fromLane="0" toLane="1"/>'
        '<connection from="A" to="B" fromLane="1" toLane="2"/>'
        '<connection from="B" to="C" fromLane="0" toLane="0"/>'
        '<connection from="B" to="C" fromLane="1" toLane="0"/>'
        '<connection from="B" to="C" fromLane="2" toLane="1"/>',
    )
    out["drop"] = (
        _nodes(("a", 0, 0), ("b", 500, 0), ("c", 1000, 0)),
        f'<edge id="A" from="a" to="b" numLanes="3" width="{W}"/>'
        f'<edge id="B" from="b" to="c" numLanes="2" width="{W}"/>',
        "",
    )
    out["diverge"] = (
        _nodes(("a", 0, 0), ("b", 500, 0), ("c", 1000, 0), ("r", 900, -120)),
        f'<edge id="A" from="a" to="b" numLanes="3" width="{W}" speed="33.33"/>'
        f'<edge id="M" from="b" to="c" numLanes="2" width="{W}" speed="33.33"/>'
        f'<edge id="R" from="b" to="r" numLanes="1" width="{W}" speed="22.22"/>',
        '<connection from="A" to="R" fromLane="0" toLane="0"/>'
        '<connection from="A" to="M" fromLane="1" toLane="0"/>'
        '<connection from="A" to="M" fromLane="2" toLane="1"/>',
    )
    out["onramp"] = (
        _nodes(("a", 0, 0), ("o", 150, -120), ("b", 500, 0), ("c", 800, 0), ("d", 1200, 0)),
        f'<edge id="H1" from="a" to="b" numLanes="2" width="{W}"/>'
        f'<edge id="O" from="o" to="b" numLanes="1" width="{W}"/>'
        f'<edge id="H2" from="b" to="c" numLanes="3" width="{W}"/>'
        f'<edge id="H3" from="c" to="d" numLanes="2" width="{W}"/>',
        '<connection from="O" to="H2" fromLane="0" toLane="0"/>'
        '<connection from="H1" to="H2" fromLane="0" toLane="1"/>'
        '<connection from="H1" to="H2" fromLane="1" toLane="2"/>'
        '<connection from="H2" to="H3" fromLane="1" toLane="0"/>'
        '<connection from="H2" to="H3" fromLane="2" toLane="1"/>',
    )
    out["median"] = (
        _nodes(("a", 0, 0), ("b", 800, 0)),
        f'<edge id="E" from="a" to="b" numLanes="4" width="{W}">'
        '<lane index="3" disallow="all" width="2.0"/></edge>',
        "",
    )
    out["shoulder"] = (
        _nodes(("a", 0, 0), ("b", 800, 0)),
        f'<edge id="E" from="a" to="b" numLanes="3" width="{W}">'
        '<lane index="0" disallow="all" width="2.5"/></edge>',
        "",
    )
    # one edge whose shape has 35 degree kinks (lanes with real corners)
    kink = math.radians(35.0)
    pts = [(0.0, 0.0)]
    for h in (0.0, kink, 0.0, -kink, 0.0):
        pts.append((pts[-1][0] + 250.0 * math.cos(h), pts[-1][1] + 250.0 * math.sin(h)))
    out["kinks"] = (
        _nodes(("a", *pts[0]), ("b", *pts[-1])),
        f'<edge id="K" from="a" to="b" numLanes="3" width="{W}" shape="{_shape(pts)}"/>',
        "",
    )
    # the same polyline as separate edges meeting at nodes (junction lanes at the kinks)
    names = [f"n{i}" for i in range(len(pts))]
    out["node_kinks"] = (
        _nodes(*[(n, x, y) for n, (x, y) in zip(names, pts, strict=True)]),
        "".join(
            f'<edge id="K{i}" from="{names[i]}" to="{names[i + 1]}" numLanes="3" width="{W}"/>'
            for i in range(len(pts) - 1)
        ),
        "",
    )
    # a left bend: one 3.5 m lane whose centre has radius 250 m (edge line = left border)
    r_edge = 250.0 - 0.5 * W
    ang = np.linspace(-math.pi / 2, -math.pi / 2 + math.radians(80.0), 141)
    arc = [(r_edge * math.cos(a), r_edge * math.sin(a) + r_edge) for a in ang]
    bend = [(-200.0, 0.0), *arc]
    end = arc[-1]
    heading = ang[-1] + math.pi / 2
    bend.append((end[0] + 200.0 * math.cos(heading), end[1] + 200.0 * math.sin(heading)))
    out["bend"] = (
        _nodes(("a", *bend[0]), ("b", *bend[-1])),
        f'<edge id="R" from="a" to="b" numLanes="1" width="{W}" shape="{_shape(bend)}"/>',
        "",
    )
    # a bus lane (lane 0) through a node with a 35 degree kink, so that its junction lane is
    # real and also bus-only; and a cycle path, an edge no car may use
    kink_xy = (250.0 + 250.0 * math.cos(kink), 250.0 * math.sin(kink))
    out["bus_lane"] = (
        _nodes(("a", 0, 0), ("b", 250, 0), ("c", *kink_xy), ("p", 0, -100), ("q", 100, -100)),
        f'<edge id="E1" from="a" to="b" numLanes="3" width="{W}">'
        '<lane index="0" allow="bus"/></edge>'
        f'<edge id="E2" from="b" to="c" numLanes="3" width="{W}">'
        '<lane index="0" allow="bus"/></edge>'
        '<edge id="F" from="p" to="q" numLanes="1" allow="bicycle"/>',
        "",
    )
    # a 45 degree left turn across oncoming traffic: SUMO splits its junction lane in two (an
    # internal junction where the turning car waits), a connection with two via lanes
    out["left_turn"] = (
        _nodes(("w", -200, 0), ("c", 0, 0), ("e", 200, 0), ("n", 150, 150)),
        f'<edge id="WC" from="w" to="c" numLanes="1" width="{W}"/>'
        f'<edge id="EC" from="e" to="c" numLanes="1" width="{W}"/>'
        f'<edge id="CW" from="c" to="w" numLanes="1" width="{W}"/>'
        f'<edge id="CN" from="c" to="n" numLanes="1" width="{W}"/>',
        "",
    )
    # two lanes dropped on the left, the kept two connected without being aligned: SUMO's
    # lanes sit right of the edge line, so the kept lanes jump 2 W sideways in the junction
    out["left_drop"] = (
        _nodes(("a", 0, 0), ("b", 600, 0), ("c", 1200, 0)),
        f'<edge id="A" from="a" to="b" numLanes="4" width="{W}"/>'
        f'<edge id="B" from="b" to="c" numLanes="2" width="{W}"/>',
        '<connection from="A" to="B" fromLane="0" toLane="0"/>'
        '<connection from="A" to="B" fromLane="1" toLane="1"/>',
    )
    return out


def build(name: str, nodes: str, edges: str, connections: str, out_dir: Path) -> Path:
    """Write the plain XML of one network and netconvert it to ``out_dir / name.net.xml``."""
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        (folder / "n.nod.xml").write_text(f"<nodes>{nodes}</nodes>")
        (folder / "e.edg.xml").write_text(f"<edges>{edges}</edges>")
        cmd = [
            sumolib.checkBinary("netconvert"),
            "--node-files=n.nod.xml",
            "--edge-files=e.edg.xml",
            f"--output-file={name}.net.xml",
            "--no-turnarounds",
            "--offset.disable-normalization",
        ]
        if connections:
            (folder / "c.con.xml").write_text(f"<connections>{connections}</connections>")
            cmd.append("--connection-files=c.con.xml")
        res = subprocess.run(cmd, cwd=folder, capture_output=True, text=True, check=False)
        if res.returncode != 0:
            raise RuntimeError(f"netconvert failed for {name}: {res.stderr}")
        out = out_dir / f"{name}.net.xml"
        shutil.copyfile(folder / f"{name}.net.xml", out)
    return out


def main() -> None:
    for name, (nodes, edges, connections) in networks().items():
        print(build(name, nodes, edges, connections, HERE).name)


if __name__ == "__main__":
    main()
