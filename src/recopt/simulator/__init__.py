"""Trajectory simulation of a design: a planar point mass flown stage by stage, one case
(:func:`simulate`, CasADi's cvodes) or many vertical step-drag cases at once
(:func:`simulate_batch`, numpy).

Modules: :mod:`.flight` (one flight, stage by stage), :mod:`.pieces` (a smooth piece and its
events), :mod:`.flow` (the stiff integrator of a piece), :mod:`.samples` (peaks, histories,
warnings), :mod:`.results` (what a flight returns), :mod:`.inputs` (the checks before a
flight), :mod:`.batch` (many at once), :mod:`.equations` (the equations for SciPy).
"""

from recopt.simulator import trajectory
from recopt.simulator.trajectory import *  # noqa: F403 - the names of trajectory.__all__

__all__ = list(trajectory.__all__)
