"""Units at the boundary: one pint registry, the report's units, SI output.

The physics works in the report's units (lbf, ft, s, psf, ft^2, slug/ft^3). Problem
files may give a quantity as a bare number in those units or as a string with units
("35.8 kPa", "3000 m"); :func:`parse_quantity` converts once, when the file is read.
Quantity strings follow a small grammar (:data:`QUANTITY_GRAMMAR`) read here, token by
token, within fixed bounds; pint is only asked to look up single unit names, so no string
can make reading hang.
pint is imported on first use, so ``recopt --help`` does not pay for it.
"""

from __future__ import annotations

import math
import re
from functools import lru_cache
from typing import NamedTuple

from recopt.errors import ProblemError, UnitError

__all__ = ["REPORT_UNITS", "SI_UNITS", "registry", "parse_quantity", "parse_quantity_string",
           "to_si", "convert", "label", "UnitError", "QUANTITY_GRAMMAR", "MAX_QUANTITY_CHARS",
           "MAX_UNIT_EXPONENT", "MAX_UNIT_DEPTH", "MAGNITUDE_RANGE", "Quantity", "Message", "text",
           "UNIT_SYSTEMS", "check_system"]

#: kind of quantity -> the report's unit (pint spelling) and the label printed
REPORT_UNITS = {
    "pressure": ("psf", "psf"),
    "force": ("lbf", "lbf"),
    "length": ("ft", "ft"),
    "area": ("ft**2", "ft^2"),
    "density": ("slug/ft**3", "slug/ft^3"),
    "time": ("s", "s"),
    "acceleration": ("ft/s**2", "ft/s^2"),
    "velocity": ("ft/s", "ft/s"),
    "stiffness": ("lbf/ft", "lbf/ft"),
    "angle": ("degree", "deg"),
    "dimensionless": ("", "-"),
}

#: kind of quantity -> SI unit (pint spelling) and the label printed
SI_UNITS = {
    "pressure": ("Pa", "Pa"),
    "force": ("N", "N"),
    "length": ("m", "m"),
    "area": ("m**2", "m^2"),
    "density": ("kg/m**3", "kg/m^3"),
    "time": ("s", "s"),
    "acceleration": ("m/s**2", "m/s^2"),
    "velocity": ("m/s", "m/s"),
    "stiffness": ("N/m", "N/m"),
    "angle": ("degree", "deg"),
    "dimensionless": ("", "-"),
}

# exact factors from the report's unit to SI, so output conversion needs no pint
_LBF = 4.4482216152605
_FT = 0.3048
_TO_SI = {
    "pressure": _LBF / _FT**2,
    "force": _LBF,
    "length": _FT,
    "area": _FT**2,
    "density": 14.593902937206364 / _FT**3,
    "time": 1.0,
    "acceleration": _FT,
    "velocity": _FT,
    "stiffness": _LBF / _FT,
    "angle": 1.0,
    "dimensionless": 1.0,
}


@lru_cache(maxsize=1)
def registry():
    """The package's pint UnitRegistry, with ``psf`` (lbf/ft^2) defined."""
    import pint

    ureg = pint.UnitRegistry()
    ureg.define("psf = pound_force / foot ** 2")
    return ureg


#: longest quantity string read [characters]
MAX_QUANTITY_CHARS = 100
#: largest power of a unit (``ft**3``, ``s**-2``) in a quantity string
MAX_UNIT_EXPONENT = 4
#: deepest nesting of parentheses in a unit expression
MAX_UNIT_DEPTH = 3
#: the magnitudes a positive dimensional input may have, in the report's units (lbf, ft,
#: s, psf, slug/ft^3): products and quotients of a few of them stay within the range of a
#: float, so no computation overflows to a math error or underflows to a division by
#: zero; other quantities (altitudes, the payload's drag area) keep only the upper bound,
#: as a tiny one is handled as the zero it rounds to
MAGNITUDE_RANGE = (1e-100, 1e100)

QUANTITY_GRAMMAR = (
    "a number, then units: e.g. '35.8 kPa', '3000 m', '1.2e4 lbf', '0.0023 slug/ft**3' "
    f"(unit names joined by *, / or spaces, powers ** or ^ up to {MAX_UNIT_EXPONENT}, "
    f"parentheses {MAX_UNIT_DEPTH} deep, at most {MAX_QUANTITY_CHARS} characters)"
)

_TOKENS = re.compile(r"""
    (?P<space>\s+)
  | (?P<power>\*\*|\^)
  | (?P<op>[*/])
  | (?P<open>\()
  | (?P<close>\))
  | (?P<int>[+-]?\d+(?![\d.eE]))
  | (?P<name>[^\W\d]\w*)
""", re.VERBOSE)
_NUMBER = re.compile(r"\s*([+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)")


