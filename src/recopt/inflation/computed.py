"""``shock_factor = "computed"``: a design sized on its own computed opening loads.

:func:`computed_design` iterates design -> loads -> effective X_S per stage -> design
to a fixed point (the drag area changes the fill, the fill changes the load);
:func:`computed_optimum` does the same around an optimizer's solve.
"""

from __future__ import annotations

import itertools
import math
import operator
from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np

from recopt.core import staging
from recopt.errors import ProblemError, SolverError
from recopt.inflation.loads import (
    inflation_obstacle,
    opening_loads,
    shock_factor_slopes,
    shock_factors_and_slopes,
)
from recopt.inflation.model import InflationModel
from recopt.inflation.trials import load_limited_columns, trials_of
from recopt.units import Message, Quantity
from recopt.util.finite import is_finite

MAX_ITERATIONS = 40  #: bound of the computed-load fixed point
TOLERANCE = 1e-10  #: relative change of every effective X_S that ends the fixed point


def fixed_point(problem, solve, stages=None, max_iterations=MAX_ITERATIONS,
                tolerance=TOLERANCE, final=None, quick=None):
    """Size a design on its computed opening loads.

    Parameters
    ----------
    problem : Problem
        With ``computed_shock_factor``; its ``shock_factor`` is the first guess.
    solve : callable
        ``solve(problem_with_given_xs) -> Design`` (the design procedure, or an
        optimizer's design), called at every iteration.
    stages : int, optional
        Not used by the iteration itself; documented for callers that fix N.
    max_iterations : int
    tolerance : float
        Relative change of every effective X_S that ends the iteration.
    final : callable, optional
        Like ``solve``, for the design returned (default ``solve``): the iteration may
        use a lighter form of the same design (the procedure without its checks). Once
        the iteration is about to settle, it evaluates its trials with ``final``, so that
        the design that settles it is the one returned.
    quick : callable, optional
        ``quick(problem, shock_factor, slopes=False, trial_problem=None) -> _Step or
        None``: the effective X_S of the trial of ``problem`` with this X_S (one value, or
        one per stage) without its design (None where it does not apply: the trial is
        then designed by ``solve``, and for the first its slopes asked of ``quick``
        again); ``trial_problem()`` gives the trial problem where it is needed. Not for a
        trial expected to settle.

    Returns
    -------
    (Design, InflationLoads)
        The last design (its problem carries the effective X_S per stage) and its loads,
        with ``iterations``, ``converged`` and ``change`` set.

    Notes
    -----
    Each step designs with the current X_S per stage, computes the loads of that
    design and takes X_S,n = (F_n - q_n (C_D S)_M/S) / (q_n S_n). When the number
    of stages changes, the next step starts from the largest X_S for every stage.
    """
    model = problem.inflation or InflationModel()
    final = final or solve

    def evaluate(state, slopes=False, settling=False):
        fast = None if quick is None or settling else quick(state.problem, state.xs, slopes,
                                                             state.trial)
        if fast is not None:
            return fast
        d = (final if settling else solve)(state.trial())
        obstacle = inflation_obstacle(d)
        if obstacle:
            raise _Uninflatable(state.trial(), obstacle)
        fast = None if quick is None or not slopes else quick(state.problem, state.xs, True)
        if fast is not None:  # a first trial designed (its alpha), its fills compiled
            fast.result = d
            return fast
        xs, loads, q_open, flown, slope = shock_factors_and_slopes(d, model, slopes)
        return _Step(d, xs.tolist(), loads.tolist(), q_open.tolist(),
                     [float(q) for q in d.stages.q_start], flown,
                     None if slope is None else slope.tolist(), settling)

    last, trial, it, converged, change = _iterate(problem, evaluate, max_iterations,
                                                  tolerance)
    d = last.result if last is not None and last.final else final(trial)
    loads = opening_loads(d, model, flown=None if last is None else last.flown)
    loads.iterations, loads.converged, loads.change = it, converged, change
    return d, loads


@dataclass
class _Step:
    """One evaluation of the computed-load map: a design and its effective X_S.

    Lists of floats, one entry per stage: the iteration's arithmetic on six numbers is
    plain float arithmetic (numpy's call overhead would be most of its cost).
    """

    result: object  #: the design, or the optimizer's result
    shock_factors: list  #: effective X_S per stage [-]
    loads: list  #: computed opening loads [lbf]
    q_open: list  #: q at line stretch or disreef [psf]
    q_start: list  #: the closed form's q at each stage's start [psf]
    flown: object = None  #: the inflations flown, when the loads were only evaluated
    slopes: list | None = None  #: d X_eff,n / d X_S,n (when asked for)
    final: bool = False  #: evaluated with the design returned (``final`` of fixed_point)

    @classmethod
    def of(cls, result, loads, slopes=None):
        """From an InflationLoads."""
        return cls(result, [s.shock_factor for s in loads.stages],
                   [s.load for s in loads.stages], [s.q_open for s in loads.stages],
                   [s.q_start for s in loads.stages], slopes=slopes)


#: the next change within this many tolerances is expected to end the iteration
SETTLING = 30.0
#: largest factor by which one step may change an X_S: a step beyond it (a stage whose
#: load hardly depends on its own size, where Newton's diagonal step is nearly unbounded)
#: is cut back to it, so that no trial leaves the range of X_S the loads were computed over
STEP_FACTOR = 2.0


