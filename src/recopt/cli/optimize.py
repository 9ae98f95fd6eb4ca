"""``recopt optimize``: optimal per-stage alphas (drag areas, q0) beside the report's design.

Imports nothing heavy at module level (CasADi is loaded by :mod:`recopt.optimizer` when
a problem is solved), so ``recopt --help`` stays quick.
"""

from __future__ import annotations

import math

from recopt.cli.common import (
    EXIT_INFEASIBLE,
    EXIT_OK,
    add_problem_arguments,
    emit,
    json_text,
    load_from_args,
)
from recopt.cli.options import add_max_stages, add_progress, refuse_trajectory_options
from recopt.optimizer import DEFAULT_TIME_LIMIT, OBJECTIVE_KINDS, OBJECTIVES  # no casadi
from recopt.optimizer.sensitivity import limit_load_slope, slope_in, slope_text  # no casadi
from recopt.output import defaults_to_dict, render_defaults
from recopt.procedure.stage_count import stages_text
from recopt.units import Message, Quantity, convert, text

__all__ = ["add_parser", "run", "render_result", "render_stages_table"]

_OBJECTIVE_CHOICES = tuple(OBJECTIVES)


def add_parser(subparsers) -> None:
    """Register the ``optimize`` subcommand."""
    p = subparsers.add_parser(
        "optimize",
        help="optimal per-stage alphas (and drag areas, q0) by CasADi + IPOPT, beside the "
             "report's equal-alpha design",
        description=(
            "Answer the report's Recommendation 4 (Sec. V): the per-stage alpha values (and "
            "optionally drag areas [ft^2] and the deployment q0 [psf]) that minimize the "
            "altitude loss z_N [ft], the total time t_N [s], the reefing cutter time [s] or a "
            "weighted sum, or maximize q0, subject to every constraint of the problem file "
            "(opening load <= DLL, q_F, DAR within each parachute stage, cutter time, total "
            "time, altitude, existing final canopy). The closed form of Sections II-III and "
            "the Appendix is the model; the equal-alpha design is the initial guess and the "
            "baseline; the optimum is re-evaluated constraint by constraint and checked "
            "globally (a convex program or dynamic programming where they apply, else "
            "multi-start: evidence, not a certificate). Exit code 0: converged "
            "feasible optimum; 1: infeasible or not converged (with a diagnosis); 2: bad "
            "input."),
    )
    add_problem_arguments(p)
    p.add_argument("--objective", default="altitude", choices=_OBJECTIVE_CHOICES,
                   help="altitude: minimize z_N [ft]; time: minimize t_N [s]; cutter_time: "
                        "minimize the longest reefing cutter delay [s]; q0: maximize the "
                        "deployment q0 [psf] meeting every constraint (the envelope question "
                        "of Sec. IV.A); weighted: minimize WT t_N/t_ref + WZ z_N/z_ref with "
                        "t_ref, z_ref the equal-alpha baseline's (default altitude)")
    p.add_argument("--free", default="alpha", metavar="alpha,drag_area,q0",
                   help="decision variables: alpha (always), drag_area (each stage's drag "
                        "area, at most the load-limited one; the existing final canopy stays "
                        "fixed), q0 (always for --objective q0); default alpha. With --model "
                        "trajectory: drag_area, cutter_time (each reefing cutter's delay) and "
                        "q0; default drag_area,cutter_time")
    p.add_argument("--stages", default=None, metavar="N|auto",
                   help="operating stages N, or 'auto': every N from the fewest that reach "
                        "q_F up to max_operating_stages (or 10), with the ideal N -> infinity "
                        "row (default: [design] operating_stages, else the sum of [design] "
                        "stages_per_parachute, else max_operating_stages for q0, else the "
                        "fewest)")
    add_max_stages(p, only="--stages auto")
    p.add_argument("--weights", default=None, metavar="WT,WZ",
                   help="weights of --objective weighted (default 1,1)")
    p.add_argument("--final-canopy", choices=("auto", "yes", "no"), default="auto",
                   help="last stage = the existing final canopy final_drag_area [ft^2]: "
                        "auto (if the problem has one), yes, no (load-limited last stage)")
    p.add_argument("--solver", choices=("auto", "ipopt", "fatrop"), default="auto",
                   help="NLP solver: fatrop (multiple shooting; every structure but "
                        "--free drag_area, which, like a FATROP failure, falls back "
                        "to IPOPT), ipopt (IPOPT with MUMPS, every structure), or auto "
                        "(the default: FATROP where it applies, else IPOPT)")
    p.add_argument("--time-limit", type=float, default=DEFAULT_TIME_LIMIT, metavar="SECONDS",
                   help="wall-time limit of each optimization [s] (default "
                        f"{DEFAULT_TIME_LIMIT:g}): a solve stopped there is not_converged "
                        "(exit 1) and says so; the global check and diagnosis are skipped "
                        "once it has passed")
    p.add_argument("--check", choices=("auto", "full", "none"), default="auto",
                   help="global check of the optimum: auto (the default: the cheapest "
                        "method that decides, the duality gap of the optimum in the "
                        "convex coordinates where the problem is convex), full (every "
                        "method that applies, the convex program and the DP as "
                        "independent checks), none (certified is then null)")
    add_progress(p, what="progress bar over N", only="--stages auto")
    p.add_argument("--no-check", action="store_true",
                   help="the same as --check none")
    from recopt.cli.trajopt import add_arguments

    add_arguments(p)
    from recopt.cli.montecarlo import add_robust_arguments

    add_robust_arguments(p)
    p.set_defaults(func=run)