def parse_quantity(value, kind: str) -> float:
    """Return ``value`` in the report's unit of ``kind``.

    A bare number is taken to be in the report's unit already; a string is read by
    :func:`parse_quantity_string` and converted. Raises :class:`UnitError` for a value that
    is not finite, a string outside the grammar or with the wrong dimensions.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise UnitError(f"expected a number or a string with units ({QUANTITY_GRAMMAR})")
    if isinstance(value, str):
        try:
            number, unit = parse_quantity_string(value)
        except UnitError as exc:
            raise UnitError(f"cannot read it as a quantity: {exc}") from None
        value = number * _factor(unit, kind)
    try:
        value = float(value)
    except OverflowError:
        raise UnitError("a number too large for a double (finite numbers only)") from None
    if not math.isfinite(value):
        raise UnitError("must be a finite number")
    return value


def parse_quantity_string(text: str):
    """Split a quantity string into its number and its checked unit expression.

    Returns ``(number, unit)``: the number as a float and the unit expression as a tree of
    tuples: a unit name, ``("*", a, b)``, ``("/", a, b)`` or ``("**", a, n)``; ``None`` for
    no units. Nothing is evaluated here, so any string returns at once; :class:`UnitError`
    says what the grammar allows (:data:`QUANTITY_GRAMMAR`).
    """
    if len(text) > MAX_QUANTITY_CHARS:
        raise UnitError(f"a quantity string is at most {MAX_QUANTITY_CHARS} characters")
    match = _NUMBER.match(text)
    if not match:
        raise UnitError(f"expected {QUANTITY_GRAMMAR}")
    number = float(match.group(1))
    tokens, pos, rest = [], 0, text[match.end():]
    while pos < len(rest):
        tok = _TOKENS.match(rest, pos)
        if not tok:
            raise UnitError(f"unexpected {rest[pos]!r} in the units; expected {QUANTITY_GRAMMAR}")
        pos = tok.end()
        if tok.lastgroup != "space":
            tokens.append((tok.lastgroup, tok.group()))
    if not tokens:
        return number, None
    unit, end = _product(tokens, 0, 0)
    if end != len(tokens):
        raise UnitError(f"unexpected {tokens[end][1]!r} in the units; expected {QUANTITY_GRAMMAR}")
    return number, unit


def _product(tokens, pos, depth):
    """Unit names and powers joined by *, / or spaces, left to right."""
    unit, pos = _power(tokens, pos, depth)
    while pos < len(tokens) and tokens[pos][0] != "close":
        op = "*"
        if tokens[pos][0] == "op":
            op, pos = tokens[pos][1], pos + 1
        right, pos = _power(tokens, pos, depth)
        unit = (op, unit, right)
    return unit, pos


def _power(tokens, pos, depth):
    """A unit name or parenthesized product, with an optional power."""
    if pos >= len(tokens):
        raise UnitError(f"an incomplete unit expression; expected {QUANTITY_GRAMMAR}")
    kind, text = tokens[pos]
    if kind == "name":
        base, pos = text, pos + 1
    elif kind == "open":
        if depth >= MAX_UNIT_DEPTH:
            raise UnitError(f"parentheses at most {MAX_UNIT_DEPTH} deep in a unit")
        base, pos = _product(tokens, pos + 1, depth + 1)
        if pos >= len(tokens) or tokens[pos][0] != "close":
            raise UnitError(f"unbalanced parentheses; expected {QUANTITY_GRAMMAR}")
        pos += 1
    else:
        raise UnitError(f"expected a unit name at {text!r}; expected {QUANTITY_GRAMMAR}")
    if pos < len(tokens) and tokens[pos][0] == "power":
        exponent = tokens[pos + 1] if pos + 1 < len(tokens) else ("", "")
        if exponent[0] != "int" or abs(int(exponent[1])) > MAX_UNIT_EXPONENT:
            raise UnitError(f"a power of a unit is a whole number from -{MAX_UNIT_EXPONENT} "
                            f"to {MAX_UNIT_EXPONENT}, e.g. ft**2")
        base, pos = ("**", base, int(exponent[1])), pos + 2
    return base, pos


def _evaluate(unit):
    """The pint unit of a checked unit tree (each name looked up alone)."""
    import pint

    ureg = registry()
    if unit is None:
        return ureg.Unit("")
    if isinstance(unit, str):
        try:
            return ureg.Unit(unit)
        except (pint.errors.PintError, ValueError, AttributeError, TypeError, SyntaxError,
                AssertionError, KeyError):
            raise UnitError(f"unknown unit {unit!r}") from None
    op, left, right = unit
    if op == "**":
        return _evaluate(left) ** right
    return _evaluate(left) * _evaluate(right) if op == "*" else _evaluate(left) / _evaluate(right)


@lru_cache(maxsize=None)
def _report_tree(kind: str):
    """The unit tree of the report's unit of ``kind`` (None for a dimensionless kind)."""
    target = REPORT_UNITS[kind][0]
    return parse_quantity_string(f"1 {target}")[1] if target else None


