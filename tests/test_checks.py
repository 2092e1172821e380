"""oapp_sumo.core.checks: each validator accepts what it should and names what it refuses."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from oapp_sumo.core import checks

NOT_NUMBERS = [True, np.bool_(False), "1.0", None, 1j, [1.0]]


@pytest.mark.parametrize("value", [0, -3, 2.5, np.float32(1.5), np.int64(-7)])
def test_finite_accepts_and_returns_a_float(value) -> None:
    out = checks.finite("p.x", value)
    assert type(out) is float and out == float(value)


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf, 10**400])
def test_finite_refuses_non_finite(value) -> None:
    with pytest.raises(ValueError, match=r"^p\.x must be finite, got "):
        checks.finite("p.x", value)


@pytest.mark.parametrize("check", [checks.finite, checks.positive, checks.nonnegative])
@pytest.mark.parametrize("value", NOT_NUMBERS)
def test_non_numbers_are_refused(check, value) -> None:
    with pytest.raises(checks.NotANumberError, match=r"^p\.x must be a real number, got "):
        check("p.x", value)
    with pytest.raises(TypeError):  # also a TypeError
        check("p.x", value)


def test_in_range_refuses_non_numbers() -> None:
    for value in NOT_NUMBERS:
        with pytest.raises(ValueError, match="real number"):
            checks.in_range("p.x", value, 0, 1)


def test_positive() -> None:
    assert checks.positive("p.x", 1e-300) == 1e-300
    for value in (0, -1, -0.0, math.nan, math.inf):
        with pytest.raises(ValueError, match=r"^p\.x must be finite and > 0, got "):
            checks.positive("p.x", value)
    with pytest.raises(ValueError, match=r"BicycleParams\.mass_kg must be finite and > 0, got -1$"):
        checks.positive("BicycleParams.mass_kg", -1)


def test_positive_allow_inf() -> None:
    assert checks.positive("r", math.inf, allow_inf=True) == math.inf
    for value in (0.0, -math.inf, math.nan):
        with pytest.raises(ValueError, match=r"^r must be > 0, got "):
            checks.positive("r", value, allow_inf=True)


def test_nonnegative() -> None:
    assert checks.nonnegative("p.x", 0) == 0.0
    assert checks.nonnegative("p.x", 2) == 2.0
    for value in (-1e-12, math.nan, math.inf):
        with pytest.raises(ValueError, match=r"^p\.x must be finite and >= 0, got "):
            checks.nonnegative("p.x", value)


def test_in_range() -> None:
    assert checks.in_range("f", 360, 0, 360, lo_open=True) == 360.0
    assert checks.in_range("f", 0, 0, 1, hi_open=True) == 0.0
    cases = [
        (0, {"lo_open": True}, r"\(0, 360\]"),
        (360.5, {"lo_open": True}, r"\(0, 360\]"),
        (1, {"hi_open": True}, r"\[0, 360\)"),
        (-1, {}, r"\[0, 360\]"),
        (math.nan, {}, r"\[0, 360\]"),
    ]
    for value, kw, interval in cases:
        hi = 1 if kw.get("hi_open") else 360
        interval = interval.replace("360", str(hi))
        with pytest.raises(ValueError, match=rf"^f must be in {interval}, got "):
            checks.in_range("f", value, 0, hi, **kw)


def test_arrays() -> None:
    out = checks.finite("a", [1, 2.5], array=True)
    assert isinstance(out, np.ndarray) and out.dtype == float
    np.testing.assert_array_equal(out, [1.0, 2.5])
    assert type(checks.finite("a", 3, array=True)) is float
    np.testing.assert_array_equal(checks.nonnegative("a", np.zeros((2, 2)), array=True), 0.0)
    with pytest.raises(ValueError, match=r"^a must be finite, got "):
        checks.finite("a", [1.0, math.nan], array=True)
    with pytest.raises(ValueError, match=r"^a must be finite and >= 0, got "):
        checks.nonnegative("a", np.array([0.0, -1.0]), array=True)
    with pytest.raises(ValueError, match=r"^a must be finite and > 0, got "):
        checks.positive("a", [1.0, 0.0], array=True)
    with pytest.raises(ValueError, match=r"^a must be in \[0, 1\], got "):
        checks.in_range("a", [0.5, 2.0], 0, 1, array=True)
    for value in ([True, False], np.array(["1"]), "1", [None], [1j]):
        with pytest.raises(checks.NotANumberError, match=r"^a must be (a )?real numbers?, got "):
            checks.finite("a", value, array=True)


def test_check_fields() -> None:
    @dataclass
    class Owner:
        a: float = 1.0
        b: float = 0.5

    checks.check_fields(Owner(), checks.positive, ("a", "b"))
    checks.check_fields(Owner(), checks.in_range, ("b",), lo=0, hi=1)
    with pytest.raises(ValueError, match=r"^Owner\.b must be finite and > 0, got -2$"):
        checks.check_fields(Owner(b=-2), checks.positive, ("a", "b"))
    with pytest.raises(ValueError, match=r"^Owner\.a must be in \[0, 1\], got 1\.5$"):
        checks.check_fields(Owner(a=1.5), checks.in_range, ("a", "b"), lo=0, hi=1)


@pytest.mark.parametrize("check", [checks.finite, checks.positive, checks.nonnegative])
def test_check_fields_lets_through_exactly_the_floats_the_validator_takes(check) -> None:
    """check_fields skips the validator's call for floats that pass: the same floats pass and
    the same ones are refused, with the validator's message."""

    @dataclass
    class Owner:
        a: float

    floats = [math.nan, math.inf, -math.inf, 0.0, -0.0, 5e-324, -5e-324, 1.0, -1.0, 1e308]
    for value in floats:
        try:
            check("Owner.a", value)
        except ValueError as e:
            with pytest.raises(ValueError) as got:
                checks.check_fields(Owner(value), check, ("a",))
            assert str(got.value) == str(e)
        else:
            checks.check_fields(Owner(value), check, ("a",))
    with pytest.raises(ValueError, match=r"^Owner\.a must be > 0, got 0\.0$"):
        checks.check_fields(Owner(0.0), checks.positive, ("a",), allow_inf=True)
    checks.check_fields(Owner(math.inf), checks.positive, ("a",), allow_inf=True)
