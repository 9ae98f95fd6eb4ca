"""recopt's own errors: every one a :class:`RecoptError`, a ``ValueError``.

The library raises these for input it cannot use, naming the parameter (a problem-file
key such as ``[deployment] weight``, a function argument, a command-line option), the
value and what is allowed. The command line turns one into a single line on stderr and
exit code :attr:`RecoptError.exit_code`; any other exception reaching the command line
is a bug in recopt, reported as an "internal error" (exit 3).

Hierarchy::

    ValueError
     └── RecoptError          bad input (exit 2)
          ├── ProblemError    a problem-file key, option or argument: key, value, allowed
          ├── UnitError       a quantity that cannot be read or has the wrong dimensions
          └── SolverError     a numerical method that cannot finish on this input (exit 1)
"""

from __future__ import annotations

from recopt.util.finite import is_whole
from recopt.util.labels import VALUE_MAX_CHARS, shorten

__all__ = ["RecoptError", "ProblemError", "check_count", "UnitError", "SolverError", "quote",
           "EXIT_BAD_INPUT", "EXIT_INTERNAL"]

EXIT_BAD_INPUT = 2  #: exit code of bad input
EXIT_INTERNAL = 3  #: exit code of an internal error (a bug in recopt)


class RecoptError(ValueError):
    """Input recopt cannot use; the message says what is wrong and what is allowed.

    Catch this to handle every error recopt raises on purpose. ``exit_code`` is the
    command line's exit code for it.
    """

    exit_code = EXIT_BAD_INPUT


class ProblemError(RecoptError):
    """Bad input in a problem: names the key, the value and what is allowed.

    Parameters
    ----------
    key : str
        The parameter: a problem-file key (``"[deployment] weight"``), a command-line
        option (``"--stages"``) or a function argument.
    value : object
        The value given; quoted (shortened to :data:`~recopt.util.labels.VALUE_MAX_CHARS`
        characters) in the message.
    allowed : str
        What is allowed instead.
    source : str, optional
        The file the value came from.
    """

    def __init__(self, key: str, value, allowed: str, source: str | None = None):
        self.key, self.value, self.allowed, self.source = key, value, allowed, source
        where = f"{shorten(source)}: " if source else ""
        super().__init__(f"{where}{key} = {quote(value)}: {allowed}")


def check_count(key: str, value, low: int, high: int | None = None, note: str = "") -> None:
    """ProblemError naming ``key`` unless ``value`` is a whole number (:func:`is_whole`)
    from ``low`` to ``high`` (no upper bound when None); ``note`` follows the lower bound's
    sentence (what ``low`` means)."""
    if not is_whole(value) or value < low:
        raise ProblemError(key, value, f"a whole number >= {low}{note}")
    if high is not None and value > high:
        raise ProblemError(key, value, f"a whole number from {low} to {high:,}")


def quote(value) -> str:
    """``repr(value)`` for a message, on one line.

    At most :data:`~recopt.util.labels.VALUE_MAX_CHARS` characters.
    """
    try:
        text = repr(value)
    except (ValueError, RecursionError):  # an integer past Python's digit limit, deep nesting
        text = f"<a {type(value).__name__} too long to show>"
    return shorten(text, VALUE_MAX_CHARS)


class UnitError(RecoptError):
    """A quantity that cannot be read, or has the wrong dimensions (the caller names the key)."""


class SolverError(RecoptError):
    """A numerical method (an integrator, an iteration) that cannot finish on this input.

    Not bad input in itself, but no answer either: the command line exits 1 with the
    message, which says what failed and where.
    """

    exit_code = 1
