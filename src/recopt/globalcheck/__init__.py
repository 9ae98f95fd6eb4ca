"""Independent global checks of an optimum.

Dynamic programming over ln q: :mod:`.dp` (load-limited stages), :mod:`.dp_general`
(payload drag, an existing final canopy), on the grid of :mod:`.grid` with the stage costs
of :mod:`.costs`, results and certificates in :mod:`.dp_result`, the largest q_0 in
:mod:`.dp_envelope`, the wall-time limit of a DP call in :mod:`.deadline`; the
exponential-cone programs of the convex cases (:mod:`.convex`); multi-start
(:mod:`.multistart`).
"""

import warnings

from recopt.globalcheck.dp import DEFAULT_GRID, DEFAULT_TIME_LIMIT, OBJECTIVES, dp_optimum
from recopt.globalcheck.dp_envelope import DeploymentQBracket, dp_max_deployment_q
from recopt.globalcheck.dp_result import DPResult, certify
from recopt.globalcheck.multistart import MultistartResult, alpha_starts, multistart

__all__ = ["DPResult", "dp_optimum", "certify", "MultistartResult", "multistart",
           "alpha_starts", "DeploymentQBracket", "dp_max_deployment_q", "OBJECTIVES",
           "DEFAULT_GRID", "DEFAULT_TIME_LIMIT"]


def __getattr__(name):
    # EnvelopeResult was the name of DeploymentQBracket; batch.envelope has the class of
    # recopt.envelope's result under that name
    if name == "EnvelopeResult":
        warnings.warn("recopt.globalcheck.EnvelopeResult is deprecated: use "
                      "recopt.globalcheck.DeploymentQBracket", DeprecationWarning, stacklevel=2)
        return DeploymentQBracket
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