def _parse_weights(text):
    from recopt.problem import ProblemError

    if text is None:
        return None
    try:
        parts = [float(x) for x in text.split(",")]
    except ValueError:
        raise ProblemError("--weights", text, "two numbers WT,WZ, e.g. 1,1") from None
    if len(parts) != 2:
        raise ProblemError("--weights", text, "two numbers WT,WZ, e.g. 1,1")
    return tuple(parts)


def _parse_stages(text):
    from recopt.problem import ProblemError

    if text is None or text == "auto":
        return text
    try:
        n = int(text)
        if n < 1:
            raise ValueError
    except ValueError:
        raise ProblemError("--stages", text, "a whole number >= 1, or 'auto'") from None
    return n


def run(args) -> int:
    """Run ``recopt optimize``; returns the exit code."""
    problem = load_from_args(args)
    _refuse_unused(args)
    if args.model == "trajectory":
        return _run_trajectory_model(args, problem)
    stages = _parse_stages(args.stages)
    kw = _solve_options(args)
    refuse_trajectory_options(args)  # the robust search's closed form would ignore them too
    if args.robust is not None:
        from recopt.cli.montecarlo import run_robust

        return run_robust(args, problem, kw)
    if stages == "auto":
        return _run_stages_auto(args, problem, kw)
    return _run_one(args, problem, stages, kw)


def _refuse_unused(args) -> None:
    """ProblemError for a flag that the other flags given make meaningless."""
    from recopt.problem import ProblemError

    if args.weights is not None and args.objective != "weighted":
        # they weigh nothing else: the optimum would be the other objective's, unweighted
        raise ProblemError("--weights", args.weights, "only with --objective weighted")
    if args.no_check and args.check not in ("auto", "none"):
        # two answers to one question: either one would silently override the other
        raise ProblemError("--check", args.check, "not with --no-check (the same as "
                           "--check none)")
    if args.max_stages is not None and args.stages != "auto":
        # it sets the largest N of --stages auto only: alone it would be ignored
        raise ProblemError("--max-stages", args.max_stages, "only with --stages auto")
    if args.progress and args.stages != "auto":
        # the bar counts the N of --stages auto: one N shows none
        raise ProblemError("--progress", "(given)", "only with --stages auto")
    if args.robust is None:
        # they set up the robust search's Monte Carlo: without --robust they would be ignored
        for flag, value, unset in (("--dispersions", args.dispersions, None),
                                   ("--robust-samples", args.robust_samples, None),
                                   ("--seed", args.seed, 0)):
            if value != unset:
                raise ProblemError(flag, value, "only with --robust P")


