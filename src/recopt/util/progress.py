"""Progress bars on standard error for runs longer than about a second (tqdm, lazily).

A bar is drawn when asked (``enabled=True``) or, by default, when standard error is a
terminal, so piped and captured output stays clean.
"""

from __future__ import annotations

import sys

__all__ = ["progress", "steps", "wanted"]


def wanted(enabled) -> bool:
    """Whether a bar is drawn: ``enabled``, or for None whether stderr is a terminal."""
    return sys.stderr.isatty() if enabled is None else bool(enabled)


def progress(iterable, total=None, desc="", unit="it", enabled=None):
    """``iterable``, wrapped in a tqdm bar on stderr when ``enabled`` (None: stderr a TTY)."""
    if not wanted(enabled):
        return iterable
    from tqdm import tqdm

    return tqdm(iterable, total=total, desc=desc, unit=unit, file=sys.stderr, leave=False,
                dynamic_ncols=True)


class _Silent:
    """The interface of a tqdm bar that draws nothing."""

    def update(self, n=1):
        pass

    def set_description_str(self, text):
        pass

    def close(self):
        pass


def steps(total, desc="", enabled=None):
    """A bar of ``total`` named steps (``.set_description_str``, ``.update()``, ``.close()``)
    on stderr when ``enabled`` (None: stderr a TTY); else one that draws nothing."""
    if not wanted(enabled):
        return _Silent()
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="step", file=sys.stderr, leave=False,
                dynamic_ncols=True)