@dataclass
class _Iteration:
    """The state of the computed-load fixed point between two evaluations.

    The map iterated is the preconditioned H(x) = x + (G(x) - x) / (1 - G'_nn), G the
    effective X_S of the design sized with x, G'_nn the slope of each stage's effective
    X_S in its own X_S at the first design of a stage count: Newton's step for the
    diagonal of the Jacobian, so that Anderson's extrapolation (type II, the last
    ``memory`` differences) has only the coupling between stages left to learn.
    """

    problem: object  #: the problem iterated (its assignment of stages kept once fixed)
    xs: object  #: the next trial X_S: one value, or one per stage
    memory: int = 3
    change: float = math.inf  #: largest relative change of an X_S at the last evaluation
    previous_change: float = math.inf  #: the same at the evaluation before
    precondition: list | None = None  #: 1 / (1 - G'_nn) per stage
    last: tuple | None = None  #: (H(x), H(x) - x) of the last trial of this stage count
    #: (change of H(x) - x, change of H(x)) between consecutive trials, the last ``memory``
    differences: list = field(default_factory=list)
    _trial: tuple = (None, None)  #: (X_S, its trial problem) last built

    def trial(self):
        """The problem with the trial X_S given (built once per trial X_S)."""
        xs, built = self._trial
        if built is None or xs is not self.xs:
            built = self.problem.with_values(shock_factor=self.xs, computed_shock_factor=False,
                                             inflation=None)
            self._trial = (self.xs, built)
        return built

    def settling(self, tolerance):
        """Whether the next evaluation is expected to end the iteration: the next change
        extrapolated from the last two (the change times their ratio, the iteration being
        superlinear) within :data:`SETTLING` times the tolerance. Only a guess, which
        decides how the next trial is designed, never whether the iteration has ended."""
        if not math.isfinite(self.previous_change):
            return False
        ratio = self.change / self.previous_change if self.previous_change > 0.0 else 1.0
        return self.change * min(ratio, 1.0) <= SETTLING * tolerance

    def restart(self, shock_factors):
        """A new stage count: start again from the largest X_S of the last evaluation."""
        self.last, self.differences, self.precondition = None, [], None
        self.change = self.previous_change = math.inf
        self.xs = max(shock_factors)

    def advance(self, x, out: _Step):
        """The next trial X_S after evaluation ``out`` of the trial ``x`` (lists of floats)."""
        if self.precondition is None:
            slopes = out.slopes if out.slopes is not None else [0.0] * len(x)
            self.precondition = [1.0 / (1.0 - s) if math.isfinite(s) and s < 0.9 else 1.0
                                 for s in slopes]
        new = [v + p * (g - v) for v, p, g in zip(x, self.precondition, out.shock_factors)]
        if self.change > self.previous_change:
            self._keep_assignment(out, len(x))
        residual = [g - v for v, g in zip(x, new)]
        if self.last is not None:
            g0, f0 = self.last
            self.differences = (self.differences + [(
                [b - a for a, b in zip(f0, residual)], [b - a for a, b in zip(g0, new)])]
            )[-self.memory:]
        self.last = (new, residual)
        step = self._extrapolated(new, residual) if self.differences else new
        step = [_clamp(s, v / STEP_FACTOR, v * STEP_FACTOR) for s, v in zip(step, x)]
        self.xs = tuple(step) if len(step) > 1 else step[0]

    def _extrapolated(self, new, residual):
        """Anderson's extrapolation from the differences, or H(x) = ``new`` when it is not
        to be trusted (not finite, or not positive)."""
        gamma = least_squares([f for f, _ in self.differences], residual)
        steps = zip(*(g for _, g in self.differences))  # per stage, its change per trial
        guess = [v - sum(map(operator.mul, gamma, d)) for v, d in zip(new, steps)]
        return guess if _all_positive(guess) else new

    def _keep_assignment(self, out, count):
        """Keep the assignment of stages to parachutes from here on (unless the problem
        fixes it for this N): an optimizer's stage boundaries move with X_S, and a stage
        that changes parachute jumps between inflating from zero drag area and from the
        previous one, so the map jumps."""
        fixed = self.problem.design.stages_per_parachute
        if fixed is None or sum(fixed) != count:
            chutes = _design_of(out.result).stages_per_parachute
            self.problem = self.problem.with_design(stages_per_parachute=tuple(chutes))


