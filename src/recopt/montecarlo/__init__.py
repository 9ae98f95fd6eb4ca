"""Monte Carlo robustness of a staged design, and designs robust by construction.

The hardware of a design (its drag areas and cutter delays) is flown many times with
the dispersions of ``[dispersions]`` (:mod:`recopt.montecarlo.dispersions`): each sample's opening
loads, final q, altitude loss and time are recorded, summarized (percentiles, the
probability of exceeding DLL with its Wilson interval) and streamed to a table.
"""

from recopt.montecarlo.flight import MODELS, Nominal, effective_hardware, fly, nominal_from_design
from recopt.montecarlo.run import (
    DESIGNS,
    MonteCarloResult,
    chunk_size_for,
    nominal_design,
    run_montecarlo,
)
from recopt.montecarlo.sampling import draw
from recopt.montecarlo.stats import PERCENTILES, Accumulator, wilson_interval

__all__ = ["run_montecarlo", "MonteCarloResult", "nominal_design", "DESIGNS", "MODELS",
           "Nominal", "nominal_from_design", "effective_hardware", "fly", "draw",
           "wilson_interval", "Accumulator", "PERCENTILES", "chunk_size_for"]
