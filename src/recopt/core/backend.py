"""Elementary functions that serve floats, numpy arrays and CasADi symbols alike.

The physics modules take ``log``, ``sqrt``, ``exp`` ... from here, never from numpy or
casadi directly, so that each equation of the report is written once and can be
evaluated numerically, vectorised over many cases, or traced symbolically by the
optimizer. CasADi is never imported unless a CasADi object is passed in.

Notes
-----
``log`` and ``sqrt`` of a Python float give a Python float, whose arithmetic costs a
fraction of numpy scalars' (the closed form on floats runs on every optimizer call),
unless the result is zero (or the argument outside their domain): that comes as
``np.float64``, so that dividing by it gives numpy's inf or NaN instead of raising
ZeroDivisionError. A ``np.float64`` gives a ``np.float64``.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["is_symbolic", "log", "log1p", "sqrt", "exp", "sin", "cos", "atan", "fmax", "fmin",
           "where", "all_of"]


#: types that are never CasADi objects (checked first: the closed form runs on floats
#: on every optimizer call)
_NUMERIC = frozenset({float, int, bool, np.float64, np.ndarray})


def is_symbolic(*values) -> bool:
    """True if any of ``values`` is a CasADi SX, MX or DM object."""
    for v in values:
        kind = type(v)
        if kind not in _NUMERIC and kind.__module__.startswith("casadi"):
            return True
    return False


def _casadi():
    import casadi

    return casadi


def log(x):
    """Natural logarithm."""
    kind = type(x)
    if kind is float and x > 0.0 and x != 1.0:
        # a Python float, its logarithm a nonzero number: a Python float (see the module's
        # Notes), from the C library's log, which np.log's scalar loop calls (same bits)
        return math.log(x)
    if (kind is float or kind is np.float64) and x > 0.0:
        return np.float64(math.log(x))  # the same log, without the ufunc's per-call cost
    if kind in _NUMERIC:
        return np.log(x)
    return _casadi().log(x) if is_symbolic(x) else np.log(x)


def log1p(x):
    """ln(1 + x), accurate for small x."""
    if type(x) in _NUMERIC:
        return np.log1p(x)
    return _casadi().log1p(x) if is_symbolic(x) else np.log1p(x)


def sqrt(x):
    """Square root."""
    kind = type(x)
    if kind is float and x > 0.0:
        return math.sqrt(x)  # a Python float, its root a nonzero number (module Notes)
    if kind is float or kind is np.float64:
        # one number: the correctly rounded root (IEEE 754, as np.sqrt), without the
        # ufunc's per-call cost; a negative number or NaN goes to np.sqrt (NaN, no error)
        return np.float64(math.sqrt(x)) if x >= 0.0 else np.sqrt(x)
    if kind in _NUMERIC:
        return np.sqrt(x)
    return _casadi().sqrt(x) if is_symbolic(x) else np.sqrt(x)


def exp(x):
    """Exponential."""
    if type(x) in _NUMERIC:
        return np.exp(x)
    return _casadi().exp(x) if is_symbolic(x) else np.exp(x)


def sin(x):
    """Sine."""
    return _casadi().sin(x) if is_symbolic(x) else np.sin(x)


def cos(x):
    """Cosine."""
    return _casadi().cos(x) if is_symbolic(x) else np.cos(x)


def atan(x):
    """Arc tangent."""
    return _casadi().atan(x) if is_symbolic(x) else np.arctan(x)


def fmax(a, b):
    """Element-wise maximum."""
    return _casadi().fmax(a, b) if is_symbolic(a, b) else np.maximum(a, b)


def fmin(a, b):
    """Element-wise minimum."""
    return _casadi().fmin(a, b) if is_symbolic(a, b) else np.minimum(a, b)


def where(condition, a, b):
    """``a`` where ``condition`` holds, else ``b`` (``if_else`` for CasADi)."""
    if is_symbolic(condition, a, b):
        return _casadi().if_else(condition, a, b)
    return np.where(condition, a, b)


def all_of(*conditions):
    """Element-wise logical and of ``conditions`` (``logic_and`` for CasADi)."""
    out = conditions[0]
    for c in conditions[1:]:
        out = _casadi().logic_and(out, c) if is_symbolic(out, c) else out & c
    return out
