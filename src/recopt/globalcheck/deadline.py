"""The wall-time limit of a DP call: one deadline shared by nested calls.

:func:`bounded` runs a call under the deadline of its ``time_limit``; the loops of the DP
call :func:`check_time`, which raises :class:`TimeUp` once it has passed.
"""

from __future__ import annotations

import contextvars
import math
import time

__all__ = ["DEFAULT_TIME_LIMIT"]
#: default wall-time limit of one dp_optimum or dp_max_deployment_q call [s]: the loops
#: over stages, parachute assignments and trial q_0 stop there (the result says so)
DEFAULT_TIME_LIMIT = 30.0
#: the deadline (time.perf_counter) of the innermost DP call running: nested calls (the
#: cutter time's, the envelope's trials) keep the earliest
_DEADLINE = contextvars.ContextVar("recopt_dp_deadline", default=math.inf)


class TimeUp(Exception):
    """The DP call's time limit has passed."""


def check_time():
    if time.perf_counter() > _DEADLINE.get():
        raise TimeUp


def bounded(call, time_limit, stopped):
    """``call()`` with the deadline of ``time_limit`` [s]; ``stopped(text)`` when it passes."""
    if not (isinstance(time_limit, (int, float)) and time_limit > 0):
        raise ValueError(f"time_limit = {time_limit!r}: seconds > 0")
    token = _DEADLINE.set(min(_DEADLINE.get(), time.perf_counter() + time_limit))
    try:
        return call()
    except TimeUp:
        return stopped(f"stopped at its time limit of {time_limit:g} s (time_limit)")
    finally:
        _DEADLINE.reset(token)
