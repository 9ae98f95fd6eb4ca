"""``recopt optimize --model trajectory``: optimal reefing hardware on the simulated flight.

Imports nothing heavy at module level (CasADi and scipy are loaded by
:mod:`recopt.trajopt` when a problem is solved).
"""

from __future__ import annotations

import math

from recopt.cli.common import EXIT_INFEASIBLE, EXIT_OK, emit, json_text
from recopt.cli.options import add_atmosphere, add_dive_angle, add_fill, add_model

__all__ = ["add_arguments", "run_trajectory", "render_trajectory"]


def add_arguments(p) -> None:
    """The trajectory model's options of ``recopt optimize``."""
    add_model(p, help="closed-form: the report's vertical, constant-density, step-drag "
                      "model (the default); trajectory: the simulated planar flight "
                      "(dive angle, atmosphere), hardware (drag areas, cutter delays, q0) "
                      "as the decisions, every design re-flown by the simulator")
    only = "--model trajectory"
    add_dive_angle(p, only=only)
    add_atmosphere(p, only=only)
    add_fill(p, only=only, note="; every stage's drag area grows over its fill, the load is "
                                "X_S times the peak of q (C_D S)(t) (default: the file's "
                                "[inflation], else step drag)")
    # the values of recopt.trajopt.constants.STRUCTURE_SEARCHES, written here: importing
    # the package loads its solver modules
    p.add_argument("--structures", choices=("local", "all"), default="local",
                   help=f"with {only}: how each stage's structure is chosen with a fill (its "
                        "fill completes, or its cutter fires mid-fill): 'local', the "
                        "multipliers' rule from complete fills (the default); 'all', every "
                        "structure of the answer's N solved from there and the best "
                        "re-flown one answered (2^N solves, so a bounded N)")


def run_trajectory(args, problem) -> int:
    """Solve and print one trajectory optimization; returns the exit code."""
    from recopt.trajopt import optimize_trajectory

    free = None if args.free == "alpha" else args.free
    stages = _stages(args)
    canopy = {"auto": None, "yes": True, "no": False}[args.final_canopy]
    result = optimize_trajectory(problem, args.objective, free, stages,
                                 dive_angle=args.dive_angle, atmosphere=args.atmosphere,
                                 fill_constant=args.fill_constant,
                                 fill_exponent=args.fill_exponent, final_canopy=canopy,
                                 check=not (args.no_check or args.check == "none"),
                                 structures=args.structures)
    if args.json:
        emit(json_text(result.to_dict(args.units), indent=2))
    else:
        emit(render_trajectory(result, args.units))
    _warn_mach(result, args.units)
    return EXIT_OK if result.success else EXIT_INFEASIBLE


def _warn_mach(result, units) -> None:
    """``recopt simulate``'s Mach warning on stderr, of the optimum's re-flight: a free q0
    can move the deployment far past Mach 0.8 where the file's own q0 was below it, and
    the closed form's warning of the file's design says nothing of that."""
    if not result.success or result.simulation is None:
        return
    import sys

    from recopt.simulator.inputs import DEFAULT_MACH_WARNING
    from recopt.simulator.samples import mach_warnings
    from recopt.units import text

    for warning in mach_warnings(result.simulation, DEFAULT_MACH_WARNING):
        sys.stderr.write(f"recopt: warning: the optimum's re-flight: {text(warning, units)}\n")


def _stages(args):
    """N of ``--stages`` (None: the default), after refusing the options of the closed-form
    optimizer that the trajectory optimizer does not take (they would be ignored)."""
    from recopt.optimizer import DEFAULT_TIME_LIMIT
    from recopt.problem import ProblemError
    from recopt.procedure import MAX_OPERATING_STAGES

    if args.solver != "auto":
        raise ProblemError("--solver", args.solver, "auto with --model trajectory (IPOPT: "
                           "FATROP refuses the multiple-shooting NLP)")
    if args.time_limit != DEFAULT_TIME_LIMIT:
        raise ProblemError("--time-limit", args.time_limit, "not with --model trajectory, "
                           "whose IPOPT has its own wall-time limit")
    if args.stages is None:
        return None
    if args.stages == "auto":
        raise ProblemError("--stages", "auto", "one N with --model trajectory (a whole number)")
    try:
        n = int(args.stages)
    except ValueError:
        n = 0
    if n < 1:
        raise ProblemError("--stages", args.stages, "a whole number >= 1 with --model "
                           "trajectory")
    if n > MAX_OPERATING_STAGES:
        raise ProblemError("--stages", n, f"at most {MAX_OPERATING_STAGES} operating stages")
    return n