def _run_trajectory_model(args, problem) -> int:
    """``--model trajectory``: the trajectory optimum, or its robust search."""
    if args.robust is not None:
        from recopt.cli.montecarlo import run_robust

        return run_robust(args, problem, {})
    from recopt.cli.trajopt import run_trajectory

    return run_trajectory(args, problem)


def _solve_options(args) -> dict:
    """The keyword arguments of :func:`recopt.optimizer.optimize` that the flags set."""
    return dict(weights=_parse_weights(args.weights),
                solver=None if args.solver == "auto" else args.solver,
                final_canopy={"auto": None, "yes": True, "no": False}[args.final_canopy],
                check="none" if args.no_check else args.check, time_limit=args.time_limit)


def _run_one(args, problem, stages, kw: dict) -> int:
    """The optimum at one N, beside the baseline, as text or JSON."""
    from recopt.optimizer import optimize

    result = optimize(problem, args.objective, args.free, stages=stages, diagnose=True, **kw)
    alternative = _without_canopy(args, problem, result, kw)
    slope = limit_load_slope(problem, result, **kw)
    if args.json:
        out = result.to_dict(args.units)
        out["defaults"] = defaults_to_dict(problem, args.units)
        out["design_limit_load_slope"] = slope_in(slope, args.units)
        if alternative is not None:
            out["without_final_canopy"] = _without_canopy_dict(alternative, args.units)
        emit(json_text(out, indent=2))
    else:
        out = render_result(result, args.units, slope)
        if alternative is not None:
            out += "\n\nwithout the existing final canopy (last stage load-limited): " + \
                _without_canopy_text(alternative, args.units)
        emit(out)
    _warn_mach(result, args.units)
    return EXIT_OK if result.success else EXIT_INFEASIBLE


def _warn_mach(result, units) -> None:
    """``recopt design``'s Mach warning on stderr, of the optimum: a free q0 can move the
    deployment past Mach 0.8 where the file's own q0 was below it."""
    if not result.success or result.design is None:
        return
    import sys

    from recopt.output.cautions import mach_warning

    warning = mach_warning(result.design, units)
    if warning is not None:
        sys.stderr.write(f"recopt: warning: the optimum: {warning}\n")


def _without_canopy(args, problem, result, kw: dict):
    """The largest q0 without the problem's existing final canopy, when the largest q0 with
    it is asked and ``--final-canopy`` leaves the choice open; else None.

    The envelope question with and without the existing canopy (Sec. IV.A: "if
    possible"): the second answer is what keeping the canopy costs in q0.
    """
    if args.objective != "q0" or problem.final_drag_area is None or \
            kw["final_canopy"] is not None:
        return None
    from recopt.optimizer import optimize

    return optimize(problem, "q0", args.free, stages=result.stages, diagnose=False,
                    **dict(kw, final_canopy=False, check=False))


def _run_stages_auto(args, problem, kw: dict) -> int:
    """``--stages auto``: the optimum at every N up to ``--max-stages``, as one table."""
    from recopt.optimizer import ideal_row, optimize_stages

    results = optimize_stages(problem, args.objective, args.free, args.max_stages,
                              progress=args.progress, **kw)
    ideal = ideal_row(problem)
    ok = any(r.success for r in results)
    if args.json:
        from recopt.units import to_si

        conv = (lambda v, k: float(to_si(v, k))) if args.units == "si" else \
            (lambda v, k: v)
        emit(json_text({
            "problem": problem.name, "source": problem.source, "units": args.units,
            "defaults": defaults_to_dict(problem, args.units),
            "objective": args.objective,
            "status": "optimal" if ok else "infeasible",
            "rows": [r.to_dict(args.units) for r in results],
            "ideal": {"total_time": conv(ideal["total_time"], "time"),
                      "altitude_loss": conv(ideal["altitude_loss"], "length")},
        }, indent=2))
    else:
        emit(render_stages_table(problem, results, ideal, args.objective, args.units))
    return EXIT_OK if ok else EXIT_INFEASIBLE


