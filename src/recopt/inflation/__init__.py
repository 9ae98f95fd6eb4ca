"""Opening loads from the canopy inflation (the report's Recommendation 2).

The closed form takes every opening load as a given shock factor X_S times q times
the drag area. Here the load is computed from the inflation instead: the canopy
fills over t_f = n D0 / V, the system decelerates while it fills (the simulator's
point-mass dynamics over :mod:`recopt.core.dynamics`), and the largest drag force of
the fill is the opening load.

S_prev is 0 for the first stage of each parachute (inflation from line stretch) and
the previous stage's drag area after a cutter fires (disreef). The load reported is
the peak of q ((C_D S)(t) + (C_D S)_M/S); its canopy part over C_k q_open S_n is
Pflanz's opening-load factor X1 (1 for a step, n -> 0), a function of the ballistic
parameter A = 2 m / (rho S_n V t_f) and j; Pflanz's closed form is shown beside it.

The package, one concern per module:

* :mod:`~recopt.inflation.model`: the ``[inflation]`` table and its sourced defaults;
* :mod:`~recopt.inflation.fill`: the drag area during a fill and the integrated fill;
* :mod:`~recopt.inflation.pflanz`: Pflanz's closed-form X1(A, j);
* :mod:`~recopt.inflation.loads`: every stage's opening load, and the snatch load;
* :mod:`~recopt.inflation.computed`: ``shock_factor = "computed"``, the design sized
  on its own loads;
* :mod:`~recopt.inflation.chart`: Knacke's opening-force chart.
"""

from recopt.inflation.chart import opening_force_chart
from recopt.inflation.computed import (
    MAX_ITERATIONS,
    TOLERANCE,
    attach,
    computed_design,
    computed_optimum,
    fixed_point,
)
from recopt.inflation.fill import (
    drag_area,
    fill_branch,
    fill_opening,
    inflation_pieces,
    ramp_branch,
)
from recopt.inflation.loads import InflationLoads, StageLoad, opening_loads, snatch_load
from recopt.inflation.model import (
    DEFAULT_DRAG_COEFFICIENT,
    INFLATION_KEYS,
    PARAMETER_DEFAULTS,
    InflationModel,
    inflation_from_table,
    load_model_text,
    stage_roles,
)
from recopt.inflation.pflanz import pflanz_x1

__all__ = [
    "InflationModel",
    "StageLoad",
    "InflationLoads",
    "INFLATION_KEYS",
    "PARAMETER_DEFAULTS",
    "DEFAULT_DRAG_COEFFICIENT",
    "inflation_from_table",
    "stage_roles",
    "drag_area",
    "fill_branch",
    "ramp_branch",
    "inflation_pieces",
    "pflanz_x1",
    "fill_opening",
    "opening_loads",
    "computed_design",
    "computed_optimum",
    "attach",
    "fixed_point",
    "snatch_load",
    "load_model_text",
    "opening_force_chart",
    "MAX_ITERATIONS",
    "TOLERANCE",
]
