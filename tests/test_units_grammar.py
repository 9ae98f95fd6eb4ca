"""Quantity strings: a bounded grammar read by recopt, pint only looks up unit names."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from helpers import cli, problem_path
from recopt.errors import UnitError
from recopt.units import MAX_QUANTITY_CHARS, parse_quantity, parse_quantity_string

FT = 0.3048  # m, exact by definition (international foot)
LBF = 4.4482216152605  # N, exact by definition (avoirdupois pound x standard gravity)


@pytest.mark.parametrize("text, kind, expected", [
    ("3000 m", "length", 3000 / FT),
    ("3000m", "length", 3000 / FT),
    (".5 km", "length", 500 / FT),
    ("1.2e4 lbf", "force", 1.2e4),
    ("2 tf", "force", 2 * 1000 * 9.80665 / LBF),  # metric tonne-force: 1000 kg x g_0
    ("10 N m / m", "force", 10 / LBF),
    ("35.8 kPa", "pressure", 35800 * FT**2 / LBF),
    ("1 lbf/(ft*ft)", "pressure", 1.0),
    ("1 lbf/ft^2", "pressure", 1.0),
    ("748 psf", "pressure", 748.0),
    ("1 kg/m**3", "density", 1 / 14.593902937206364 * FT**3),  # slug = lbf s^2/ft
    ("9.80665 m/s/s", "acceleration", 9.80665 / FT),
    ("3 ft**2", "area", 3.0),
    ("-20 ft", "length", -20.0),
])
def test_valid_quantities(text, kind, expected):
    assert math.isclose(parse_quantity(text, kind), expected, rel_tol=1e-12)


@pytest.mark.parametrize("text, words", [
    ("10**10**10 ft", "expected a unit name"),
    ("9**9**9 ft", "expected a unit name"),
    ("1 ft**100", "whole number from -4 to 4"),
    ("1 ft**2**2", "expected a unit name"),
    ("1 ((((ft))))", "3 deep"),
    ("1 (ft", "unbalanced"),
    ("1 ft)", "unexpected"),
    ("1 ft/", "incomplete"),
    ("1 *ft", "expected a unit name"),
    (" ", "expected a number"),
    ("", "expected a number"),
    ("(", "expected a number"),
    ("\u00b5", "expected a number"),
    ("3 \U0001d523t", "unknown unit"),
    ("2 t force", "unknown unit 'force'"),
    ("1 ft; import os", "unexpected ';'"),
    ("1 __class__", "unknown unit"),
    ("1" * (MAX_QUANTITY_CHARS + 1) + " ft", f"at most {MAX_QUANTITY_CHARS} characters"),
    ("1e400 ft", "finite"),
    ("1 lbf", "expected a length"),
])
def test_strings_outside_the_grammar_are_unit_errors(text, words):
    with pytest.raises(UnitError) as info:
        parse_quantity(text, "length")
    assert words in str(info.value)


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf, 10**400])
def test_numbers_must_be_finite(value):
    with pytest.raises(UnitError, match="finite"):
        parse_quantity(value, "length")


def test_the_unit_tree():
    assert parse_quantity_string("2 slug/ft**3") == (2.0, ("/", "slug", ("**", "ft", 3)))
    assert parse_quantity_string("5") == (5.0, None)


GRAMMAR_CHARS = st.sampled_from(list("0123456789.eE+-*/^() \t") + ["ft", "lbf", "m", "s",
                                                                   "**", "kPa", "\u00b5"])


@given(st.lists(GRAMMAR_CHARS, max_size=40).map("".join))
def test_any_string_is_a_number_or_a_unit_error(text):
    try:
        value = parse_quantity(text, "length")
    except UnitError:
        return
    assert math.isfinite(value)


@pytest.mark.parametrize("value", ["10**10**10 lbf", "9**9**9 ft"])
def test_the_cli_answers_exponent_towers_at_once(value):
    # the timeout only guards against a hang; the answer needs milliseconds
    r = cli("design", str(problem_path("rpv_class1")), "--set", f"deployment.weight='{value}'")
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.count("\n") == 1 and "[deployment] weight" in r.stderr
