"""The one number formatter of the diffed tables, against hand-written expected strings."""

from __future__ import annotations

import math

import pytest

from acrobotctl.report.formatting import format_complex, format_float, format_value


@pytest.mark.parametrize(
    "value, expected",
    [
        (0.0, "0"),
        (-0.0, "0"),  # -0 printed as 0
        (-1e-13, "0"),  # below the default zero floor (1e-12): round-off noise
        (2.0, "2"),  # integers without trailing zeros
        (-22.4, "-22.4"),
        (1 / 3, "0.333333"),  # 6 significant digits
        (2 / 3, "0.666667"),  # rounded, not truncated
        (-0.952380952380952, "-0.952381"),
        (150.0625, "150.0625"),  # exact (the listings' K1): every digit of its short form
        (0.9921875, "0.9921875"),  # 1 - 1/128, exact
        (0.75, "0.75"),  # a parameter as given
        (150.06250000090327, "150.062"),  # a computed tie with noise above it ...
        (150.06249999569198, "150.062"),  # ... or below it prints the same, 6 digits
        (150.0626 + 1e-11, "150.063"),  # a computed value: a difference in the 7th digit still rounds up
        (123456.7, "123456.7"),  # short form of 7 digits
        (123456.7 + 1e-9, "123457"),  # the same, computed: 6 digits
        (1234567.0, "1234567"),
        (1234567.0 + 1e-7, "1.23457e+06"),  # exponent style: explicit sign, two digits
        (12345678901.0, "1.23457e+10"),  # 11 digits: more than the 10 printed in full
        (0.0001, "0.0001"),
        (0.00001234567, "1.234567e-05"),  # short form: all 7 digits
        (1 / 81000, "1.23457e-05"),
        (-6.19457e-20, "0"),
        (math.nan, "nan"),
        (math.inf, "inf"),
        (-math.inf, "-inf"),
        (None, "nan"),  # JSON null is how artifacts store NaN/inf
    ],
)
def test_format_float(value, expected):
    assert format_float(value) == expected


def test_zero_floor_and_digits_are_options():
    assert format_float(1e-10, zero_floor=0.0) == "1e-10"
    assert format_float(1e-10, zero_floor=1e-9) == "0"
    assert format_float(math.pi, sig=3) == "3.14"
    assert format_float(-1e-300, zero_floor=0.0) == "-1e-300"


def test_a_value_rounding_to_minus_zero_prints_zero():
    # With no floor, -4e-320 (subnormal) still formats as a nonzero number; only true zeros become "0".
    assert format_float(-0.0, zero_floor=0.0) == "0"


def test_complex_and_structured_values():
    assert format_complex(-3.5, 0.0) == "-3.5"
    assert format_complex(-1.0, 2.0) == "-1+2j"
    assert format_complex(-1.0, -2.0) == "-1-2j"
    assert format_complex(1.0, 1e-15) == "1"  # noise in the imaginary part
    assert format_value({"re": 0.5, "im": -0.25}) == "0.5-0.25j"
    assert format_value([[1.0, -0.0], [1 / 3, 2]]) == "[[1, 0], [0.333333, 2]]"
    assert format_value({"a": 1.5, "b": "x"}) == "a: 1.5; b: x"
    assert format_value(True) == "true" and format_value(False) == "false"
    assert format_value(7) == "7"
    assert format_value("θ2 = ±π") == "θ2 = ±π"
