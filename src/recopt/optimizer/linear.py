"""Which problems the compiled interior point solves: their linear forms.

:mod:`recopt.optimizer.compiled` solves a convex staging program whose every constraint is
linear in its coordinates. Whether a problem has such a form is decided here, apart from
the compiled program's Functions: an optimize call that looks for the form but answers
by another path (the solver first, where the equal-alpha design misses the objective's
own limit) does not import them.
"""

from __future__ import annotations

from recopt.optimizer import kkt

__all__ = ["MAX_STAGES", "linear_form", "clear_forms"]

#: largest N compiled (the Newton system is written out entry by entry)
MAX_STAGES = 12
_FORMS: dict = {}  #: structure -> its form (None: not a linear form); a few bytes each


def clear_forms() -> None:
    """Drop the forms looked up (looked up again on next use)."""
    _FORMS.clear()


def linear_form(problem, structure):
    """The :class:`~recopt.optimizer.kkt.ConvexForm` the compiled interior point solves, or
    None.

    Parameters
    ----------
    problem : Problem
    structure : Structure
        The optimize call's structure (objective, N, parachute assignment, free variables).

    Returns
    -------
    ConvexForm or None
        A form whose rows are all linear in its coordinates: objective altitude or time,
        alpha the only free variable, load-limited stages, no payload drag, no canopy,
        N <= :data:`MAX_STAGES`, no limit of the other kind and no cutter limit (the
        objective's own limit is judged on the re-evaluated design).
    """
    s = structure
    key = (s, problem.min_drag_area_ratio is not None, problem.max_time is not None,
           problem.altitude_limit is not None, problem.max_cutter_time is not None,
           problem.payload_drag_area == 0.0, problem.final_drag_area is None)
    if key not in _FORMS:
        _FORMS[key] = _linear_form(problem, s)
    return _FORMS[key]


def _linear_form(problem, s):
    if s.objective not in ("altitude", "time") or s.free_area or s.free_q0 or s.canopy \
            or s.n > MAX_STAGES or problem.final_drag_area is not None:
        return None
    other = problem.max_time if s.objective == "altitude" else problem.altitude_limit
    form = kkt.supported_form(s.objective, s.chutes,
                              dar=problem.min_drag_area_ratio is not None,
                              altitude_limit=other is not None and s.objective == "time",
                              time_limit=other is not None and s.objective == "altitude",
                              cutter_limit=problem.max_cutter_time is not None,
                              payload_drag_area=problem.payload_drag_area, canopy=s.canopy)
    if form is None or form.cutter_limit:
        return None
    return form
