"""Trajectory simulation of a design: a planar point mass flown stage by stage, one case
(:func:`simulate`, CasADi's cvodes) or many vertical step-drag cases at once
(:func:`simulate_batch`, numpy).

Modules: :mod:`.flight` (one flight, stage by stage), :mod:`.pieces` (a smooth piece and its
events), :mod:`.flow` (the stiff integrator of a piece), :mod:`.samples` (peaks, histories,
warnings), :mod:`.results` (what a flight returns), :mod:`.inputs` (the checks before a
flight), :mod:`.batch` (many at once), :mod:`.equations` (the equations for SciPy).
:mod:`.trajectory` holds every public name under its first module path.

The public names are loaded on first use (PEP 562): one flight does not import the batch
simulator, nor the batch the flight's integrator.
"""

from recopt.util.lazy import lazy_api as _lazy_api

#: public name -> the module that defines it (imported on first use); the names and
#: their order are those of recopt.simulator.trajectory.__all__
_API = {
    "simulate": "recopt.simulator.flight",
    "flight_obstacle": "recopt.simulator.inputs",
    "simulate_batch": "recopt.simulator.batch",
    "SimulationResult": "recopt.simulator.results",
    "HISTORY_COLUMNS": "recopt.simulator.results",
    "StageResult": "recopt.simulator.results",
    "BatchResult": "recopt.simulator.batch",
    "MachWarning": "recopt.simulator.results",
    "check_design_problem": "recopt.simulator.inputs",
    "point_mass_equations": "recopt.simulator.equations",
    "batch_inputs": "recopt.simulator.batch",
    "fill_time": "recopt.core.dynamics",
    "fill_diameter": "recopt.core.dynamics",
    "ATMOSPHERES": "recopt.core.dynamics",
    "TRIGGERS": "recopt.simulator.inputs",
    "FILL_DIAMETERS": "recopt.simulator.inputs",
    "DEFAULT_DRAG_COEFFICIENT": "recopt.core.dynamics",
    "DEFAULT_MACH_WARNING": "recopt.simulator.inputs",
    "GROUND_ALTITUDE": "recopt.simulator.flight",
}

__all__ = list(_API)

__getattr__, __dir__ = _lazy_api(__name__, _API, globals())