def _iterate(problem, evaluate, max_iterations, tolerance):
    """The computed-load fixed point X_S = G(X_S) (see :class:`_Iteration`).

    ``evaluate(state, slopes, settling)`` (``state`` the :class:`_Iteration`, whose
    ``trial()`` is the trial problem) returns a :class:`_Step` (with the
    slopes of each stage's effective X_S in its own X_S when ``slopes``; ``settling``
    when the trial is expected to end the iteration), or None when it failed. A step
    is cut to a change of X_S by :data:`STEP_FACTOR` at most; once the residual grows
    the parachute assignment is kept. A change of N restarts from the largest X_S.

    Returns
    -------
    (last evaluate() result, its trial problem, iterations, converged, last relative change)
    """
    state = _Iteration(problem, problem.inflation_guess())
    out = flown = None
    left = []  # the stage counts per-stage trials have left (see _count_changed)
    for it in range(1, max_iterations + 1):
        tried = state.xs
        try:
            out = evaluate(state, state.precondition is None, state.settling(tolerance))
        except ProblemError as exc:
            if it == 1:  # the first trial is the file's own design at the guessed X_S
                raise
            if not _count_changed(exc, tried):
                raise _unsettled(problem, it, tried, flown, _refusal(exc)) from exc
            left.append(len(tried))
            state.restart(list(flown.shock_factors))
            continue
        if out is None:
            return None, state.trial(), it, False, state.change
        count = len(out.shock_factors)
        if not count:
            raise _unsettled(problem, it, tried, flown, "has no design: " + "; ".join(
                str(v) for v in _design_of(out.result).violations))
        if count in left and not isinstance(tried, tuple):
            raise _unsettled(problem, it, tried, flown, _cycle(left, count))
        _require_sizable(problem, out)
        flown = out
        if _length(tried) not in (1, count):
            state.restart(out.shock_factors)
            continue
        x = list(tried) if isinstance(tried, tuple) else [tried] * count
        state.previous_change = state.change
        state.change = max(abs(g - v) / v for g, v in zip(out.shock_factors, x))
        if state.change <= tolerance:
            return out, state.trial(), it, True, state.change
        state.advance(x, out)
    return out, state.trial(), max_iterations, False, state.change


def _count_changed(exc, tried) -> bool:
    """Whether ``exc``, raised by the procedure on the per-stage trial ``tried``, is its
    refusal of X_S for another number of stages: the procedure takes N from the largest
    X_S (Eq. 20), so a trial can call for another N than it has values. That is the
    iteration's change of N (:meth:`_Iteration.restart`), not the file's: the file's
    shock_factor is "computed", so this key's refusal can only be of a trial's values."""
    return isinstance(tried, tuple) and exc.key == "[parachute] shock_factor"


def _cycle(left, count) -> str:
    """Why the iteration stops when a restart comes back to a stage count it has left."""
    counts = " and ".join(str(n) for n in dict.fromkeys(left))
    return (f"is for N = {count} stages again: its per-stage trials for N = {counts} called "
            f"for another number of stages (the procedure takes N from the largest X_S, "
            f"Eq. 20), and each time the iteration started again from the largest effective "
            f"X_S it came back to N = {count}")


def _refusal(exc) -> Message:
    """A trial's refusal ``exc`` as the reason the iteration stops."""
    from recopt.inflation.fill import FillTooLong

    if isinstance(exc, FillTooLong):
        return Message("cannot be flown: {what} would last {duration:.3g} s, longer than the "
                       "{longest:.3g} s the computed loads are accurate for at the {area:,.0f} "
                       "it reaches", what=exc.what, duration=exc.duration,
                       longest=exc.longest, area=Quantity(exc.area, "area"))
    return Message("is refused: {allowed}", allowed=exc.allowed)


#: why the loads of a stage far below DLL cannot size it, and what would have to change
_SLOW_FILL = (
    "a canopy whose fill lasts long against its deceleration peaks far below q S: its "
    "load grows much slower than its drag area, so the trials size it ever larger; a "
    "shorter fill (a smaller [inflation] fill_constant) would have to change that")


def _unsettled(problem, it, tried, flown, reason) -> SolverError:
    """The answer of an iteration that cannot go on: it does not settle (exit 1).

    ``tried`` is the trial of iteration ``it`` that ended it for ``reason``; ``flown``
    the last trial whose loads were computed (its figures are given), None if none."""
    # a restart tries one X_S for every stage, the other trials one per stage
    trial = ("trial of X_S per stage {xs}" if isinstance(tried, tuple)
             else "trial of one X_S for every stage, {xs},")
    xs = tried if isinstance(tried, tuple) else (tried,)
    parts = [Message("the computed-load iteration does not settle: at iteration {it} its "
                     + trial + " {reason}", it=it, xs=_numbers(xs), reason=reason)]
    if flown is not None:
        dll = float(problem.design_limit_load)
        low = min(range(len(flown.loads)), key=flown.loads.__getitem__)
        loads = Message.join(", ", (Message("{x:,.0f~}", x=Quantity(x, "force"))
                                    for x in flown.loads))
        parts.append(Message("; the last trial flown gave the effective X_S {xs} and the "
                             "loads {loads} {dll:unit} against DLL = {dll:,.0f}",
                             xs=_numbers(flown.shock_factors), loads=loads,
                             dll=Quantity(dll, "force")))
        if flown.loads[low] < dll:
            parts.append(Message(", stage {n} the lowest at {load:,.0f} (effective X_S "
                                 "{x:.3g}): {why}", n=low + 1,
                                 load=Quantity(flown.loads[low], "force"),
                                 x=flown.shock_factors[low], why=_SLOW_FILL))
    where = f"{problem.source}: " if problem.source else ""
    return SolverError(Message.join("", [where, *parts]))


def _numbers(values, form="{:.4g}") -> str:
    return ", ".join(form.format(v) for v in values)


def _clamp(value, lo, hi):
    """min(max(value, lo), hi), written out (NaN stays NaN, as there)."""
    value = lo if lo > value else value
    return hi if hi < value else value


def _all_positive(values) -> bool:
    """Whether every entry of a list of floats is a finite positive number."""
    return all(0.0 < v < math.inf for v in values)


#: a column of the least-squares problem whose part orthogonal to the columns before it
#: is below this fraction of its length (squared) is taken as dependent on them
RANK_TOLERANCE = 1e-10