def _without_canopy_dict(a, units: str) -> dict:
    """The ``without_final_canopy`` JSON entry: the largest q0 without the existing canopy."""
    return {"status": a.status,
            "q0": convert(a.value, "pressure", units) if a.success else None,
            "drag_area": [convert(x, "area", units) for x in a.x["drag_area"]],
            "alpha": a.x["alpha"]}


def _without_canopy_text(a, units: str) -> str:
    """The largest q0 without the existing canopy, or why there is none, as one line."""
    if not a.success:
        return f"{a.status}: {text(a.message, units)}"
    return Message("q0 = {q0:.2f}, last drag area {area:.2f}, alphas {alphas}",
                   q0=Quantity(a.value, "pressure"),
                   area=Quantity(a.x["drag_area"][-1], "area"),
                   alphas=", ".join(f"{x:.4f}" for x in a.x["alpha"])).render(units)


# ---------------------------------------------------------------------------
# Text output
# ---------------------------------------------------------------------------


def _pct(v):
    from recopt.util.finite import signed_percent

    return signed_percent(v)


def _summary(d, units):
    from recopt.output import convert_optional as conv
    from recopt.output.text import cutter_delays_line
    from recopt.units import label
    from recopt.util.finite import say

    delays = cutter_delays_line(d)
    out = [delays] if delays else []
    out.append(f"total time t_N = {say(d.total_time, '.2f', 's')}   altitude loss z_N = "
               f"{say(conv(d.altitude_loss, 'length', units), ',.0f', label('length', units))}"
               f"   final q = "
               f"{say(conv(d.final_q, 'pressure', units), ',.2f', label('pressure', units))}"
               f"   feasible: {'yes' if d.feasible else 'no'}")
    return out


def render_result(r, units: str = "report", slope=None) -> str:
    """The text ``recopt optimize`` prints for one N (``slope``: of
    :func:`recopt.optimizer.sensitivity.limit_load_slope`, a line when given)."""
    from recopt.optimizer import OBJECTIVES
    from recopt.output import convert_optional as conv
    from recopt.output import render_stage_rows
    from recopt.units import label

    d, b, p = r.design, r.baseline, r.design.problem
    qu = label("pressure", units)
    lines = [f"recopt optimize: {p.name}" + (f"  ({p.source})" if p.source else ""),
             *render_defaults(p, units), *_procedure_choices(p, r.free, units), ""]
    lines.append(f"objective: {text(OBJECTIVES[r.objective], units)}")
    lines.append(f"free: {', '.join(r.free)}   N = {stages_text(d.operating_stages)}, "
                 f"M = {d.parachute_stages} parachute stage(s) (N_m = "
                 f"{', '.join(map(str, d.stages_per_parachute))})   solver: {r.solver} "
                 f"({r.iterations} iterations, {r.solve_time * 1e3:.2f} ms)")
    lines.append(f"status: {r.status.upper()}: {text(r.message, units)}")
    lines += _lowest_q0_note(r, units)
    from recopt.output.inflation import render_inflation

    lines += render_inflation(d, units)
    lines.append("")
    shown = [(f"baseline ({b.method})", b)]
    if d is b:  # no solver point (the closed form's proof, a solver error): the baseline
        lines += ["optimal design: none (no point of a solver to show)", ""]
    elif r.success or r.limit_only:
        shown.insert(0, ("optimal design", d))
    else:  # a solver's point that is no optimum: the gain line says so too
        shown.insert(0, ("the point where the solver stopped (not a design to fly)", d))
    for title, x in shown:
        lines.append(f"{title}: q0 = {conv(x.q0, 'pressure', units):,.2f} {qu}")
        lines.append(render_stage_rows(x.rows(), units))
        lines += _summary(x, units)
        lines.append("")
    lines.append(_gain_line(r))
    ir = r.ideal_ratio
    if d is not b:
        t, z = (ir.get(k, math.nan) for k in ("total_time", "altitude_loss"))
        lines.append("ratio to the ideal N -> infinity limit (Sec. IV.B, at this q0): "
                     + (f"t_N / t_min = {t:.4f}, z_N / z_min = {z:.4f}"
                        if math.isfinite(t) and math.isfinite(z) else
                        "none (" + ("no limit: load-limited stages do not decelerate at "
                                    "q_F" if math.isinf(d.ideal_time) else "the limit is 0")
                        + ")"))
    if r.active:
        lines += ["", _active_table(r, units)]
    if slope is not None:
        if not r.active:
            lines.append("")
        lines.append(slope_text(slope, units))
    lines.append("")
    lines.append(f"certified global optimum: {_certificate(r, units)}")
    if not r.success:
        lines += _failure_lines(r, units)
    own = [] if d is b else d.notes
    if own or b.notes:
        lines.append("")
        lines.append("notes:")
        lines += [f"  - {text(x, units)}" for x in own]
        lines += [f"  - baseline: {text(x, units)}" for x in b.notes]
    return "\n".join(lines)