def _factor(unit, kind: str) -> float:
    """The factor from the unit tree ``unit`` to the report's unit of ``kind``."""
    if unit == _report_tree(kind):
        return 1.0  # the report's own unit, written out ("10 psf"): pint is not needed
    ureg = registry()
    target = REPORT_UNITS[kind][0]
    quantity = ureg.Quantity(1.0, _evaluate(unit))
    wanted = ureg.Quantity(1.0, target) if target else ureg.Quantity(1.0)
    if quantity.dimensionality != wanted.dimensionality:
        article = "an" if kind[0] in "aeiou" else "a"
        raise UnitError(f"has dimensions {quantity.dimensionality}, expected {article} {kind} "
                        f"such as {REPORT_UNITS[kind][1]}")
    return float(quantity.to(target).magnitude) if target else float(quantity.magnitude)


#: the unit systems of every output: the report's (lbf, ft, s, psf ...) and SI
UNIT_SYSTEMS = ("report", "si")


def check_system(system, key: str = "units") -> str:
    """``system`` if it is one of :data:`UNIT_SYSTEMS`, else ProblemError naming ``key``:
    any other name would label numbers of the report's units with it."""
    if system not in UNIT_SYSTEMS:
        raise ProblemError(key, system, "'report' or 'si'")
    return system


def to_si(value, kind: str):
    """Convert a value (float or array) from the report's unit of ``kind`` to SI."""
    return value * _TO_SI[kind]


def convert(value, kind: str, system: str = "report"):
    """``value`` (report units) in ``system``: unchanged for 'report', :func:`to_si` for 'si'.

    None stays None; floats come back as floats, arrays as arrays.
    """
    if value is None:
        return None
    if system == "si":
        out = to_si(value, kind)
        return float(out) if isinstance(value, (int, float)) else out
    return float(value) if isinstance(value, (int, float)) else value


def label(kind: str, system: str = "report") -> str:
    """Printed unit label of ``kind`` in ``system`` ('report' or 'si')."""
    return (SI_UNITS if system == "si" else REPORT_UNITS)[kind][1]


class Quantity(NamedTuple):
    """A number of a unit kind inside a :class:`Message`, kept in the report's unit."""

    value: float
    kind: str


def with_unit(number: str, kind: str, system: str = "report") -> str:
    """A formatted number and the unit label of ``kind`` ("16800 lbf"; a dimensionless
    number bare)."""
    unit = label(kind, system)
    return number if unit == "-" else f"{number} {unit}"


class _Shown:
    """A Quantity bound to a unit system, for ``str.format``.

    The format spec is the number's (``{q0:.2f}`` -> "384.98 psf"); a trailing ``~``
    leaves the unit off (``{lo:.8g~}`` -> "374.46975") and ``{lo:unit}`` is the unit
    alone, for intervals that name it once.
    """

    def __init__(self, quantity, system):
        self.quantity, self.system = quantity, system

    def __format__(self, spec):
        if spec == "unit":
            return label(self.quantity.kind, self.system)
        bare = spec.endswith("~")
        spec = spec.rstrip("~") or ".6g"
        number = format(convert(float(self.quantity.value), self.quantity.kind, self.system),
                        spec)
        return number if bare else with_unit(number, self.quantity.kind, self.system)


class Message(str):
    """A sentence with quantities in it, printable in either unit system.

    ``Message("q0 backed off to {q0:.2f}", q0=Quantity(384.98, "pressure"))`` is the
    string "q0 backed off to 384.98 psf" (report units, so it can stand wherever a str
    did), and ``.render("si")`` gives "q0 backed off to 18432.87 Pa". Fields that are not
    a :class:`Quantity` (counts, names, ratios) are formatted as they are.
    """

    def __new__(cls, template: str, **fields):
        obj = super().__new__(cls, _render(template, fields, "report"))
        obj.template, obj.fields = template, fields
        return obj

    def __reduce__(self):
        return _message, (self.template, self.fields)

    def render(self, system: str = "report") -> str:
        """The sentence in ``system`` ('report' or 'si')."""
        return _render(self.template, self.fields, system)

    @classmethod
    def join(cls, separator: str, parts) -> "Message":
        """``separator.join(parts)`` that keeps each part's quantities renderable."""
        parts = list(parts)
        template = separator.replace("{", "{{").replace("}", "}}").join(
            f"{{p{i}}}" for i in range(len(parts)))
        return cls(template, **{f"p{i}": part for i, part in enumerate(parts)})


def _message(template, fields):
    return Message(template, **fields)


def _render(template, fields, system):
    return template.format(**{k: _Shown(v, system) if isinstance(v, Quantity)
                              else text(v, system) if isinstance(v, Message) else v
                              for k, v in fields.items()})


def text(message, system: str = "report") -> str:
    """``message`` in ``system``: a :class:`Message` rendered, any other str as it is."""
    if isinstance(message, Message):
        # a Message is its report-unit rendering already
        return str.__str__(message) if system == "report" else message.render(system)
    return str(message)