def least_squares(columns, rhs):
    """The gamma that minimizes |A gamma - rhs|, A's columns ``columns`` [list of lists].

    The normal equations (A^T A) gamma = A^T rhs by Cholesky's factorization, in floats:
    for the few columns of Anderson's extrapolation that costs far less than a LAPACK
    call. Cholesky's accuracy does not depend on the columns' scales (van der Sluis), so
    the error of gamma is of order kappa^2 times the rounding, kappa the condition of A
    with its columns scaled to unit length; a column whose part orthogonal to the ones
    before it is below sqrt(:data:`RANK_TOLERANCE`) of its length (kappa beyond about
    1e5) is left to :func:`numpy.linalg.lstsq` (an SVD, its minimum-norm solution where A
    is rank deficient). Either is an extrapolation that the next trial checks.
    """
    m, mul = len(columns), operator.mul
    chol = []  # the rows of L, A^T A = L L^T
    for i, a in enumerate(columns):
        row = []
        for j in range(i):
            dot = sum(map(mul, a, columns[j]))
            if j:  # (an empty sum is 0: left out)
                dot -= sum(map(mul, row, chol[j]))
            row.append(dot / chol[j][j])
        square = sum(map(mul, a, a))
        pivot = square - sum(map(mul, row, row)) if row else square
        if not pivot > RANK_TOLERANCE * square:
            return np.linalg.lstsq(np.array(columns).T, np.asarray(rhs), rcond=None)[0].tolist()
        row.append(math.sqrt(pivot))
        chol.append(row)
    y = []  # L y = A^T rhs
    for i, a in enumerate(columns):
        dot = sum(map(mul, a, rhs))
        if i:
            dot -= sum(map(mul, chol[i], y))
        y.append(dot / chol[i][i])
    gamma = [0.0] * m  # L^T gamma = y
    for i in reversed(range(m)):
        value = y[i]
        if i + 1 < m:
            value -= sum(chol[k][i] * gamma[k] for k in range(i + 1, m))
        gamma[i] = value / chol[i][i]
    return gamma


def _require_sizable(problem, out):
    """Raise when the first stage's load is below the payload drag's at deployment (no
    positive X_S sizes it: the closed form's Eq. (1) cannot represent it)."""
    if _all_positive(out.shock_factors):
        return
    model = problem.inflation or InflationModel()
    if model.deployment_time > 0.0:
        raise ProblemError(
            "[inflation] deployment_time", model.deployment_time, Message(
                "stage 1 opens at q = {q:.4g} after the deployment time, and its load "
                "{load:.6g} is below the payload drag q0 (C_D S)_M/S of Eq. (1) at the "
                "deployment q0 = {q0:.6g}: no shock factor sizes it; shorten "
                "deployment_time, or give the conditions at line stretch as [deployment]",
                q=Quantity(out.q_open[0], "pressure"), load=Quantity(out.loads[0], "force"),
                q0=Quantity(out.q_start[0], "pressure")), problem.source)
    # with no deployment time stage 1 opens at q0, so its load is at least the payload's
    # drag there: it is no more when the canopy fills too slowly to add to it
    raise ProblemError(
        "[inflation] fill_constant", model.fill_constant, Message(
            "stage 1's load peaks at its opening on the payload's drag alone, q0 (C_D S)_M/S "
            "= {load:.6g} at q0 = {q0:.6g}: its fill is too slow for the canopy to add to "
            "it, and no shock factor sizes it (Eq. 1); a shorter fill (a smaller "
            "fill_constant) would", load=Quantity(out.loads[0], "force"),
            q0=Quantity(out.q_start[0], "pressure")), problem.source)


def _design_of(result):
    """The Design of a procedure's or an optimizer's result."""
    return getattr(result, "design", None) or result


def _length(xs):
    return len(xs) if isinstance(xs, tuple) else 1


def computed_design(problem, stages=None, solve=None):
    """The Section IV procedure with opening loads from the inflation.

    Parameters
    ----------
    problem : Problem
        ``[parachute] shock_factor = "computed"``.
    stages : int, optional
        N, as for :func:`recopt.procedure.design`.
    solve : callable, optional
        The procedure with given X_S; default the flow chart
        (:func:`recopt.procedure.flow.flow_chart`).

    Returns
    -------
    Design
        With ``inflation`` (the loads and the fixed point's convergence), the computed
        X_S per stage in its problem, and a constraint that the iteration converged.
    """
    from recopt.procedure.flow import flow_chart as procedure

    try:
        if solve is None:
            warm = _WarmDesigns(stages, problem.inflation or InflationModel())
            d, loads = fixed_point(problem, warm, quick=warm.quick, final=lambda p: procedure(
                p, stages=stages, alpha_near=warm.alpha))
        else:
            d, loads = fixed_point(problem, solve)
    except _Uninflatable as void:  # as recopt.procedure.design answers with a given X_S
        d = procedure(void.trial, stages=stages) if solve is None else solve(void.trial)
        d.problem = problem
        d.notes.append(Message.join("", ["opening loads of the [inflation] not computed: ",
                                         void.obstacle]))
        return d
    return attach(d, loads, problem)


class _Uninflatable(Exception):
    """The design of the trial problem ``trial`` has a stage that cannot be inflated (a
    drag area or q start not above 0, :func:`recopt.inflation.loads.inflation_obstacle`):
    the iteration cannot fly it, and the design's verdict, judged anew, says it is void."""

    def __init__(self, trial, obstacle):
        super().__init__(str(obstacle))
        self.trial, self.obstacle = trial, obstacle


