"""The report's equal-alpha design that an optimum starts from and is compared with.

Sec. IV's procedure with load-limited stages (Eq. 19 for the equal alpha, Eq. 16 for the
existing canopy), at the problem's q0 or, when q0 is free, at the largest q0 (or reefed
alpha) for which it meets every constraint. Baselines are cached per (problem, N,
canopy, assignment, q0 free); a cached one is handed out with its own notes lists.
"""

from __future__ import annotations

import math

from recopt.core import staging
from recopt.core.bisection import bisect
from recopt.optimizer.constants import ALPHA_MAX
from recopt.problem import Problem
from recopt.procedure import Design, evaluate
from recopt.procedure import design as _report_design
from recopt.procedure.verdicts import CONSTRAINT_RTOL, EXACT_CONSTRAINTS
from recopt.units import Message, Quantity

__all__ = ["baseline_design", "hardware_baseline", "clear_baselines", "fresh", "SETUPS"]

_BASELINES: dict = {}  # (problem, N, canopy, assignment, q0 free) -> Design


#: (Structure, baseline) of the optimize calls made so far, by their arguments (kept by
#: :func:`recopt.optimizer.solve.optimize`, dropped with the baselines)
SETUPS: dict = {}


def clear_baselines() -> None:
    """Drop every cached baseline."""
    _BASELINES.clear()
    SETUPS.clear()


def _equal_alpha_to(problem: Problem, q0: float, xs, q_target: float) -> float:
    """Equal alpha of load-limited stages (X_S ``xs``, one per stage) from q0 to q_target.

    Bisection on the closed form (Eq. 19; the Appendix product with payload drag);
    ALPHA_MAX if even that does not reach q_target, 0 if q0 <= q_target.
    """
    p = problem
    n = len(xs)

    def final(a):
        return _final_q(p, q0, a, xs)

    if q0 <= q_target:
        return 0.0
    if p.payload_drag_area == 0.0 and all(x == xs[0] for x in xs):
        # Eq. (19) solved for alpha, exact without payload drag
        a = float(staging.equal_alpha(q0, q_target, n, p.weight, xs[0], p.design_limit_load))
        return min(max(a, 0.0), ALPHA_MAX)
    if final(ALPHA_MAX) > q_target:
        return ALPHA_MAX
    x_mean = sum(xs) / n
    # Eq. (19)'s estimate, where it is defined: at W_T X_S = DLL load-limited stages
    # without payload drag never decelerate, and the estimate divides by zero
    guess = (staging.equal_alpha(q0, q_target, n, p.weight, x_mean, p.design_limit_load)
             if p.weight * x_mean != p.design_limit_load else ALPHA_MAX / 2.0)
    return bisect(lambda a: final(a) > q_target, 0.0, ALPHA_MAX, xtol=1e-13,
                  decided=_decided(final, q_target, float(guess))).middle


#: secant steps that refine Eq. (19)'s estimate (mean X_S, no payload drag) of the root
_SECANT_STEPS = 4
#: half width of the window around the refined root inside which the bisection calls its
#: test; outside it the verdict is known (bisect's ``decided``)
_WINDOW = 1e-11
#: relative distance from q_target that each end of the window must keep: far above the
#: rounding of q_DRN (a few units in the last place per stage), so that the verdict at
#: every alpha beyond an end is the end's (q_DRN falls with alpha)
_WINDOW_MARGIN = 1e-12


