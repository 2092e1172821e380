"""The compiled kernels of the pure-maths layer (``_kernels.c``), where they were built.

``pip install`` compiles them with the machine's C compiler and Python's headers; where there
is none, the install goes on without them and every caller runs its Python reference. Each
kernel gives bit for bit the result of its reference (``tests/test_kernels.py``).
``OAPP_SUMO_KERNELS=python`` runs the references even where the kernels were built.
"""

from __future__ import annotations

import os
from types import ModuleType

#: the environment variable; ``python`` runs the Python references
KERNELS_ENV = "OAPP_SUMO_KERNELS"


def _load() -> ModuleType | None:
    if os.environ.get(KERNELS_ENV, "").strip().lower() == "python":
        return None
    try:
        from oapp_sumo.core import _kernels
    except ImportError:
        return None
    return _kernels


#: the compiled module, or None (not built, or ``OAPP_SUMO_KERNELS=python``)
compiled: ModuleType | None = _load()
