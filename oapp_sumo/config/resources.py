"""The package's shipped data: networks, routes, parameter sets and scenarios.

They live in ``oapp_sumo/data/`` inside the installed package (the repository's top-level
``networks/``, ``routes/``, ``controllers/`` and ``scenarios/`` are links to them) and are found
with :mod:`importlib.resources`, so a wheel installed anywhere finds them.
"""

from __future__ import annotations

import atexit
import contextlib
from importlib.resources import as_file, files
from pathlib import Path

_STACK = contextlib.ExitStack()
atexit.register(_STACK.close)


def data_dir(name: str) -> Path:
    """Folder ``name`` (``networks``, ``routes``, ``controllers``, ``scenarios``) of the data."""
    res = files("oapp_sumo").joinpath("data", name)
    if isinstance(res, Path):
        return res
    return Path(_STACK.enter_context(as_file(res)))  # a zipped install: extracted once


CONTROLLERS_DIR = data_dir("controllers")
NETWORKS_DIR = data_dir("networks")
ROUTES_DIR = data_dir("routes")
SCENARIOS_DIR = data_dir("scenarios")
