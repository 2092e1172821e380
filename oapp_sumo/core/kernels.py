"""The compiled kernels of the pure-maths layer (``_kernels.c``), where they were built.

``pip install`` compiles them with the machine's C compiler and Python's headers; where there
is none, the install goes on without them and every caller runs its Python reference. Each
kernel gives bit for bit the result of its reference (``tests/test_kernels.py``; a NaN is a
NaN where the reference's is, its sign and payload not promised):

* ``follow``: the local path (``potential.PathField.follow``);
* ``frenet``: arrays of points onto a road line (``frames.Centerline.to_frenet``);
* ``occlusion_rays``, ``occlusion_intervals``, ``occlusion_union``:
  ``occlusion.compute_occlusion`` between its numpy trigonometry;
* ``bicycle_step``: ``dynamics.step``;
* ``rss_state``: ``rss.rss_state`` of one ego against arrays of obstacles;
* ``boxes_overlap``: ``geometry.boxes_overlap``;
* ``perception_labels``: the label state machine of ``perception.Perception.update``;
* ``road_rows``: ``route_road.RouteRoad``'s cross-sections (and which rows change);
* ``speed_ahead``: ``route_road.speed_ahead_mps``;
* ``path_projection``: the projection of ``control.TrackingController.command``;
* ``to_world``: ``frames.Centerline.to_world`` of arrays (up to numpy's arctan2).

``OAPP_SUMO_KERNELS=python`` runs the references even where the kernels were built
(``compiled``, the default, uses them). A module built from other source (an editable
install after ``git pull`` without ``pip install -e .``: its ABI differs, a function is
missing, or ``_kernels.c`` is newer than it) is not used: a warning says so and the
references run. The last test goes by the files' times, so a checkout that rewrites
``_kernels.c`` unchanged also asks for the rebuild.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path
from types import ModuleType

#: the environment variable; ``python`` runs the Python references, ``compiled`` the kernels
KERNELS_ENV = "OAPP_SUMO_KERNELS"
KERNELS_CHOICES = ("compiled", "python")
#: the interface's version, KERNELS_ABI of _kernels.c
ABI = 3
FUNCTIONS = (
    "follow",
    "frenet",
    "occlusion_union",
    "occlusion_rays",
    "occlusion_intervals",
    "bicycle_step",
    "rss_state",
    "boxes_overlap",
    "perception_labels",
    "speed_ahead",
    "path_projection",
    "to_world",
    "road_rows",
)


def env_choice() -> str:
    """The value of ``OAPP_SUMO_KERNELS`` (lower case; unset or empty: ``compiled``)."""
    return os.environ.get(KERNELS_ENV, "").strip().lower() or "compiled"


def env_error() -> str | None:
    """A one-line error if ``OAPP_SUMO_KERNELS`` holds a value that is not allowed."""
    value = env_choice()
    if value in KERNELS_CHOICES:
        return None
    raw = os.environ.get(KERNELS_ENV, "")
    return f"environment {KERNELS_ENV}={raw!r}: expected one of {', '.join(KERNELS_CHOICES)}"


def stale_reason(module: ModuleType) -> str | None:
    """Why ``module`` is not the build of this source (None: it is)."""
    if getattr(module, "ABI", None) != ABI:
        return f"its ABI is {getattr(module, 'ABI', None)!r}, this source's {ABI}"
    missing = [f for f in FUNCTIONS if not callable(getattr(module, f, None))]
    if missing:
        return f"it has no {', '.join(missing)}"
    built = getattr(module, "__file__", None)
    source = Path(__file__).with_name("_kernels.c")
    try:
        if built and source.stat().st_mtime > Path(built).stat().st_mtime:
            return f"{source.name} is newer than {Path(built).name}"
    except OSError:  # an installed wheel ships no source: nothing to compare
        pass
    return None


def _load() -> ModuleType | None:
    if env_choice() == "python":
        return None
    try:
        from oapp_sumo.core import _kernels
    except ImportError:
        return None
    why = stale_reason(_kernels)
    if why is not None:
        warnings.warn(
            f"oapp_sumo's compiled kernels are not used ({why}): rebuild them with "
            "`pip install -e .`; the Python references run, with the same results, slower",
            RuntimeWarning,
            stacklevel=2,
        )
        return None
    return _kernels


#: the compiled module, or None (not built, stale, or ``OAPP_SUMO_KERNELS=python``)
compiled: ModuleType | None = _load()