#: what each objective that q0 = q_F trivially minimizes is called in the note
_LEAST = {"altitude": "altitude loss", "time": "total time",
          "weighted": "weighted time and altitude loss"}
#: an optimum's q0 within this relative distance of q_F is at that bound: an interior
#: point ends a little inside its bounds (the low-g altitude optimum 1.3e-7 above q_F)
_AT_BOUND_RTOL = 1e-6


def _lowest_q0_note(r, units) -> list:
    """The note of an optimum with q0 free that sits at its lowest q0, q_F (none else):
    deploying at the final q leaves nothing to slow, so the objective picks it."""
    p = r.design.problem
    if "q0" not in r.free or r.objective not in _LEAST or not r.success \
            or not r.design.q0 <= p.final_q * (1.0 + _AT_BOUND_RTOL):
        return []
    least = _LEAST[r.objective]
    return [text(Message(
        "note: with q0 free the least " + least + " is at the lowest q0 allowed, q_F = "
        "{q:,.2f} (a system deployed at its final q has nothing left to slow), so the "
        "objective picks it; leave q0 out of --free to design at the file's q0, or ask "
        "--objective q0 for the largest q0 the limits allow", q=Quantity(p.final_q,
                                                                        "pressure")), units)]


def _gain_line(r) -> str:
    """The optimum's gain over the baseline, or why there is none."""
    if r.design is r.baseline:
        return "gain over the baseline: - (no solver point)"
    if not (r.success or r.limit_only):
        return ("gain over the baseline: - (no feasible optimum; the table above is "
                "where the solver stopped)")
    g, b = r.gain, r.baseline
    return (f"gain over the baseline: altitude loss {_pct(g.get('altitude_loss'))}, "
            f"total time {_pct(g.get('total_time'))}, q0 {_pct(g.get('q0'))} "
            "(positive = better)"
            + ("" if b.feasible else "; the baseline itself is infeasible ("
               + "; ".join(c.description for c in b.constraints if not c.met)
               + ")"))


def _active_table(r, units) -> str:
    """The active constraints with their multipliers and what relaxing each is worth."""
    from recopt.output import format_table

    rows = []
    for a in r.active_in(units):
        cost = "-" if a["cost"] is None else f"{a['cost']:+.6g} {a['cost_unit']}"
        rows.append([a["description"], f"{a['multiplier']:.6g}", cost])
    return ("active constraints (cost = d objective / d (this row's bound alone), envelope "
            "theorem):\n"
            + format_table(["constraint", "multiplier", "cost"], rows, ["l", "r", "l"]))