def _decided(final, q_target, guess):
    """(below, above) where ``final(a) > q_target`` is known to hold at and below
    ``below`` and to fail at and above ``above``: a window around the root that secant
    steps from ``guess`` find, each end checked. Only the number of the bisection's calls
    depends on it, never its trials or result; (-inf, inf) (no call saved) where the
    window is not confirmed."""
    unknown = (-math.inf, math.inf)
    a0 = min(max(guess, 1e-6), ALPHA_MAX - 1e-6)
    a1 = a0 * (1.0 + 1e-4)
    r0, r1 = final(a0) - q_target, final(a1) - q_target
    for _ in range(_SECANT_STEPS):
        if not (math.isfinite(r1) and r1 != r0):
            break
        a0, a1, r0 = a1, a1 - r1 * (a1 - a0) / (r1 - r0), r1
        if not 0.0 < a1 < ALPHA_MAX:
            return unknown
        r1 = final(a1) - q_target
    below, above = a1 - _WINDOW, a1 + _WINDOW
    if not 0.0 < below < above < ALPHA_MAX:
        return unknown
    margin = _WINDOW_MARGIN * q_target
    if final(below) - q_target > margin and q_target - final(above) > margin:
        return below, above
    return unknown


def _final_q(problem: Problem, q0: float, alpha: float, xs) -> float:
    """q_DRN of load-limited stages (X_S ``xs``, one per stage) at one alpha from q0.

    The dynamic pressures of :func:`recopt.core.staging.stage_sequence` alone (Eqs. 2, 3
    and 5, the Appendix forms with payload drag, in its order: the same numbers), without
    the times, altitudes and loads that a search on alpha does not read.
    """
    p = problem
    q = q0
    for x in xs:
        area = staging.load_limited_drag_area(q, p.design_limit_load, x, p.payload_drag_area)
        if not area + p.payload_drag_area > 0.0:  # DLL / q lost below the payload's drag:
            return math.inf  # no canopy opens there, so no alpha reaches any q
        q = staging.disreef_q(q, staging.terminal_q(p.weight, area, p.payload_drag_area), alpha)
    return q


def _baseline_at(problem: Problem, q0: float, n: int, canopy: bool, spp) -> Design:
    """Equal-alpha design at a given q0 (with the existing final canopy if ``canopy``)."""
    p = problem
    if not canopy:
        if q0 == p.deployment_q:  # verdicts and diagnosis made where read (often never)
            return _report_design(p.with_report_procedure(stages_per_parachute=spp), stages=n,
                                  checked="deferred")
        a = _equal_alpha_to(p, q0, p.shock_factors(n), p.final_q)
        return evaluate(p, q0, [a] * n, None, spp,
                        [Message("equal alpha = {a:.4f} from Eq. (19) with N = {n} at q0 = "
                                 "{q0:.2f}", a=a, n=n, q0=Quantity(q0, "pressure"))],
                        method="equal alpha")
    area = p.final_drag_area
    xs = p.shock_factors(n)
    q_open = p.design_limit_load / (xs[-1] * area + p.payload_drag_area)  # Eq. (16)/Appendix
    a = _equal_alpha_to(p, q0, xs[:-1], q_open) if n > 1 else 0.0
    reefed = [a] * (n - 1)
    seq = staging.stage_sequence(q0, reefed + [0.5], p.weight, p.design_limit_load, xs,
                                 p.density, p.gravity, p.payload_drag_area,
                                 [None] * (n - 1) + [area])
    a_n = float(staging.alpha_for_final_q(seq.q_start[-1], seq.q_terminal[-1], p.final_q))
    a_n = min(max(a_n, 0.0), ALPHA_MAX)
    notes = [Message("equal alpha = {a:.4f} for the {reefed} reefed stage(s), disreefing where "
                     "the existing {area:g} canopy opens at the design limit load (Eq. 16); "
                     "alpha_N = {a_n:.5f} so that q_DRN = q_F (Eqs. 12, 18)", a=a,
                     reefed=n - 1, area=Quantity(area, "area"), a_n=a_n)]
    return evaluate(p, q0, reefed + [a_n], [None] * (n - 1) + [area], spp, notes,
                    method="equal alpha, existing final canopy")