#: secant steps of the warm-started alpha root before the procedure's own root is used
ALPHA_STEPS = 8


class _WarmDesigns:
    """The procedure's unchecked design of each trial X_S, its alpha root warm-started.

    The procedure solves Eq. (19) with X_S per stage, q_DRN(alpha) = q_F for the equal
    alpha of load-limited stages, by a bisection on [0, 1) at every call. The trials of
    the iteration differ little, so after the first design the same equation is solved
    by the secant method from the last alpha (its first slope the last root's, or a
    difference quotient after the procedure's own root; to the last bits of alpha), and
    only the stage columns the loads read are evaluated (:func:`_sized_stages`, the
    closed form's Eqs. 2-5; the design returned is the procedure's). That holds where the
    procedure's design is that equal alpha with every stage load-limited from the
    deployment q and a stage count the trials cannot change (given by the call or the
    file); anywhere else, and where the steps leave (0, 1) or do not settle, the design
    is the procedure's. Where the design options alone make it so, the first trial is
    not designed either: its alpha is the procedure's own root of Eq. (19)
    (:meth:`_first_alpha`), and the compiled trial (:meth:`quick`) takes it from there.
    """

    def __init__(self, stages, model=None):
        self.stages = stages
        self.model = model  #: the inflation model, for :meth:`quick` (None: no quick trials)
        self.alpha = None  #: the last design's equal alpha, when the warm start applies
        self.slope = None  #: the last secant slope of Eq. (19)'s log q_DRN in alpha
        self.designed = False  #: whether the procedure has designed a trial
        self._trials = None

    def quick(self, trial, shock_factor, slopes=False, trial_problem=None):
        """The effective X_S of the trial of ``trial`` (a problem; only its constants and
        design options are read) with ``shock_factor`` (one X_S, or one per stage) in one
        compiled call (:class:`~recopt.inflation.trials.Trials`), or None.

        Where the warm start applies and the assignment of stages to parachutes is fixed
        (``stages_per_parachute`` adds up to N), the trial's design, its fills and their
        effective X_S are one call, Newton's method on Eq. (19) from the last alpha, or
        for the first trial from the procedure's own root of it (:meth:`_first_alpha`,
        from ``trial_problem()``, the trial problem); None where that does not apply or
        does not settle (the trial is then designed).
        """
        n = None if self.model is None else self._fixed_count(trial)
        spp = trial.design.stages_per_parachute
        if n is None or spp is None or sum(spp) != n:
            return None
        xs = shock_factor if isinstance(shock_factor, tuple) else [shock_factor] * n
        if len(xs) != n:
            return None
        alpha = self.alpha
        if alpha is None and not self.designed and trial_problem is not None:
            alpha = self._first_alpha(trial_problem(), n)
        if alpha is None:
            return None
        if self._trials is None:
            self._trials = trials_of(trial, self.model, tuple(spp))
        out = self._trials(xs, alpha, slopes)
        if out is None:
            return None
        self.alpha = out["alpha"]
        return _Step(SimpleNamespace(stages_per_parachute=list(spp)), out["shock_factors"],
                     out["loads"], out["q_open"], out["q_start"], slopes=out["slopes"])

    @classmethod
    def _first_alpha(cls, trial, n):
        """Eq. (19)'s equal alpha of ``trial``'s N = ``n`` load-limited stages from the
        deployment q, solved as the procedure solves it, where the design options make the
        procedure's design that equal alpha (:meth:`_warm_options`) and it does not stop
        before (W_T X_S below DLL: a stage can decelerate); else None."""
        from recopt.procedure.roots import solve_equal_alpha

        p = trial
        if not cls._warm_options(p) or not is_finite(staging.stall_q(
                p.weight, p.design_limit_load, p.max_shock_factor, p.payload_drag_area)):
            return None
        try:
            alpha = solve_equal_alpha(p, p.deployment_q, n)
        except (ArithmeticError, ValueError):
            return None
        return alpha if 0.0 < alpha < 1.0 else None

    def __call__(self, trial):
        from recopt.procedure.flow import flow_chart as procedure

        n = self._fixed_count(trial)
        alpha = None if self.alpha is None or n is None else self._root(trial, n)
        if alpha is None:
            d = procedure(trial, stages=self.stages, checked=False)
            self.designed = True
            self.alpha = d.stages.alpha[0] if self._warm(trial, d, n) else None
            self.slope = None
            return d
        self.alpha = alpha
        return _sized_stages(trial, alpha, n)

    def _fixed_count(self, trial):
        opt = trial.design
        spp = opt.stages_per_parachute
        return self.stages or opt.operating_stages or (sum(spp) if spp else None)

    @staticmethod
    def _warm_options(trial):
        """Whether the design options of ``trial`` make the procedure's design of a fixed
        N the equal alpha the warm start solves: every stage load-limited (no given or
        DAR-limited areas) from the deployment q as given, its alphas Eq. (19)'s equal
        root (no alpha given, the last one not given either)."""
        opt = trial.design
        return (opt.alpha is None and opt.last_alpha in (None, "final")
                and opt.drag_areas == "load" and opt.deployment_q == "given")

    @classmethod
    def _warm(cls, trial, d, n):
        """Whether design ``d`` of ``trial`` is the equal alpha the warm start solves."""
        return (cls._warm_options(trial) and n == d.operating_stages
                and d.method == "equal alpha" and d.q0 == trial.deployment_q
                and len(set(d.stages.alpha)) == 1
                and d.stages.drag_area == d.stages.load_limited_drag_area)

    def _root(self, trial, n):
        """Eq. (19)'s equal alpha by the secant method from the last one, or None."""
        from recopt.procedure import final_q_load_limited

        q0, target = trial.deployment_q, math.log(trial.final_q)

        def f(a):
            return math.log(final_q_load_limited(trial, q0, [a] * n)) - target

        a, h = self.alpha, 1e-7
        try:
            fa = f(a)
            slope = self.slope if self.slope is not None else (f(a + h) - fa) / h
            for _ in range(ALPHA_STEPS):
                step = fa / slope
                b = a - step
                if not 0.0 < b < 1.0 or not math.isfinite(b):
                    return None
                if abs(step) <= 1e-15 * b:
                    self.slope = slope
                    return b
                fb = f(b)
                slope, a, fa = (fb - fa) / (b - a), b, fb
        except (ArithmeticError, ValueError):
            return None
        return None


