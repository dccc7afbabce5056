"""Units: parsing, canonical formatting, and exact round-trips."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from dexspec.schema.units import (
    format_angle,
    format_angle_exact,
    format_frequency,
    parse_angle,
    parse_duration,
    parse_frequency,
)


@pytest.mark.parametrize(
    ("text", "radians"),
    [
        ("180deg", math.pi),
        ("-45deg", -math.pi / 4),
        ("3.14159rad", 3.14159),
        (0.5, 0.5),
        ("0.5", 0.5),
        ("90 DEG", math.pi / 2),
        ("1e-3rad", 1e-3),
        (".5deg", math.radians(0.5)),
        (2, 2.0),
    ],
)
def test_parse_angle(text, radians) -> None:
    assert parse_angle(text) == pytest.approx(radians, rel=1e-15, abs=1e-15)


@pytest.mark.parametrize(
    ("parse", "text", "value"),
    [
        (parse_duration, "4s", 4.0),
        (parse_duration, "250ms", 0.25),
        (parse_duration, "2min", 120.0),
        (parse_frequency, "10Hz", 10.0),
        (parse_frequency, "1kHz", 1000.0),
        (parse_frequency, 40, 40.0),
    ],
)
def test_parse_duration_and_frequency(parse, text, value) -> None:
    assert parse(text) == pytest.approx(value)


@pytest.mark.parametrize(
    ("value", "fragment"),
    [
        ("180dg", "unknown unit 'dg'"),
        ("deg", "expected an angle"),
        (True, "got a boolean"),
        (float("nan"), "finite"),
        ([1, 2], "expected an angle"),
        ("1.2.3deg", "expected an angle"),
    ],
)
def test_bad_angles_say_what_was_expected(value, fragment) -> None:
    with pytest.raises(ValueError, match=fragment) as info:
        parse_angle(value)
    assert "180deg" in str(info.value) or "boolean" in fragment or "finite" in fragment


@given(st.floats(min_value=-100.0, max_value=100.0, allow_nan=False))
def test_exact_angle_format_round_trips(radians) -> None:
    assert parse_angle(format_angle_exact(radians)) == radians


@given(st.integers(min_value=-720, max_value=720))
def test_whole_degrees_are_written_in_degrees(degrees) -> None:
    assert format_angle_exact(math.radians(degrees)) == f"{degrees}deg"


@given(st.floats(min_value=0.001, max_value=1e5, allow_nan=False))
def test_frequency_round_trips(hertz) -> None:
    assert parse_frequency(format_frequency(hertz)) == hertz


def test_readable_angle_format() -> None:
    assert format_angle(math.pi) == "180deg"
    assert parse_angle(format_angle(0.3490658503988659)) == pytest.approx(math.radians(20))