def hardware_baseline(problem: Problem, n: int, spp) -> Design | None:
    """The design ``[design] drag_areas`` and ``cutter_times`` give, as baseline and start.

    None when the file gives no hardware, when it has another number of stages than N,
    or when the hardware does not reach q_F (no finite start).
    """
    opt = problem.design
    if not opt.hardware or len(opt.drag_areas) != n:
        return None
    d = _report_design(problem)
    if not (math.isfinite(d.total_time) and all(0.0 <= a < 1.0 for a in d.stages.alpha)):
        return None
    return evaluate(problem, d.q0, d.stages.alpha, d.stages.drag_area, spp, d.notes,
                    method="hardware")


def _largest_feasible_q0(fn, q_lo: float, q_hi: float, iters: int = 60):
    """Largest q in [q_lo, q_hi] with fn(q).feasible, by bisection on ln q.

    Assumes feasibility is monotone in q0 (every stage time grows like sqrt(q0) and
    every altitude like q0 at fixed structure). Returns (q, design) or (None, design at
    q_lo) if even q_lo is infeasible.
    """
    d_lo = fn(q_lo)
    if not d_lo.feasible:
        return None, d_lo
    d_hi = fn(q_hi)
    if d_hi.feasible:
        return q_hi, d_hi
    log_q, best = _last_feasible(lambda x: fn(math.exp(x)), math.log(q_lo), math.log(q_hi),
                                 d_lo, iters, d_hi)
    return math.exp(log_q), best


#: regula falsi (Illinois) steps that narrow a feasibility bracket before its bisection
_FALSI_STEPS = 24
#: width of ln q0 below which the margins are interpolated (q0 within a factor 4)
_SMOOTH = math.log(4.0)


def _margin(constraints, names, slack=False) -> float:
    """The smallest margin of the constraints named ``names``, each relative to its limit
    (floored at 1); one without a finite margin counts 0 when met, -1 when not. With
    ``slack``, each plus the rounding slack that its verdict allows (the margin is then 0
    where the verdict changes)."""
    worst = math.inf
    for c in constraints:
        if c.name not in names:
            continue
        value, limit = float(c.value), float(c.limit)
        m = (limit - value if c.sense == "<=" else value - limit) / max(1.0, abs(limit))
        if slack and c.sense != ">" and c.name not in EXACT_CONSTRAINTS:
            m += CONSTRAINT_RTOL
        worst = min(worst, m if math.isfinite(m) else 0.0 if c.met else -1.0)
    return worst


def _last_feasible(fn, lo, hi, d_lo, iterations, d_hi=None):
    """(x, fn(x)) of the largest x in [lo, hi] whose design is feasible, by bisection.

    ``d_lo`` is the feasible fn(lo); fn(hi) is not feasible. Given ``d_hi`` (fn(hi)),
    regula falsi on the margin of the constraints it violates (:func:`_margin`) first
    shrinks the bracket; every trial is judged by all its constraints, as a bisection
    trial is, so the bracket stays one (feasible lo, infeasible hi) and the bisection from
    it, run to adjacent floats, ends where the bisection of the whole interval would.
    """
    best = [d_lo]  # the last feasible trial is the design at the bracket's lo

    def judged(x):
        d = fn(x)
        constraints = d.constraints  # every constraint judged once per trial
        ok = all(c.met for c in constraints)
        if ok:
            best[0] = d
        return ok, constraints

    if d_hi is not None:
        lo, hi = _falsi(judged, lo, hi, d_lo.constraints, d_hi.constraints)
    return bisect(lambda x: judged(x)[0], lo, hi, iterations=iterations).lo, best[0]


