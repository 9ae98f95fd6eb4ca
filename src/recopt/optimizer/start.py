"""The start of the convex programs' interior points, written once.

The batch interior point (:mod:`recopt.optimizer.interior`, numpy columns of many
problems) and the compiled one (:mod:`recopt.optimizer.compiled`, CasADi symbols of one
problem) start from the same strictly feasible design: :func:`start_alpha` serves both,
with its arithmetic taken from :mod:`recopt.core.backend`.
"""

from __future__ import annotations

from recopt.core import backend
from recopt.optimizer.constants import START_MARGIN

__all__ = ["start_alpha"]

#: smallest start alpha (a stage that barely slows still moves the start off q0)
_ALPHA_FLOOR = 1e-3


def start_alpha(q0, final_q, betas, alpha_max):
    """The start's equal alpha (Eq. 19) of load-limited stages: it ends at START_MARGIN q_F.

    Where q_F is barely reachable (every alpha near ``alpha_max``, the lowest end q_low
    just below q_F) it ends halfway between q_low and q_F in ln q instead, so that it lies
    strictly inside both the final-q and the alpha_max rows of the program.

    Parameters
    ----------
    q0 : float, array or CasADi symbol
        Dynamic pressure at the first stage's opening, q_0. [psf]
    final_q : float, array or CasADi symbol
        The largest final dynamic pressure, q_F. [psf]
    betas : sequence
        W_T X_S / DLL of each stage, in order (floats, arrays or CasADi symbols).
    alpha_max : float or CasADi symbol
        The largest alpha of a stage.

    Returns
    -------
    float, array or CasADi symbol
        The alpha of every stage, in [1e-3, (1 + alpha_max) / 2]; 1e-3 where Eq. (19) has
        no number (0 / 0: q_F at q_0 with stages that do not slow).

    Notes
    -----
    A stage at alpha ends at q (1 + alpha (beta - 1)) (Eq. 15); at ``alpha_max`` it ends at
    q (beta + (1 - alpha_max) (1 - beta)). The equal alpha uses the stages' mean beta.
    """
    n = len(betas)
    q_low = q0
    for beta in betas:
        q_low = q_low * (beta + (1.0 - alpha_max) * (1.0 - beta))
    q_end = backend.fmax(START_MARGIN * final_q, backend.sqrt(final_q * q_low))
    mean_beta = sum(betas) / n
    alpha = ((q_end / q0) ** (1.0 / n) - 1.0) / (mean_beta - 1.0)
    # a comparison with NaN is false: no number starts at the floor
    return backend.where(alpha >= _ALPHA_FLOOR, backend.fmin(alpha, 0.5 * (1.0 + alpha_max)),
                         _ALPHA_FLOOR)