def _sized_stages(trial, alpha, n):
    """The design of ``trial`` with ``n`` load-limited stages of equal ``alpha`` from the
    deployment q, with the stage columns its loads are computed from (alpha, drag areas,
    q at each start and disreef, Eqs. 2-5), not the times and altitudes: a trial of the
    iteration is sized on its loads, never reported."""
    from recopt.procedure import Design, assign_parachute_stages

    p = trial
    areas, starts, terminal, ends = load_limited_columns(
        p.deployment_q, alpha, p.shock_factors(n), p.weight, p.design_limit_load,
        p.payload_drag_area)
    seq = staging.StageSequence(alpha=[alpha] * n, drag_area=areas, q_start=starts,
                                q_terminal=terminal, q_disreef=ends,
                                load_limited_drag_area=list(areas))
    spp = p.design.stages_per_parachute
    chute = assign_parachute_stages(seq.drag_area, p.min_drag_area_ratio,
                                    spp if spp is not None and sum(spp) == n else None,
                                    p.max_parachute_stages)
    return Design(problem=p, q0=float(p.deployment_q), stages=seq, parachute=chute,
                  method="equal alpha")


def attach(d, loads, problem):
    """Give design ``d`` its loads, the computed-load notes and the convergence check."""
    from recopt.procedure import Constraint

    d.problem = d.problem.with_values(computed_shock_factor=problem.computed_shock_factor,
                                      inflation=problem.inflation)
    d.inflation = loads
    retime(d, loads)
    if problem.computed_shock_factor:
        xs = ", ".join(f"{s.shock_factor:.4f}" for s in loads.stages)
        d.notes.append(
            f"opening loads computed from the inflation: effective X_S per stage {xs} after "
            f"{loads.iterations} fixed-point iteration(s) (largest last change "
            f"{change_text(loads, '.1e')}; "
            f"{'converged' if loads.converged else 'NOT converged'})")
        if not loads.converged:
            d.constraints.append(Constraint(
                "computed_loads_converged",
                f"computed-load iteration converged (relative change of X_S after "
                f"{loads.iterations} iterations)", loads.change, TOLERANCE, "<=",
                "dimensionless",
                unbounded=None if math.isfinite(loads.change) else change_text(loads, "")))
            d.diagnosis.append(
                f"the computed-load iteration did not settle in {loads.iterations} iterations "
                f"(last relative change of X_S {change_text(loads, '.2e')}): the design is "
                f"sized on loads that are not yet its own" + _unsettled_reason(loads))
    if loads.snatch is not None and problem.max_snatch_load is not None:
        d.constraints.append(Constraint("max_snatch_load", "snatch load at line stretch",
                                        loads.snatch["load"], problem.max_snatch_load, "<=",
                                        "force"))
    return d


def change_text(loads, spec) -> str:
    """The last relative change of X_S of ``loads`` in ``spec``, or why there is none: a
    last trial that changed the number of stages has no X_S of the same stages to compare."""
    if math.isfinite(loads.change):
        return format(loads.change, spec)
    return "none: the last trial changed the number of stages"


def _unsettled_reason(loads) -> str:
    """Why the computed loads cannot fix a design, when a stage is cut mid-fill.

    A stage whose cutter fires before its canopy has filled hands the next stage a
    part-filled canopy at its peak force: the next stage opens at that load whatever
    its own drag area, so its load hardly depends on its size and the fixed point is
    not isolated (its Jacobian is singular). The stage cut the longest before it has filled
    is named; empty when no stage is cut mid-fill.
    """
    cut = [(now.fill_time - now.duration, now, after)
           for now, after in zip(loads.stages[:-1], loads.stages[1:])
           if after.role == "disreef" and math.isfinite(now.duration)
           and now.duration < now.fill_time]
    if not cut:
        return ""
    _, now, after = max(cut, key=lambda c: c[0])
    return (f"; stage {now.stage} is cut {now.fill_time - now.duration:.3g} s before "
            f"its canopy has filled (t_f = {now.fill_time:.3g} s), so stage "
            f"{after.stage} opens near the load stage {now.stage} reached whatever "
            f"its own drag area and the loads do not fix its size: a fill shorter "
            f"than stage {now.stage} (a smaller fill_constant or nominal_diameter) "
            f"would")