def _procedure_choices(p, free, units: str) -> list:
    """A line naming the file's ``[design]`` choices that only ``recopt design`` reads.

    The optimizer chooses its ``free`` variables itself (the alphas, and the drag areas or
    q0 where they are free), else at the file's q0: a file whose ``[design]`` backs q0 off
    (``deployment_q``) or fixes alphas designs another system under ``recopt design`` than
    the one optimized here, and the reader must not take one for the other.
    """
    opt = p.design
    given = [(k, v) for k, v, default in (
        ("alpha", opt.alpha, None), ("last_alpha", opt.last_alpha, None),
        ("deployment_q", opt.deployment_q, "given"),
        ("drag_areas", opt.drag_areas if isinstance(opt.drag_areas, str) else "load", "load"))
        if v != default]
    if not given:
        return []
    items = ", ".join(f"{k} = " + (f'"{v}"' if isinstance(v, str) else
                                   f"[{', '.join(f'{x:g}' for x in v)}]"
                                   if isinstance(v, tuple) else f"{v:g}")
                      for k, v in given)
    names = [name for var, name in (("alpha", "the alphas"), ("drag_area", "the drag areas"),
                                    ("q0", "q0")) if var in free]
    chosen = " and ".join([", ".join(names[:-1]), names[-1]] if len(names) > 1 else names)
    if "q0" in free:
        where = "itself"
    else:
        where = "at the given q0 = " + text(
            Message("{q:,.2f}", q=Quantity(p.deployment_q, "pressure")), units)
    return [f"[design] {items}: the report procedure's choices, read by `recopt design` "
            f"only; optimize chooses {chosen} {where}"]


def _failure_lines(r, units) -> list:
    """For an optimum not found: the violations at the returned point and the diagnosis."""
    lines = []
    viol = r.design.violations
    if viol:
        where = "by the baseline" if r.design is r.baseline else "at the returned point"
        lines.append(f"violated {where} ({len(viol)}):")
        lines += [f"  - {text(v, units)}" for v in viol]
    if r.diagnosis:
        lines.append("diagnosis and nearest feasible relaxations:")
        lines += [f"  - {text(x, units)}" for x in r.diagnosis]
    return lines


def _certificate(r, units) -> str:
    """The verdict of the global check, with its method and what it found."""
    if r.certified is None:
        if not r.check:
            return "not checked"
        if r.check.get("name") == "multistart":
            return (f"not certified ({text(r.check.get('message'), units)}; "
                    f"{r.check.get('method')})")
        return f"no check applies ({r.check.get('method')})"
    cert = ("yes" if r.certified else "NO") + f" ({r.check.get('method')}"
    if "message" in r.check:
        cert += f": {text(r.check['message'], units)}"
    elif r.check.get("value") is not None:
        best = Message("{v:.8g}", v=Quantity(r.check["value"], OBJECTIVE_KINDS[r.objective]))
        cert += f": best {best.render(units)}, rtol {r.check['rtol']:g}"
    return cert + ")"


def _certified_cell(r) -> str:
    if r.certified:
        return f"yes ({r.certified_by})"
    if r.certified is False:
        return "NO"
    return "ms" if r.check.get("name") == "multistart" and r.check.get("value") is not None \
        else "-"


def _stages_row(r, envelope, units) -> list:
    """One row of the ``--stages auto`` table: the optimum at N beside its baseline."""
    from recopt.output import convert_optional as conv

    d, b = r.design, r.baseline
    shown = r.success or r.limit_only  # else the numbers are where the solver stopped
    status = "above limit" if r.limit_only else r.status
    row = [str(d.operating_stages), str(d.parachute_stages),
           f"{conv(d.q0, 'pressure', units):,.1f}" if shown else "-",
           f"{d.total_time:.2f}" if shown else "-",
           f"{conv(d.altitude_loss, 'length', units):,.0f}" if shown else "-"]
    if envelope:
        row += [f"{conv(b.q0, 'pressure', units):,.1f}" if b.feasible else "-",
                _pct(r.gain.get("q0")) if shown and b.feasible else "-"]
    else:
        # a baseline whose stages never reach q_F has no time or altitude loss to show
        row += [f"{b.total_time:.2f}" if math.isfinite(b.total_time) else "unbounded",
                f"{conv(b.altitude_loss, 'length', units):,.0f}"
                if math.isfinite(b.altitude_loss) else "unbounded",
                _pct(r.gain.get("total_time")) if shown else "-",
                _pct(r.gain.get("altitude_loss")) if shown else "-"]
    return row + [_ratio_cell(r.ideal_ratio["total_time"]) if shown else "-",
                  _ratio_cell(r.ideal_ratio["altitude_loss"]) if shown else "-",
                  status, _certified_cell(r)]


