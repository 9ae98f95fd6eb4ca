"""The simulator's public names under their first module path, ``recopt.simulator.trajectory``
(the package's modules hold them: :mod:`.flight`, :mod:`.batch`, :mod:`.results`,
:mod:`.inputs`, :mod:`.equations`)."""

from recopt.core.dynamics import (
    ATMOSPHERES,
    DEFAULT_DRAG_COEFFICIENT,
    fill_diameter,
    fill_time,
)
from recopt.simulator.batch import BatchResult, batch_inputs, simulate_batch
from recopt.simulator.equations import point_mass_equations
from recopt.simulator.flight import GROUND_ALTITUDE, simulate
from recopt.simulator.inputs import (
    DEFAULT_MACH_WARNING,
    FILL_DIAMETERS,
    TRIGGERS,
    check_design_problem,
    flight_obstacle,
)
from recopt.simulator.results import HISTORY_COLUMNS, MachWarning, SimulationResult, StageResult

__all__ = [
    "simulate",
    "flight_obstacle",
    "simulate_batch",
    "SimulationResult",
    "HISTORY_COLUMNS",
    "StageResult",
    "BatchResult",
    "MachWarning",
    "check_design_problem",
    "point_mass_equations",
    "batch_inputs",
    "fill_time",
    "fill_diameter",
    "ATMOSPHERES",
    "TRIGGERS",
    "FILL_DIAMETERS",
    "DEFAULT_DRAG_COEFFICIENT",
    "DEFAULT_MACH_WARNING",
    "GROUND_ALTITUDE",
]