def _falsi(judged, lo, hi, c_lo, c_hi):
    """(lo, hi) of x (ln q0, or a reefed alpha) narrowed by regula falsi (Anderson-Bjorck)
    on the margin of the constraints (by name) that ``c_hi`` (hi's) violates and ``c_lo``
    (lo's) meets with room (one met with equality by every design, as q_F by the equal
    alpha, tells nothing of where the boundary lies), :data:`_FALSI_STEPS` trials at the
    most. The margins count the verdicts' slack, so that they change sign where the
    verdict changes."""
    rows = {c.name for c in c_hi if not c.met}
    rows = {k for k in rows if _margin(c_lo, {k}) > 1e-9}
    if not rows:
        return lo, hi
    m_lo = max(_margin(c_lo, rows, True), 0.0)
    m_hi = min(_margin(c_hi, rows, True), -1e-300)
    side = 0
    for _ in range(_FALSI_STEPS):
        if hi - lo <= 1e-13 * max(1.0, abs(hi)) or not m_lo > m_hi:
            break
        if hi - lo > _SMOOTH:  # far apart the margins are far from linear: halve
            x = 0.5 * (lo + hi)
        else:  # interpolated in e^x: an altitude grows like q0, a time like sqrt(q0)
            q_lo, q_hi = math.exp(lo), math.exp(hi)
            x = math.log(q_hi - m_hi * (q_hi - q_lo) / (m_hi - m_lo))
        if not lo < x < hi:
            break
        ok, constraints = judged(x)
        m = _margin(constraints, rows, True)
        if ok:
            m, m_old, lo = max(m, 0.0), m_lo, x
            m_lo, m_hi, side = m, (m_hi * _shrink(m, m_old) if side == 1 else m_hi), 1
        else:
            m, m_old, hi = min(m, -1e-300), m_hi, x
            m_hi, m_lo, side = m, (m_lo * _shrink(m, m_old) if side == -1 else m_lo), -1
    return lo, hi


def _shrink(m, m_old) -> float:
    """Anderson-Bjorck's factor on the kept end's margin when the same end is replaced
    twice running (a margin curved towards the root: plain Illinois halves it)."""
    g = 1.0 - m / m_old if m_old else 0.0
    return g if g > 0.0 else 0.5


def _report_canopy_baseline(problem: Problem, n: int, spp) -> Design:
    """The report's Sec. IV.A procedure done exactly: the largest feasible reefed alpha.

    One alpha for the reefed stages, q0 backed off so that the last stage is the
    existing canopy at the design limit load (Eq. 16 solved for q0), alpha_N solved so
    that q_DRN = q_F (Eqs. 12, 18); q0 grows with alpha, so the largest alpha (by
    bisection) for which the design meets every constraint gives the baseline q0.
    """
    base = problem.with_design(last_alpha="final", deployment_q="final_drag_area",
                               drag_areas="load", stages_per_parachute=spp,
                               operating_stages=n)

    def fn(a):
        d = _report_design(base.with_design(alpha=a), stages=n)
        # the alpha is the search's, not the designer's (whose [design] alpha it replaces)
        d.method = "equal alpha, existing final canopy"
        return d

    d_lo = fn(0.0)
    if not d_lo.feasible or n == 1:
        d_lo.notes.append("the report's procedure (Sec. IV.A) finds no feasible design")
        return d_lo
    d_hi = fn(ALPHA_MAX)
    if d_hi.feasible:
        return d_hi
    lo, best = _last_feasible(fn, 0.0, ALPHA_MAX, d_lo, 60, d_hi)
    best.notes.append(f"reefed alpha = {lo:.5f}: the largest for which the report's "
                      "procedure meets every constraint (bisection; the report's hand "
                      "iteration of Sec. IV.A, done exactly)")
    return best


