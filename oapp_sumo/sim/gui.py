"""Watching a run in sumo-gui: what the ego perceives, its blind area and its local path.

:class:`GuiView` is a callback of a run on the ``traci`` backend (sumo-gui). Each step it
colours the vehicles around the ego by the ego's perception label, draws the blind area
(one shadow polygon per occluding vehicle, from the sensor point) and the planner's local
path, keeps the view on the ego and, every ``screenshot_every_s`` simulated seconds, has
sumo-gui save the view as ``t<time>.png``. It changes only what sumo-gui shows, never the
traffic; every call goes through :class:`~oapp_sumo.sim.sumo_adapter.SumoAdapter`.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from oapp_sumo.core.blind_area import shadow_polygons
from oapp_sumo.core.perception import Label
from oapp_sumo.sim.callbacks import RunCallback
from oapp_sumo.sim.step import StepRecord

if TYPE_CHECKING:
    from oapp_sumo.sim.runner import Run
    from oapp_sumo.sim.sumo_adapter import SumoAdapter

RGBA = tuple[int, int, int, int]

#: the ego's colour (magenta: nothing else in sumo-gui's default scheme has it)
EGO_COLOR: RGBA = (255, 0, 255, 255)
#: vehicle colour per perception label
LABEL_COLORS: dict[Label, RGBA] = {
    Label.VISIBLE: (40, 200, 40, 255),
    Label.OCCLUDED: (110, 110, 110, 255),
    Label.EMERGED: (255, 140, 0, 255),
    Label.OUT_OF_RANGE: (170, 200, 255, 255),
}
#: light and translucent: it shows on the black asphalt as on the white ground
SHADOW_COLOR: RGBA = (90, 140, 255, 100)
PATH_COLOR: RGBA = (0, 220, 255, 255)
#: at most this many shadow polygons are drawn (the nearest occluders)
MAX_SHADOWS = 12
#: sumo-gui's zoom [%] while it follows the ego
TRACK_ZOOM = 1200.0
#: sumo-gui's drawing layers of the shadows and the path (above the lanes, below vehicles)
SHADOW_LAYER = 20
PATH_LAYER = 21
SHADOW_ID = "oapp.shadow.{}"
PATH_ID = "oapp.path"


def screenshot_name(time_s: float) -> str:
    """The file name of the screenshot at simulated time ``time_s`` [s]: ``t0012.50.png``."""
    return f"t{time_s:07.2f}.png"


def _open_line(points_xy: np.ndarray) -> np.ndarray:
    """A polyline as a polygon outline: there and back along the same points, so that the
    closing edge sumo-gui draws retraces the line instead of cutting across a bend."""
    p = np.asarray(points_xy, float)
    return np.concatenate([p, p[-2:0:-1]]) if len(p) > 2 else p


class GuiView(RunCallback):
    """Draws the ego's view into sumo-gui and takes screenshots (see the module)."""

    def __init__(
        self,
        sensor_range_m: float,
        screenshot_dir: Path | None = None,
        screenshot_every_s: float = 1.0,
        *,
        max_shadows: int = MAX_SHADOWS,
        zoom: float = TRACK_ZOOM,
    ) -> None:
        if not (math.isfinite(screenshot_every_s) and screenshot_every_s > 0):
            raise ValueError(f"screenshot_every_s must be > 0, got {screenshot_every_s!r}")
        self.sensor_range_m = float(sensor_range_m)
        self.screenshot_dir = None if screenshot_dir is None else Path(screenshot_dir)
        self.screenshot_every_s = float(screenshot_every_s)
        self.max_shadows = int(max_shadows)
        self.zoom = float(zoom)
        self.screenshots: list[Path] = []
        self._sumo: SumoAdapter | None = None
        self._ego = ""
        self._next_shot_s = -math.inf
        self._shadows = 0

    def on_start(self, run: Run) -> None:
        assert run.sumo is not None
        self._sumo, self._ego = run.sumo, run.scenario.ego.id
        self._sumo.set_vehicle_color(self._ego, EGO_COLOR)
        self._sumo.track_vehicle(self._ego, self.zoom)
        if self.screenshot_dir is not None:
            self.screenshot_dir.mkdir(parents=True, exist_ok=True)

    def on_step(self, record: StepRecord) -> None:
        sumo = self._sumo
        if sumo is None:
            return
        around = record.around
        for vid, label in zip(around.ids, record.perception.labels, strict=True):
            sumo.set_vehicle_color(vid, LABEL_COLORS[Label(int(label))])
        self._draw_shadows(sumo, record)
        if len(record.path_xy) >= 2:
            sumo.draw_polygon(
                PATH_ID,
                _open_line(record.path_xy),
                PATH_COLOR,
                fill=False,
                layer=PATH_LAYER,
                line_width_m=0.4,
            )
        if self.screenshot_dir is not None and record.time_s >= self._next_shot_s - 1e-9:
            path = self.screenshot_dir / screenshot_name(record.time_s)
            sumo.screenshot(str(path.absolute()))
            self.screenshots.append(path)
            start = record.time_s if math.isinf(self._next_shot_s) else self._next_shot_s
            self._next_shot_s = start + self.screenshot_every_s

    def _draw_shadows(self, sumo: SumoAdapter, record: StepRecord) -> None:
        """The shadows of the nearest occluders within range, at most ``max_shadows``."""
        boxes = record.around.boxes()
        if len(boxes):
            dist = np.hypot(boxes[:, 0] - record.sensor_xy[0], boxes[:, 1] - record.sensor_xy[1])
            boxes = boxes[np.argsort(dist)]
        polygons = shadow_polygons(record.sensor_xy, boxes, self.sensor_range_m)
        polygons = polygons[: self.max_shadows]
        for i, poly in enumerate(polygons):
            sumo.draw_polygon(
                SHADOW_ID.format(i), poly, SHADOW_COLOR, fill=True, layer=SHADOW_LAYER
            )
        for i in range(len(polygons), self._shadows):
            sumo.remove_polygon(SHADOW_ID.format(i))
        self._shadows = len(polygons)

    def result(self) -> list[str]:
        return [str(p) for p in self.screenshots]
