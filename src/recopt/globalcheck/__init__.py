"""Independent global checks of an optimum.

Dynamic programming over ln q: :mod:`.dp` (load-limited stages), :mod:`.dp_general`
(payload drag, an existing final canopy), on the grid of :mod:`.grid` with the stage costs
of :mod:`.costs`, results and certificates in :mod:`.dp_result`, the largest q_0 in
:mod:`.dp_envelope`, the wall-time limit of a DP call in :mod:`.deadline`; the
exponential-cone programs of the convex cases (:mod:`.convex`); multi-start
(:mod:`.multistart`).

The public names are loaded on first use (PEP 562): a caller of one method imports no
other method's module.
"""

# multistart is also the name of its module: bound here, the function stays the package's
# name once the module is imported
from recopt.globalcheck.multistart import MultistartResult, alpha_starts, multistart
from recopt.util.lazy import lazy_api as _lazy_api

#: public name -> the module that defines it (imported on first use)
_API = {
    "DPResult": "recopt.globalcheck.dp_result",
    "dp_optimum": "recopt.globalcheck.dp",
    "certify": "recopt.globalcheck.dp_result",
    "DeploymentQBracket": "recopt.globalcheck.dp_envelope",
    "dp_max_deployment_q": "recopt.globalcheck.dp_envelope",
    "OBJECTIVES": "recopt.globalcheck.dp",
    "DEFAULT_GRID": "recopt.globalcheck.dp",
    "DEFAULT_TIME_LIMIT": "recopt.globalcheck.dp",
}

__all__ = ["MultistartResult", "multistart", "alpha_starts", *_API]

_api_getattr, __dir__ = _lazy_api(__name__, _API, globals())


def __getattr__(name):
    # EnvelopeResult: a deprecated name of DeploymentQBracket, answered with a warning so
    # that callers importing it keep working; batch.envelope has the class of
    # recopt.envelope's result under that name
    if name == "EnvelopeResult":
        import warnings

        warnings.warn("recopt.globalcheck.EnvelopeResult is deprecated: use "
                      "recopt.globalcheck.DeploymentQBracket", DeprecationWarning, stacklevel=2)
        return _api_getattr("DeploymentQBracket")
    return _api_getattr(name)
