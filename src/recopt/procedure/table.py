"""Equal-alpha designs over the number of stages, and the ideal N -> infinity limit
(Sec. IV.B): :func:`stage_count_table`."""

from __future__ import annotations

import math

from recopt.core import staging
from recopt.problem import Problem, check_problem
from recopt.procedure.entry import design
from recopt.procedure.stage_count import (
    MAX_OPERATING_STAGES,
    largest_stage_count,
    minimum_operating_stages,
    unreachable,
)


def stage_count_table(problem: Problem, max_stages: int | None = None) -> list:
    """Equal-alpha designs for every N from the fewest possible up to ``max_stages``.

    Each row: N, alpha, t_F, z_F, N_m, M and the design itself; the last row is the
    ideal N -> infinity limit (Sec. IV.B), with alpha = 0. ``closed_form`` says where N_m
    and M come from: True, the real bounds of Eqs. (30) and (33a) (a DAR given and no
    payload drag, which those equations assume); False, the design's own whole counts
    (its most stages in one parachute, its parachute stages), and the ideal row's M is
    then None (its N_m too, where a DAR is given).
    """
    p = check_problem(problem)
    n_real, n_min, _ = minimum_operating_stages(p)
    if n_min == 0 and p.payload_drag_area == 0.0:
        design(p)  # the bad-input error of W_T X_S >= DLL
    top = min(max(largest_stage_count(p, max_stages), n_min), MAX_OPERATING_STAGES)
    xs = p.max_shock_factor
    closed_form = p.min_drag_area_ratio is not None and p.payload_drag_area == 0.0
    rows = []
    base = p.with_report_procedure()
    for n in range(max(n_min, 1), top + 1) if n_min else ():
        d = design(base, stages=n)
        a = d.stages.alpha[0]
        row = {"N": n, "alpha": a, "t_F": d.total_time, "z_F": d.altitude_loss, "design": d,
               "closed_form": closed_form}
        if closed_form:
            row["N_m"] = float(staging.max_stages_per_parachute(
                p.min_drag_area_ratio, a, p.weight, xs, p.design_limit_load))
            row["M"] = float(staging.min_parachute_stages_from_q(
                p.deployment_q, p.final_q, p.min_drag_area_ratio, a, p.weight, xs,
                p.design_limit_load))
        else:
            row["N_m"] = max(d.stages_per_parachute)
            row["M"] = d.parachute_stages
        rows.append(row)
    ideal = {"N": math.inf, "alpha": 0.0,
             "t_F": float(staging.ideal_time(p.deployment_q, p.final_q, p.weight,
                                             p.design_limit_load, xs, p.density, p.gravity,
                                             p.payload_drag_area)),
             "z_F": float(staging.ideal_altitude_loss(p.deployment_q, p.final_q, p.weight,
                                                      p.design_limit_load, xs, p.density,
                                                      p.gravity, p.payload_drag_area)),
             # no DAR: a parachute stage may hold any number of stages
             "N_m": math.inf if closed_form or p.min_drag_area_ratio is None else None,
             "M": None, "design": None, "closed_form": closed_form,
             "unreachable": unreachable(p, n_real, n_min)}
    if closed_form:
        ideal["M"] = float(staging.min_parachute_stages_from_q(
            p.deployment_q, p.final_q, p.min_drag_area_ratio, 0.0, p.weight, xs,
            p.design_limit_load))
    rows.append(ideal)
    return rows