def retime(d, loads):
    """Stage durations, cutter times and altitudes of ``d`` from its inflation.

    The closed form opens every canopy at once, at deployment; with the inflation a
    stage fills first (less drag for t_f, so it needs longer to reach its disreef q),
    and its cutter clock starts at line stretch, ``deployment_time`` after deployment.
    Each stage's ``dt`` becomes the time from its line stretch or disreef until q
    reaches the closed form's disreef q (q_F for the last stage), the fill flown and the
    steady drag area after it in closed form, so that hardware firing at these cutter
    times opens every stage at the q its load was computed for. ``t`` counts from line
    stretch (the cutters' clock); ``z`` from deployment. The constraints on time and
    altitude are evaluated again on this timeline. A design given by its hardware
    (``[design] cutter_times``) keeps its cutter times: they are the hardware.
    """
    from recopt.procedure import LIMIT_CONSTRAINTS, design_constraints

    if not loads.stages or d.method == "hardware":
        return
    seq = d.stages
    seq.dt = [s.duration for s in loads.stages]
    seq.dz = [s.altitude_loss for s in loads.stages]
    seq.dz[0] += loads.deployment_altitude_loss
    seq.t = [float(v) for v in itertools.accumulate(seq.dt)]
    seq.z = [float(v) for v in itertools.accumulate(seq.dz)]
    closed = d.constraints  # judged on the closed form's timeline
    standard = design_constraints(d)
    names = {c.name for c in standard}
    d.constraints = standard + [c for c in closed if c.name not in names]
    # only the limits on time and altitude read the timeline: the rest judge as before
    failed = [c for c in standard if c.name in LIMIT_CONSTRAINTS and not c.met]
    if failed:
        before = {c.name: c.met for c in closed}
        for c in failed:
            if before.get(c.name, False):
                d.diagnosis.append(f"{c.description}: the fills lengthen the stages past "
                                   f"the limit (the closed form's step openings met it)")
    d.notes.append("stage durations and cutter times from the inflation: each stage flies "
                   "its fill, then its steady drag area to its disreef q; times from line "
                   "stretch (cutter clock), altitudes from deployment")


def _timeline_shift(d, loads) -> dict:
    """How much later [s] and lower [ft] the fills take design ``d`` than its closed form."""
    t = np.cumsum([s.duration for s in loads.stages])
    z = loads.deployment_altitude_loss + np.cumsum([s.altitude_loss for s in loads.stages])
    delays, start = [], 0.0
    for n in range(d.operating_stages):
        if n == d.operating_stages - 1 or d.parachute[n + 1] != d.parachute[n]:
            start = float(t[n])
        else:
            delays.append(float(t[n]) - start)
    return {"time": float(t[-1]) - d.total_time, "altitude": float(z[-1]) - d.altitude_loss,
            "cutter": (max(delays) if delays else 0.0) - d.cutter_time}


def _shifted_limits(problem, trial, shift):
    """``trial`` with the time and altitude limits moved by the fills' delay ``shift``.

    The optimizer judges its constraints on the closed form's timeline; flown with the
    fills the same design takes ``shift`` longer and lower, so its limits there are the
    problem's less that shift (a fixed point with the loads: the shift is the last
    design's).
    """
    if not shift:
        return trial
    p, changes = problem, {}
    for key, what, sign in (("max_time", "time", -1.0), ("max_cutter_time", "cutter", -1.0),
                            ("max_altitude_loss", "altitude", -1.0),
                            ("final_altitude", "altitude", 1.0)):
        limit = getattr(p, key)
        if limit is not None and math.isfinite(shift[what]):
            changes[key] = limit + sign * shift[what]
    return trial.with_values(**changes) if changes else trial


class _FillsWeighting:
    """The weighted objective w_t t_N / t_ref + w_z z_N / z_ref on the timeline of the fills.

    The optimizer ranks designs on the closed form's timeline, with t_ref and z_ref its
    baseline's closed-form t_N and z_N. Flown with the fills every design takes longer
    and falls further (by the shift the limits are moved by, a fixed point with the
    loads), and the baseline too. Solving with the weights scaled by (closed-form
    reference / reference on the fills' timeline) makes the optimizer's objective the
    weighted objective of the fills' timeline, less a constant of the last shift: so
    the optimizer ranks designs as they fly.
    """

    def __init__(self, weights):
        self.weights = tuple(float(w) for w in weights)
        self.scale = (1.0, 1.0)
        self.references = None  #: (t_ref [s], z_ref [ft]) on the fills' timeline

    def for_solve(self):
        """The weights to give the optimizer."""
        return tuple(w * k for w, k in zip(self.weights, self.scale))

    def update(self, baseline, model):
        """References of the baseline ``baseline`` (a closed-form Design) flown with its
        inflations, and the scale of the weights from them."""
        from recopt.optimizer.result import baseline_refs

        shift = _timeline_shift(baseline, opening_loads(baseline, model))
        closed = baseline_refs(baseline)
        flown = [v if math.isfinite(v) and v > 0.0 else c for v, c in zip(
            (baseline.total_time + shift["time"], baseline.altitude_loss + shift["altitude"]),
            closed)]
        self.references = tuple(flown)
        self.scale = (closed[0] / flown[0], closed[1] / flown[1])

    def value(self, design):
        """The weighted objective of ``design`` on the timeline of its fills [-]."""
        (w_t, w_z), (t_ref, z_ref) = self.weights, self.references
        return w_t * design.total_time / t_ref + w_z * design.altitude_loss / z_ref


