"""Names and tolerances of the staging optimizer (no solver, no physics: cheap to import).

The CLI builds its ``--objective`` and ``--free`` choices from these without importing
CasADi or the formulation.
"""

from __future__ import annotations

import functools
import math

from recopt.core.staging import ALPHA_MAX
from recopt.units import Message, Quantity

__all__ = ["OBJECTIVES", "OBJECTIVE_KINDS", "FREE_VARIABLES", "ALPHA_MAX", "W_MAX",
           "FEASIBILITY_RTOL", "PAYLOAD_LOAD_MARGIN", "CERTIFY_RTOL", "ENVELOPE_RTOL",
           "ENVELOPE_GRID", "ENVELOPE_EVALUATIONS", "CHECK_MODES", "ACTIVE_TOL", "OWN_LIMITS",
           "DEFAULT_TIME_LIMIT", "BARRIER_FACTOR", "START_MARGIN", "ROUNDING", "cost_unit"]

#: objective name -> description (units of ``OptimizationResult.value``)
#: (the unit is a field of each Message, so ``.render("si")`` names the SI unit)
OBJECTIVES = {
    "altitude": Message("altitude loss z_N [{u:unit}] (minimized)", u=Quantity(0, "length")),
    "time": Message("total time t_N [s] (minimized)"),
    "cutter_time": Message("longest reefing cutter delay, t_DR(N-1) for one parachute stage "
                           "[s] (minimized)"),
    "q0": Message("deployment dynamic pressure q0 [{u:unit}] (maximized: the envelope "
                  "question)", u=Quantity(0, "pressure")),
    "weighted": Message("w_t t_N / t_ref + w_z z_N / z_ref [-] (minimized; t_ref, z_ref: the "
                        "equal-alpha baseline's t_N and z_N)"),
}
#: objective name -> unit kind of its value (recopt.units)
OBJECTIVE_KINDS = {"altitude": "length", "time": "time", "cutter_time": "time",
                   "q0": "pressure", "weighted": "dimensionless"}
FREE_VARIABLES = ("alpha", "drag_area", "q0")
W_MAX = -math.log1p(-ALPHA_MAX)  #: bound of w = -ln(1 - alpha)
FEASIBILITY_RTOL = 1e-6  #: relative slack of the re-evaluation that decides success
#: default wall-time limit of one optimize call [s]: IPOPT stops there
#: (Maximum_WallTime_Exceeded, status not_converged) and the global check and the
#: diagnosis are skipped once it has passed; FATROP, which takes no time limit, runs in a
#: worker process ended after half of what is left, at most
#: recopt.optimizer.engine.FATROP_SECONDS (recopt.optimizer.watchdog)
DEFAULT_TIME_LIMIT = 60.0
#: a load-limited stage's opening load from the payload's drag alone, q (C_D S)_M/S, at
#: most (1 - this) DLL: the stage's canopy area (DLL/q - (C_D S)_M/S)/X_S stays above 0
PAYLOAD_LOAD_MARGIN = 1e-9
#: relative agreement required of an independent check (duality gap, convex program, DP
#: bracket, multi-start). The NLP stops at tol 1e-8 on O(1)-scaled constraints and the
#: FATROP path backs its inequalities off by 3e-8 (its optimum may lie a few 1e-7 inside
#: the exact one); Clarabel's tolerances are 1e-8: 1e-6 is above all of these (the
#: agreement found is in benchmarks/results/optimize.md)
CERTIFY_RTOL = 1e-6
#: relative half width of the DP envelope bracket that certifies a largest q0 (objective
#: "q0" where the convex program does not apply: payload drag, existing canopy): the DP
#: meets every constraint at q0/(1 + w) and proves none can at q0 (1 + w). The DP on
#: 2000 ln q nodes resolves about 4e-4 of the RPV envelope, so w = 5e-4
ENVELOPE_RTOL = 5e-4
ENVELOPE_GRID = 2000
#: DP solves the envelope check may use: 2 per limit kind bracket a right answer (1 kind:
#: 2, both kinds: up to 4); beyond that the check gives way to multi-start (a value 0.1 %
#: off is decided in 2-4 solves, 1 % off would take 8)
ENVELOPE_EVALUATIONS = 6
#: values of ``optimize(check=...)``
CHECK_MODES = (True, False, None, "auto", "full", "none")
ACTIVE_TOL = 1e-6  #: scaled constraint value above which a constraint counts as active
#: objective -> the problem's limits on the objective itself (left out of the NLP)
OWN_LIMITS = {"altitude": ("max_altitude_loss", "final_altitude"), "time": ("max_time",),
              "cutter_time": ("max_cutter_time",)}

# the primal-dual interior points of recopt.optimizer.interior (numpy, many problems) and
# recopt.optimizer.compiled (one compiled program): the same method, the same constants
#: mu of the method: the barrier parameter t aims at mu m / eta each step (Boyd and
#: Vandenberghe suggest 10-20; 30 takes fewer iterations on these programs, with the same
#: answers)
BARRIER_FACTOR = 30.0
#: the start ends at this fraction of q_F (strictly feasible)
START_MARGIN = 1.0 - 1e-3
#: the stationarity residual that rounding y to double precision leaves, per |H_ii y_i|
#: (16 unit roundoffs)
ROUNDING = 16.0 * 2.0 ** -53


@functools.lru_cache(maxsize=None)
def cost_unit(kind: str, limit_kind: str) -> Message:
    """The unit of d objective / d limit: "{objective unit} per {limit unit}", a Message that
    renders in either unit system. A ratio's unit is no word ("ft per unit" for a DAR
    bound, "per psf" for the weighted objective), as "-" would read in a table."""
    if limit_kind == "dimensionless":
        template = "per unit" if kind == "dimensionless" else "{f:unit} per unit"
    else:
        template = "per {g:unit}" if kind == "dimensionless" else "{f:unit} per {g:unit}"
    return Message(template, f=Quantity(0, kind), g=Quantity(0, limit_kind))