def _fill_text(fill):
    if fill is None:
        return "step drag"
    if fill["model"] == "fill_constant":
        return (f"fill t_f = n D / V with n = {fill['fill_constant']:g}, (t/t_f)^"
                f"{fill['fill_exponent']:g}")
    n = ", ".join(f"{x:g}" for x in fill["fill_constant"])
    return f"[inflation] fill, n = {n} per stage"


def _percent(fraction):
    """A margin in percent, rounded as printed: a met constraint a rounding error short of
    its limit reads +0.0000, not -0.0000 (round gives -0.0, and -0.0 + 0.0 is 0.0)."""
    return round(100.0 * fraction, 4) + 0.0


def _margin(c, units) -> str:
    """A constraint's margin in percent of its limit; in the limit's unit for a limit of 0,
    which has no percent."""
    if c["limit"] == 0.0:
        from recopt.units import label

        gap = math.copysign(abs(c["value"] - c["limit"]), c["margin"])
        return f"{gap:>+9,.6g} {label(c['kind'], units)}"
    return f"{_percent(c['margin']):>+9.4f} %"


def _fmt(v, digits=2):
    # a point where the solver stopped may hold no value, a non-finite one or one that no
    # fixed-point column can show
    from recopt.output.text import fixed

    return fixed(v, digits)


def _area(v) -> str:
    from recopt.output.text import drag_area_text

    return drag_area_text(v)


def _table_title(status: str) -> str:
    """The line above the stage table: what it is when it is no optimum."""
    if status == "optimal":
        return ""
    return "\nthe point where the solver stopped (not a design to fly):"


#: the words every output names a density model by
_DENSITY_MODELS = {"constant": "constant density", "standard": "standard atmosphere"}


