"""The design procedure of Section IV, on a :class:`~recopt.problem.Problem`.

Order of the report's flow chart: feasibility of N against the staging constraints,
then alpha, then time and altitude against their constraints, every constraint with
its margin, the parachute stages, and the designer's relaxations (q0 backed off for a
chosen alpha, a different last alpha, q0 from an existing final canopy, a DAR-limited
last stage). All physics comes from :mod:`recopt.core.staging`.

The rooms: :mod:`~recopt.procedure.entry` (:func:`design`, on any problem),
:mod:`~recopt.procedure.flow` (the procedure itself, on given shock factors),
:mod:`~recopt.procedure.choices` (the designer's ``[design]`` choices and the alphas
and q0 they solve for), :mod:`~recopt.procedure.evaluation` (:func:`evaluate` of a fully
specified design), :mod:`~recopt.procedure.result` (:class:`Design`),
:mod:`~recopt.procedure.verdicts` (the constraint table, :class:`Constraint` and the
sentences of violated constraints), :mod:`~recopt.procedure.stage_count` (the fewest
stages, Eq. 20), :mod:`~recopt.procedure.roots` (the alpha and q0 roots),
:mod:`~recopt.procedure.diagnosis` (what would have to change) and
:mod:`~recopt.procedure.table` (the table over N, Sec. IV.B).
"""

from recopt.procedure.diagnosis import too_many_stages
from recopt.procedure.entry import design
from recopt.procedure.evaluation import (
    assign_parachute_stages,
    check_stages_per_parachute,
    evaluate,
)
from recopt.procedure.result import STAGE_COLUMNS, Design, check_design
from recopt.procedure.roots import final_q_load_limited
from recopt.procedure.stage_count import (
    MAX_OPERATING_STAGES,
    check_deceleration,
    check_stage_count,
    largest_stage_count,
    minimum_operating_stages,
)
from recopt.procedure.table import stage_count_table
from recopt.procedure.verdicts import (
    CONSTRAINT_NAMES,
    CONSTRAINT_RTOL,
    EXACT_CONSTRAINTS,
    LIMIT_CONSTRAINTS,
    STAGING_CONSTRAINTS,
    VIOLATED_SIGN,
    VIOLATION,
    Constraint,
    constraint_rows,
    design_constraints,
    unbounded_sentence,
    unbounded_verdict,
    undefined_stage,
    violation_format,
    violation_message,
)

__all__ = [
    "Constraint",
    "Design",
    "check_design",
    "VIOLATED_SIGN",
    "VIOLATION",
    "violation_message",
    "violation_format",
    "unbounded_verdict",
    "unbounded_sentence",
    "undefined_stage",
    "design",
    "evaluate",
    "design_constraints",
    "constraint_rows",
    "minimum_operating_stages",
    "check_deceleration",
    "largest_stage_count",
    "check_stage_count",
    "too_many_stages",
    "final_q_load_limited",
    "stage_count_table",
    "assign_parachute_stages",
    "check_stages_per_parachute",
    "STAGE_COLUMNS",
    "MAX_OPERATING_STAGES",
    "STAGING_CONSTRAINTS",
    "LIMIT_CONSTRAINTS",
    "CONSTRAINT_NAMES",
    "CONSTRAINT_RTOL",
    "EXACT_CONSTRAINTS",
]
