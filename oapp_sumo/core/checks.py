"""Validators of numbers: one per kind of value, shared by every parameter set and function.

Each validator takes the name to report (``"BicycleParams.mass_kg"``, ``"dt_s"``) and the
value, and returns the value as a ``float``. With ``array=True`` it also takes array-likes of
numbers and returns them as a float ``np.ndarray`` (a scalar still gives a ``float``); every
element must pass. Booleans, strings and other non-numbers are refused.

A refused value raises :class:`ValueError` whose message names the parameter, what is
allowed and the value, e.g. ``BicycleParams.mass_kg must be finite and > 0, got -1``. A
value that is not a number at all raises :class:`NotANumberError`, a ``ValueError`` that is
also a ``TypeError``.

:func:`check_fields` applies one validator to several fields of a dataclass (in
``__post_init__``), naming each field ``Owner.field``.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Iterable

import numpy as np

__all__ = [
    "NotANumberError",
    "check_fields",
    "finite",
    "in_range",
    "nonnegative",
    "positive",
    "shaped_like",
]


class NotANumberError(ValueError, TypeError):
    """A value that should be a real number (or an array of them) is something else."""


def _number(name: str, value: object, array: bool) -> float | np.ndarray:
    """``value`` as a float (scalar) or a float array (``array=True``); NaN and inf kept."""
    if type(value) is float:  # the common cases, without the ABC check below
        return value
    if array and type(value) is np.ndarray and value.dtype.kind in "iuf":
        return value.astype(float, copy=False)  # as the array branch below returns it
    if isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_):
        try:
            return float(value)
        except OverflowError:
            return math.inf if value > 0 else -math.inf
    if array and not isinstance(value, str | bytes):
        arr = np.asarray(value)
        if arr.dtype.kind in "iuf":
            return arr.astype(float, copy=False)  # a float64 array is returned as it is
        raise NotANumberError(f"{name} must be real numbers, got {value!r}")
    raise NotANumberError(f"{name} must be a real number, got {value!r}")


def _ok(v: float | np.ndarray, lo: float, hi: float, lo_open: bool, hi_open: bool) -> bool:
    """All of ``v`` within the bounds (NaN never is; ±inf only at a closed infinite bound)."""
    if not isinstance(v, float) and lo == -math.inf and hi == math.inf and lo_open and hi_open:
        return bool(np.isfinite(v).all())  # finite(): one pass over the array
    above = v > lo if lo_open else v >= lo
    below = v < hi if hi_open else v <= hi
    if isinstance(v, float):
        return above and below
    return bool(np.all(above & below))


def finite(name: str, value: object, *, array: bool = False) -> float | np.ndarray:
    """``value`` if it is a finite real number (every element, with ``array=True``)."""
    v = _number(name, value, array)
    if not _ok(v, -math.inf, math.inf, True, True):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


def positive(
    name: str, value: object, *, array: bool = False, allow_inf: bool = False
) -> float | np.ndarray:
    """``value`` if it is finite and > 0 (``allow_inf``: +inf is also accepted)."""
    v = _number(name, value, array)
    if not _ok(v, 0.0, math.inf, True, not allow_inf):
        raise ValueError(f"{name} must be {'' if allow_inf else 'finite and '}> 0, got {value!r}")
    return v


def nonnegative(name: str, value: object, *, array: bool = False) -> float | np.ndarray:
    """``value`` if it is finite and >= 0."""
    v = _number(name, value, array)
    if not _ok(v, 0.0, math.inf, False, True):
        raise ValueError(f"{name} must be finite and >= 0, got {value!r}")
    return v


def in_range(
    name: str,
    value: object,
    lo: float,
    hi: float,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
    array: bool = False,
) -> float | np.ndarray:
    """``value`` if it lies between ``lo`` and ``hi`` (closed unless ``*_open``)."""
    v = _number(name, value, array)
    if not _ok(v, lo, hi, lo_open, hi_open):
        interval = f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"
        raise ValueError(f"{name} must be in {interval}, got {value!r}")
    return v


#: what a float that passes the validator without options satisfies (the same answer as the
#: validator: NaN fails every comparison; a float is never a bool)
_FLOAT_PASSES: dict[Callable[..., object], Callable[[float], bool]] = {
    finite: math.isfinite,
    positive: lambda v: 0.0 < v < math.inf,
    nonnegative: lambda v: 0.0 <= v < math.inf,
}


def check_fields(
    obj: object, check: Callable[..., object], names: Iterable[str], **options: object
) -> None:
    """Apply ``check`` (one of the validators above) to the fields ``names`` of ``obj``.

    Each field is reported as ``TypeName.field``; ``options`` go to ``check``
    (e.g. ``lo=0, hi=1`` for :func:`in_range`). A float that passes is let through without
    the call (dataclasses of floats are built every step; the name is only needed to refuse).
    """
    passes = None if options else _FLOAT_PASSES.get(check)
    owner = type(obj).__name__
    for name in names:
        value = getattr(obj, name)
        if passes is not None and type(value) is float and passes(value):
            continue
        check(f"{owner}.{name}", value, **options)


def shaped_like(arrays: tuple[np.ndarray, ...], inputs: tuple) -> tuple:
    """Results ``arrays`` as their inputs ask: floats (``item()``) for all-scalar inputs, else
    arrays of the inputs' broadcast shape (a fresh result of that shape as it is)."""
    first = inputs[0] if inputs else None
    if (
        type(first) is np.ndarray
        and first.ndim
        and all(type(x) is np.ndarray and x.shape == first.shape for x in inputs)
    ):  # the common case: arrays of one shape (the broadcast below gives that shape)
        shape = first.shape
    else:
        shapes = [np.shape(x) for x in inputs]
        if not any(shapes):
            return tuple(a.item() for a in arrays)
        shape = np.broadcast_shapes(*shapes)
    return tuple(a if a.shape == shape else np.broadcast_to(a, shape).copy() for a in arrays)