def render_trajectory(result, units: str = "report") -> str:
    """The optimum's stage table, the verdict and the re-flight check, as text."""
    from recopt.units import label

    d = result.to_dict(units)
    lp, la, lf, lt, ll = (label(k, units) for k in ("pressure", "area", "force", "time",
                                                       "length"))
    lines = [
        f"{d['problem']}: trajectory optimum, objective {result.objective}, dive angle "
        f"{d['dive_angle']:g} deg, {_DENSITY_MODELS[d['atmosphere']]}, {_fill_text(d['fill'])}",
        f"load model: {d['load_model']}",
        f"status: {d['status']} ({d['message']})",
        f"q0 = {_fmt(d['q0'])} {lp}, total time {_fmt(d['total_time'])} {lt}, altitude loss "
        f"{_fmt(d['altitude_loss'], 0)} {ll}",
        _table_title(d["status"]),
        f"{'stage':>5} {'chute':>5} {'drag area':>10} {'alpha':>7} {'q start':>9} {'q end':>9} "
        f"{'load':>9} {'dt':>7} {'t':>7} {'dz':>8} {'z':>8}",
        f"{'':>5} {'':>5} {la:>10} {'(flown)':>7} {lp:>9} {lp:>9} {lf:>9} {lt:>7} {lt:>7} "
        f"{ll:>8} {ll:>8}",
    ]
    fills = any(s.get("fill_time") is not None for s in d["stages"])
    if fills:  # the fill time, and whether the stage ends before its fill does
        lines[-2] += f" {'t_f':>7}"
        lines[-1] += f" {lt:>7}"
    for k, (s, m) in enumerate(zip(d["stages"], d["parachute"])):
        # a point where the solver stopped may have no flown value: "-", as in _fmt
        lines.append(
            f"{k + 1:>5} {m:>5} {_area(s['drag_area']):>10} {_fmt(s['alpha'], 4):>7} "
            f"{_fmt(s['q_start']):>9} {_fmt(s['q_end']):>9} {_fmt(s['load'], 0):>9} "
            f"{_fmt(s['dt']):>7} {_fmt(s['t']):>7} {_fmt(s['dz'], 0):>8} {_fmt(s['z'], 0):>8}"
            + (f" {_fmt(s.get('fill_time')):>7}" if fills else "")
            + ("  cut mid-fill" if s.get("cut_mid_fill") else ""))
    if any(s.get("cut_mid_fill") for s in d["stages"]):
        lines.append("cut mid-fill: the stage ends (its cutter fires, the last stage reaches "
                     "q_F) before its fill t_f is over; its drag area is the fill's target, "
                     "the next stage fills from the area reached")
    lines += ["", "constraints on the re-flight (value, limit, unit, margin):"]
    for c in d["constraints"]:
        if c["value"] is None or c["margin"] is None:
            lines.append(f"  {c['name']:<38} {c.get('reason', 'no value')}")
            continue
        lines.append(f"  {c['name']:<38} {c['value']:>12,.6g} {c['limit']:>12,.6g} "
                     f"{label(c['kind'], units):<4} {_margin(c, units)}")
    v = d["verification"]
    lines += ["",
              f"re-flight: altitude loss {_fmt(v['altitude_loss'], 1)} {ll}, total time "
              f"{_fmt(v['total_time'], 3)} {lt}, largest violation "
              f"{_fmt(v['max_violation'], 9) if v['max_violation'] is not None else '-'}, "
              f"agreement with the optimizer {v['agreement']:.1e}"
              if v["agreement"] is not None else "re-flight: failed"]
    ini = d["initial"]
    given = ini.get("given") or []
    source = ("closed-form optimum" if not given else "[design] drag_areas and cutter_times"
              if len(given) == 2 else f"[design] {given[0]}, the rest the closed-form optimum's")
    areas = ", ".join(_area(float(a)) for a in ini["drag_areas"])
    # one stage has no cutter: its list is left out, as the closed-form text leaves out
    # the cutter delays line of a design without one
    cutters = (f", cutters {', '.join(f'{t:.2f}' for t in ini['cutter_times'])} {lt}"
               if ini["cutter_times"] else "")
    lines.append(f"initial guess ({source}, flown): q0 = {_fmt(ini['q0'])} {lp}, "
                 f"drag areas {areas} {la}{cutters}")
    if d["check"]:
        c = d["check"]
        lines.append(f"check: {c['message']} ({c['converged']} of {c['starts']} starts from "
                     f"other hardware converged)")
    lines += _searched_lines(result, d, units)
    if d["diagnosis"]:
        lines += ["", "what would have to change:", *(f"  {x}" for x in d["diagnosis"])]
    st = d["solver_stats"]
    lines.append(f"IPOPT: {st['iterations']} iterations, {1000 * st['solve_time']:.1f} ms "
                 f"(build {1000 * st['build_time']:.0f} ms)")
    return "\n".join(lines)


#: the unit kind of each objective's value
_OBJECTIVE_KINDS = {"q0": "pressure", "altitude": "length", "time": "time",
                    "cutter_time": "time"}


def _searched_lines(result, d, units) -> list:
    """The structures ``--structures all`` searched: each one's stages cut mid-fill, status
    and objective, the answer's marked."""
    from recopt.units import label

    searched = (d["structures"] or {}).get("searched")
    if not searched:
        return []
    unit = label(_OBJECTIVE_KINDS[result.objective], units)
    solved = sum(e["status"] != "not_searched" for e in searched)
    lines = ["", f"structures searched (--structures all): {solved} of {len(searched)} "
                 f"solved, objective {result.objective} [{unit}]",
             f"  {'cut mid-fill':<16} {'status':<14} {result.objective:>12}"]
    answer = d["structures"]["cut_mid_fill"] if d["success"] else None
    for e in searched:
        cut = ", ".join(map(str, e["cut_mid_fill"])) or "none"
        lines.append(f"  {cut:<16} {e['status']:<14} {_fmt(e['objective']):>12}"
                     + ("  the answer" if e["cut_mid_fill"] == answer else ""))
    return lines