def computed_optimum(problem, run, max_iterations=MAX_ITERATIONS, tolerance=TOLERANCE,
                     weights=None):
    """An optimizer's result sized on its own computed opening loads.

    Parameters
    ----------
    problem : Problem
        With ``computed_shock_factor``.
    run : callable
        ``run(problem_with_given_xs, final, weights) -> result`` with ``success`` and
        ``design`` (``final`` True for the last solve, which runs the optimizer's own
        checks; ``weights`` those of the weighted objective, None for another).
    max_iterations : int
    tolerance : float
        As for :func:`fixed_point`.
    weights : (float, float), optional
        (w_t, w_z) of the weighted objective (None for another objective): its t_ref and
        z_ref are then the baseline's t_N and z_N on the timeline of its fills, and the
        optimizer ranks designs on that timeline (:class:`_FillsWeighting`).

    Returns
    -------
    result
        The last solve, its design carrying the loads (``design.inflation``) and the
        iteration's convergence; a failed solve ends the iteration and is returned as
        it is, with a note.
    """
    model = problem.inflation or InflationModel()
    last = {}
    shift = {}  # the fills' delay of the last design: its limits' offsets for the next solve
    weighting = None if weights is None else _FillsWeighting(weights)

    def solve(trial, final):
        return run(trial, final, None if weighting is None else weighting.for_solve())

    def evaluate(state, slopes=False, settling=False):
        # the optimizer's last solve (its checks) runs once, after the iteration
        trial = _shifted_limits(problem, state.trial(), shift)
        res = solve(trial, False)
        if not res.success or res.design is None:
            return None
        last["trial"] = trial
        loads = opening_loads(res.design, model)
        shift.update(_timeline_shift(res.design, loads))
        if weighting is not None and res.baseline is not None:
            weighting.update(res.baseline, model)
        step = _Step.of(res, loads)
        if slopes:
            step.slopes = shock_factor_slopes(res.design, step.shock_factors, model).tolist()
        return step

    _, _, it, converged, change = _iterate(problem, evaluate, max_iterations, tolerance)
    trial = last.get("trial", problem.with_values(shock_factor=problem.inflation_guess(),
                                                  computed_shock_factor=False, inflation=None))
    res = solve(trial, True)
    if res.design is not None:
        # judged on the problem's own limits, on the timeline of the fills (attach)
        res.design.problem = res.design.problem.with_values(
            **{k: getattr(problem, k) for k in ("max_time", "max_cutter_time",
                                               "max_altitude_loss", "final_altitude")})
    if res.design is None or not res.success:
        res.message = (f"{res.message} (computed opening loads: the optimizer failed at "
                       f"iteration {it} of the computed-load iteration)")
        return res
    loads = opening_loads(res.design, model)
    loads.iterations, loads.converged, loads.change = it, converged, change
    attach(res.design, loads, problem)
    _value_on_fills(res, weighting)
    if not res.design.feasible:
        res.success = False
        res.status = "infeasible"
        res.message = (f"{res.message}; with the fills flown the design no longer meets: "
                       + "; ".join(str(v) for v in res.design.violations))
    if not converged:
        res.success = False
        res.status = "not_converged"
        res.message = (f"{res.message}; the computed-load iteration did not settle in {it} "
                       f"iterations (last relative change of X_S "
                       f"{change_text(loads, '.2e')})")
    return res


def _value_on_fills(res, weighting):
    """The objective value of ``res`` on the timeline of its design's fills.

    The optimizer ranked designs on the closed form's timeline, moved by the fills'
    delays of the last design (the limits) and with the references of the baseline's
    fills (the weights), every stage sized with the computed X_S of the last design:
    delays and loads that change with the design are not seen by the ranking. So the
    value is the design's own on the fills' timeline, optimal (and certified, where the
    optimizer's check certifies) among designs that keep these delays and X_S only; the
    message and ``check["scope"]`` say so. The weighted value takes the references of
    the baseline's fills, on which the baseline scores w_t + w_z.
    """
    from recopt.optimizer.constants import OBJECTIVE_KINDS, OBJECTIVES
    from recopt.units import Message, Quantity

    d = res.design
    ranked = res.value  # the solve's own: the closed form's timeline, delays and X_S held
    if res.objective in ("altitude", "time", "cutter_time"):
        res.value = {"altitude": d.altitude_loss, "time": d.total_time,
                     "cutter_time": d.cutter_time}[res.objective]
    elif res.objective == "weighted" and weighting is not None \
            and weighting.references is not None:
        res.value = weighting.value(d)
        res.baseline_value = sum(weighting.weights)
    else:
        return
    if res.check:
        res.check["scope"] = ("the closed form with this design's fill delays and computed "
                              "X_S per stage held, not the timeline of the fills")
    if res.success:
        kind = OBJECTIVE_KINDS[res.objective]
        there = ", where its value is {ranked:.6g~}" if res.objective != "weighted" else ""
        res.message = Message(
            "optimal {objective}: {value:.6g~} on the timeline of the fills, among designs "
            "that keep this design's fill delays and computed X_S per stage (the solves rank "
            "the closed form with both held" + there + ", and a certificate is of that "
            "ranking; that no design with other delays and loads does better is not "
            "certified)", objective=OBJECTIVES[res.objective], value=Quantity(res.value, kind),
            ranked=Quantity(ranked, kind))
