"""Micro-benchmarks of the planning core, per call (min of 5 repeats).

Run: python benchmarks/core_micro.py. RSS state, occlusion and perception at 60 vehicles,
one 0.05 s bicycle step, and the road model's cross-section at 40 stations.
"""

import math
import timeit

import numpy as np

from oapp_sumo.core import dynamics, occlusion, rss
from oapp_sumo.core.occlusion import SensorParams
from oapp_sumo.core.perception import Perception, PerceptionParams

rng = np.random.default_rng(0)
n = 60
ox = rng.uniform(-100, 200, n)
oy = rng.choice([0, 3.5, 7.0], n)
ov = rng.uniform(20, 33, n)
t = timeit.repeat(
    lambda: rss.rss_state(
        0.0,
        30.0,
        0.0,
        0.0,
        ox,
        ov,
        oy,
        np.zeros(n),
        ego_length_m=4.5,
        ego_width_m=1.8,
        ob_length_m=np.full(n, 4.5),
        ob_width_m=np.full(n, 1.8),
        params=rss.RSSParams(),
    ),
    number=200,
    repeat=5,
)
print(f"rss_state, 60 obstacles: {min(t) / 200 * 1e6:.0f} us")
boxes = np.column_stack([ox, oy, np.full(n, 4.5), np.full(n, 1.8), np.zeros(n)])
t = timeit.repeat(lambda: occlusion.occluded(np.array([2.2, 0.0]), boxes), number=200, repeat=5)
print(f"occlusion.occluded, 60 boxes: {min(t) / 200 * 1e3:.3f} ms")
p = Perception(SensorParams(range_m=200.0, fov_rad=2 * math.pi), PerceptionParams())
ids = [f"v{i}" for i in range(n)]
k = [0]


def upd():
    k[0] += 1
    p.update(0.05 * k[0], np.array([2.2, 0.0]), 0.0, ids, boxes, np.ones(n, bool))


t = timeit.repeat(upd, number=200, repeat=5)
print(f"Perception.update, 60 boxes: {min(t) / 200 * 1e3:.3f} ms")
vp = dynamics.BicycleParams()
s = dynamics.BicycleState(0, 0, 0, 30.0, 0, 0)
u = dynamics.BicycleInput(math.radians(2), 0.0)
t = timeit.repeat(lambda: dynamics.step(s, u, 0.05, vp), number=500, repeat=5)
print(f"dynamics.step, 0.05 s at 5 ms RK4 sub-steps: {min(t) / 500 * 1e6:.0f} us")

# The road model's cross-section at 40 stations (was a timed unit test; timings live here).
from pathlib import Path  # noqa: E402

from oapp_sumo.sim.road_model import RouteRoad  # noqa: E402

net = Path(__file__).resolve().parents[1] / "networks" / "straight" / "straight.net.xml"
road = RouteRoad.from_net(net, ["road"])
stations_m = np.linspace(250.0, 400.0, 40)
t = timeit.repeat(lambda: road.cross_section(stations_m), number=2000, repeat=5)
print(f"road model cross_section, 40 stations: {min(t) / 2000 * 1e6:.1f} us")
