"""The report's default procedure on arrays of cases, one numpy entry per case:
:func:`vector_designs`, below the chunk runners (:mod:`~recopt.batch.vector`,
:mod:`~recopt.batch.columns`) that fill their tables from it."""

from __future__ import annotations

__all__ = ["vector_designs"]


def vector_designs(q0, weight, final_q, design_limit_load, shock_factor, density, gravity,
                   stages=None):
    """Equal-alpha designs of many cases at once (numpy arrays, one entry per case).

    The report's default procedure (Sec. IV) with load-limited stages and no payload
    drag: N from Eq. (20) with alpha = 1 (or ``stages``), the equal alpha from Eq. (19)
    and the stage table from :func:`recopt.core.staging.stage_sequence` evaluated on arrays,
    one pass per stage index over every case with that N.

    Returns
    -------
    dict
        ``"N"`` (int array) and, per N, ``"groups"``: list of (index array, StageSequence).
    """
    import numpy as np

    from recopt.core import staging
    from recopt.procedure import MAX_OPERATING_STAGES

    q0 = np.asarray(q0, float)
    weight, final_q = np.broadcast_to(weight, q0.shape), np.broadcast_to(final_q, q0.shape)
    dll = np.broadcast_to(design_limit_load, q0.shape)
    xs = np.broadcast_to(shock_factor, q0.shape)
    rho, g = np.broadcast_to(density, q0.shape), np.broadcast_to(gravity, q0.shape)
    with np.errstate(all="ignore"):
        # Eq. (20) with alpha = 1 in the arithmetic of procedure.minimum_operating_stages
        # (staging.load_limited_stage_count): at a whole N the two must round alike
        n_real = np.log(q0 / final_q) / np.log(dll / (weight * xs))
        n_min = np.where(n_real == np.floor(n_real), np.floor(n_real) + 1, np.ceil(n_real))
        # beyond the cap the count only routes the case to design() (no int64 overflow)
        n_min = np.where(np.isfinite(n_min) & (n_real > 0),
                         np.minimum(n_min, MAX_OPERATING_STAGES + 1), 0).astype(int)
    n = n_min.copy() if stages is None else np.where(np.asarray(stages) > 0, stages, n_min)
    n = np.where(n_min > 0, n, 0)  # W_T X_S >= DLL: no load-limited stage decelerates
    groups = []
    # the stage counts present (np.unique would import numpy.ma in every worker)
    present = np.bincount(np.clip(n, 0, MAX_OPERATING_STAGES + 1).astype(int).reshape(-1))
    for count in np.flatnonzero(present):
        if count <= 0 or count > MAX_OPERATING_STAGES:  # design() answers these one by one
            continue
        idx = np.nonzero(n == count)[0]
        with np.errstate(all="ignore"):
            alpha = staging.equal_alpha(q0[idx], final_q[idx], int(count), weight[idx], xs[idx],
                                        dll[idx])
            seq = staging.stage_sequence(q0[idx], [alpha] * int(count), weight[idx], dll[idx],
                                         xs[idx], rho[idx], g[idx])
        groups.append((idx, seq))
    return {"N": n, "n_min": n_min, "n_real": n_real, "groups": groups}