def _ratio_cell(ratio) -> str:
    """A ratio to the ideal limit, or "none" where the design's own ideal limit is 0 or
    unbounded (computed loads below X_S = 1, stages that do not decelerate at q_F), as the
    one-N text says "none (...)"."""
    return f"{ratio:.3f}" if ratio is not None and math.isfinite(ratio) else "none"


def render_stages_table(problem, results, ideal, objective, units="report") -> str:
    """The table over N of ``--stages auto`` (the report's low-g table, optimal)."""
    from recopt.optimizer import OBJECTIVES
    from recopt.output import convert_optional as conv
    from recopt.output import format_table
    from recopt.units import label

    lu, pu = label("length", units), label("pressure", units)
    envelope = objective == "q0"
    head = ["N", "M", "q0 [" + pu + "]", "t_F [s]", "z_F [" + lu + "]"]
    head += (["base q0 [" + pu + "]", "gain q0"] if envelope else
             ["base t_F [s]", "base z_F [" + lu + "]", "gain t", "gain z"])
    head += ["t/t_min", "z/z_min", "status", "certified"]
    body = [_stages_row(r, envelope, units) for r in results]
    t_min, z_min = ideal["total_time"], ideal["altitude_loss"]
    reached = math.isfinite(t_min) and math.isfinite(z_min)
    if not envelope and reached:
        # the ideal limit at the given q0 (Sec. IV.B); none where load-limited stages do
        # not decelerate at q_F
        body.append(["inf", "-", f"{conv(problem.deployment_q, 'pressure', units):,.1f}",
                     f"{t_min:.2f}", f"{conv(z_min, 'length', units):,.0f}", "-", "-", "-",
                     "-", "1.000", "1.000", "ideal", "-"])
    lines = [f"recopt optimize --stages auto: {problem.name}"
             + (f"  ({problem.source})" if problem.source else ""),
             *render_defaults(problem, units), "",
             f"objective: {text(OBJECTIVES[objective], units)}", "",
             format_table(head, body), "",
             "t_F, z_F: the optimal design for each N; base: the report's equal-alpha design "
             "(Eq. 19; for q0 at its largest feasible q0) with the same N and parachute "
             "assignment; gain: percent improvement (positive = better);",
             "t/t_min, z/z_min: ratio to the ideal N -> infinity limit at the design's q0 "
             "(Sec. IV.B), none where the design's own ideal limit is 0 or unbounded; "
             "'above limit': the best reachable value misses the limit on the "
             "objective itself; '-': no feasible point (see below);",
             "inf: the ideal limit (constant force DLL/X_S - W_T);" if reached or envelope
             else "inf: no ideal limit row: load-limited stages do not decelerate at q_F;",
             "certified: yes (kkt | bound | convex | dp) = the duality gap, an exact bound "
             "or an independent global method certifies it; NO = a "
             "check found a better point or disagrees; ms = multi-start agreement only "
             "(evidence, not a certificate); '-' = not checked."]
    bad = [r for r in results if not r.success]
    if bad:
        lines.append("")
        lines.append("why not feasible:")
        for r in bad:
            v = r.design.violations
            lines.append(f"  N = {r.stages}: " + ("; ".join(text(x, units) for x in v) if v
                                                  else text(r.message, units)))
    alphas = [f"  N = {r.stages}: " + ", ".join(f"{a:.4f}" for a in r.x["alpha"])
              for r in results if r.success or r.limit_only]
    lines += ["", "optimal alphas:"] + alphas
    return "\n".join(lines)