def baseline_design(problem: Problem, stages: int, objective: str = "altitude",
                    canopy: bool = False, stages_per_parachute=None,
                    free_q0: bool = False) -> Design:
    """The report's equal-alpha design that an optimum is compared with.

    Parameters
    ----------
    problem : Problem
    stages : int
        Operating stages N.
    objective : str
        One of :data:`OBJECTIVES`.
    canopy : bool
        The last stage is the existing final canopy ``final_drag_area`` [ft^2]; the
        reefed stages then share one alpha and disreef where it opens at the design
        limit load (the report's Sec. IV.A procedure, Eq. 16), and alpha_N reaches q_F.
    stages_per_parachute : sequence of int, optional
    free_q0 : bool
        q0 is a decision variable (always for ``objective="q0"``).

    Returns
    -------
    Design
        With q0 fixed: the equal-alpha design at the problem's q0 (Eq. 19; Sec. IV).
        With q0 free and no canopy: the same family at the largest q0 [psf] for which it
        meets every constraint, found by bisection on ln q0 between q_F and 64 q0. With
        q0 free and the canopy: the report's Sec. IV.A procedure (one reefed alpha, q0
        from Eq. 16, alpha_N from Eqs. 12/18) at the largest reefed alpha that meets
        every constraint (bisection): the report's hand iteration, done exactly.
    """
    import numpy as np

    unflown = problem.inflation is not None
    if unflown:
        # on the closed form's step timeline, as the optimum's: recopt design's equal-alpha
        # design flies the [inflation]'s fills, the optimizer's NLP does not
        problem = problem.with_values(inflation=None)
    free_q0 = bool(free_q0 or objective == "q0")
    key = (problem, stages, canopy, None if stages_per_parachute is None
           else tuple(stages_per_parachute), free_q0)
    try:
        hit = _BASELINES.get(key)
    except TypeError:  # an unhashable problem: no cache
        key, hit = None, None
    if hit is None:
        with np.errstate(invalid="ignore", divide="ignore"):  # an impossible baseline is NaN
            hit = _baseline_design(problem, stages, objective, canopy, stages_per_parachute,
                                   free_q0)
        if key is not None:
            if len(_BASELINES) > 512:
                _BASELINES.clear()
            _BASELINES[key] = hit
    d = hit if key is None else fresh(hit)
    if unflown:  # the cached design is the plain problem's too: the note is this call's
        d.notes.append("the [inflation]'s fills are not flown here, nor in the optimum: each "
                       "stage opens as a step (the closed form's timeline); recopt design and "
                       "recopt simulate fly them")
    return d


def fresh(d: Design) -> Design:
    """A cached design with lists of its own: the stage table's columns, the parachute
    stages, the constraints, notes and diagnosis (a caller may change any list it is
    handed, and the next call's result must not show it).

    The problem and the Constraint rows are shared: nothing changes them after
    :func:`recopt.procedure.evaluate` has built them.
    """
    # what copy.copy does for a dataclass, without its reduce protocol (on every warm call);
    # a diagnosis or constraints not made yet are made by the copy that reads them
    fresh = object.__new__(type(d))
    fresh.__dict__.update(d.__dict__)
    stages = object.__new__(type(d.stages))
    stages.__dict__.update({name: list(column) for name, column in vars(d.stages).items()})
    fresh.stages, fresh.parachute, fresh.notes = stages, list(d.parachute), list(d.notes)
    for name in ("constraints", "diagnosis"):
        if name in d.__dict__:
            fresh.__dict__[name] = list(d.__dict__[name])
    return fresh


def _baseline_design(problem, stages, objective, canopy, stages_per_parachute, free_q0):
    p = problem
    if not (free_q0 or objective == "q0"):
        return _baseline_at(p, p.deployment_q, stages, canopy, stages_per_parachute)

    if canopy:
        return _report_canopy_baseline(p, stages, stages_per_parachute)

    def fn(q):
        return _baseline_at(p, q, stages, canopy, stages_per_parachute)

    q_lo = p.final_q * (1.0 + 1e-9)
    q, d = _largest_feasible_q0(fn, q_lo, 64.0 * p.deployment_q)
    if q is None:
        d.notes.append("no q0 makes the equal-alpha design feasible")
    else:
        d.notes.append(Message("q0 = {q:.2f}: the largest q0 for which the equal-alpha design "
                               "meets every constraint (bisection on ln q0)",
                               q=Quantity(q, "pressure")))
    return d


