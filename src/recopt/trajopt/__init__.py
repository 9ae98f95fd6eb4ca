"""Optimal reefing on the simulated trajectory (the report's "computer trajectory program").

The closed-form optimizer (:mod:`recopt.optimize`) optimizes the report's idealised
model: a vertical trajectory, one density, step increases of drag area. The report ends
Sec. IV.A where the designer refines the design "by using his computer trajectory
program" (for the Class I RPV at a 25 deg dive angle, after "numerous computer runs").
This package automates those runs: the hardware of each stage (its drag area and the
delay of its reefing cutter), and q0 when it is maximized, are the decision variables
of an optimal-control problem whose dynamics are the planar point mass of
:mod:`recopt.core.dynamics`, the same equations the simulator integrates.

Transcription: direct multiple shooting. Each operating stage is a phase of free
duration (time scaled to [0, 1] per phase), cut into ``INTERVALS`` shooting intervals
(twice as many in the last stage, the longest),
each integrated by ``SUBSTEPS`` classical RK4 steps; the last stage ends where q
reaches q_F. States: altitude loss z, speed V and (off the vertical) the flight-path
angle gamma, scaled. Constraints, all measured on the flight: the opening load of each
stage X_S q (C_D S) + q (C_D S)_M/S <= DLL at its opening instant, the longest cutter
delay (from its parachute's deployment, as :attr:`recopt.procedure.Design.cutter_delays`),
total time, altitude loss to q_F, ALT_F, DAR and growing drag areas within each
parachute stage, and an existing final canopy fixed. With a fill model a stage may end
during its fill (its cutter firing, or q_F reached, mid-fill), a structure of its own that
an active-set rule on the multipliers chooses. One IPOPT solver is built per problem
structure and cached; the problem data are its parameters.

Every returned design is flown again by :func:`recopt.simulator.simulate` (cvodes,
rtol 1e-10, exact cutter events) and every constraint is re-checked on that flight:
success needs IPOPT's convergence, a re-flight that agrees with the optimizer's
trajectory to ``REFLIGHT_RTOL`` and no constraint violated by more than
``FEASIBILITY_RTOL`` (relative).

The package: :mod:`~recopt.trajopt.constants` (objectives, tolerances, solver limits),
:mod:`~recopt.trajopt.formulation` (the multiple-shooting NLP of one problem structure and
its solver cache), :mod:`~recopt.trajopt.setup` (the arguments, the structure, the hardware
and fill model, the closed-form start), :mod:`~recopt.trajopt.guess` (the start's flight, the
scales and parameters), :mod:`~recopt.trajopt.solve` (:func:`optimize_trajectory`: the solve,
its backed-off limits and phase 1, the multi-start), :mod:`~recopt.trajopt.verdicts` (the
status, message and result of a solve), :mod:`~recopt.trajopt.verification` (the
re-flight and the re-check of every constraint) and :mod:`~recopt.trajopt.result`
(:class:`TrajectoryResult`).
"""

from recopt.trajopt.constants import (
    FEASIBILITY_RTOL,
    FREE_VARIABLES,
    MAX_ITER,
    OBJECTIVES,
    REFLIGHT_RTOL,
)
from recopt.trajopt.formulation import clear_cache
from recopt.trajopt.result import TrajectoryResult
from recopt.trajopt.solve import optimize_trajectory

__all__ = [
    "OBJECTIVES",
    "FREE_VARIABLES",
    "REFLIGHT_RTOL",
    "FEASIBILITY_RTOL",
    "MAX_ITER",
    "TrajectoryResult",
    "optimize_trajectory",
    "clear_cache",
]
