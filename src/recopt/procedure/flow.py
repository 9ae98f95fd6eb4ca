"""The report's design procedure (Section IV) in the order of its flow chart, on the
problem's given shock factors: :func:`flow_chart`. :func:`recopt.procedure.design`
(:mod:`~recopt.procedure.entry`) runs it, or sizes the design on the opening loads
computed from the inflation, which runs it in turn."""

from __future__ import annotations

from recopt.core import staging
from recopt.problem import Problem
from recopt.procedure.choices import (
    alphas_from_options,
    chosen_stages,
    given_areas,
    load_limited_stages,
)
from recopt.procedure.diagnosis import diagnose, stage_count_diagnosis
from recopt.procedure.evaluation import evaluate
from recopt.procedure.result import Design
from recopt.procedure.stage_count import (
    MAX_OPERATING_STAGES,
    check_deceleration,
    minimum_operating_stages,
    unreachable,
)
from recopt.procedure.verdicts import Constraint, Judged


def flow_chart(problem: Problem, stages: int | None = None, *, checked: bool | str = True,
               alpha_near: float | None = None) -> Design:
    """Carry out the report's design procedure (Section IV) on ``problem``, its shock
    factors given (``[inflation]`` and ``shock_factor = "computed"`` are not read here:
    :func:`recopt.procedure.design` handles them). Parameters and result as
    :func:`recopt.procedure.design`'s; ``alpha_near``, a guess of Eq. (19)'s equal alpha
    (a design of nearby shock factors), changes nothing but the work of its root.
    """
    p = problem
    n_real, n_min, note = minimum_operating_stages(p)
    notes = [note]
    if n_min == 0:
        check_deceleration(p)
    n, spp = chosen_stages(p, stages, notes)
    lines = unreachable(p, n_real, n_min)
    if n is None:
        if lines:
            return no_stage_design(p, n_real, n_min, notes, lines)
        n = n_min
    diagnosis = lines + stage_count_diagnosis(p, n, n_real, n_min)
    alphas = alphas_from_options(p, n)
    if p.design.drag_areas == "load":
        q0, alphas, areas = load_limited_stages(p, n, alphas, notes, alpha_near)
        method = "equal alpha" if p.design.alpha is None else "designer's alpha"
    else:
        q0 = p.deployment_q
        alphas, areas, method = given_areas(p, q0, n, alphas, notes)
    d = evaluate(p, q0, alphas, areas, spp, notes, method, checked=checked is True)
    d.stage_counts = n_real, n_min
    if checked == "deferred":  # the same verdicts and diagnosis, made when first read
        d.defer_constraints(Judged(d))
        d.defer_diagnosis(lambda: diagnosis + diagnose(d))
    elif checked:
        d.diagnosis = diagnosis + diagnose(d)
    return d


def no_stage_design(p: Problem, n_real: float, n_min: int, notes, lines) -> Design:
    """The answer for a problem no design of at most MAX_OPERATING_STAGES stages meets."""
    if n_min == 0:
        xs = p.max_shock_factor
        q_stall = staging.stall_q(p.weight, p.design_limit_load, xs, p.payload_drag_area)
        con = Constraint("final_q", "lowest q load-limited stages reach (alpha -> 1)",
                         q_stall, p.final_q, "<=", "pressure")
    else:
        con = Constraint("operating_stages", "operating stages N needed (Eq. 20, alpha -> 1)",
                         float(n_min), float(MAX_OPERATING_STAGES if p.max_operating_stages
                                             is None else min(p.max_operating_stages,
                                                              MAX_OPERATING_STAGES)),
                         "<=", "dimensionless")
    d = Design(problem=p, q0=p.deployment_q, stages=staging.StageSequence(), parachute=[],
               constraints=[con], notes=list(notes), diagnosis=list(lines),
               stage_counts=(n_real, n_min), method="none")
    return d
