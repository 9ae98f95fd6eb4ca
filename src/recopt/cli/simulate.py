"""``recopt simulate``: fly a design as a point mass and compare it with the closed form.

Examples (the report's Recommendations 1 and 3: a dive angle, the standard atmosphere)::

    recopt simulate problems/rpv_class1.toml --compare-dive-angles 90,25 --atmosphere standard
    recopt simulate problems/low_g.toml --compare-atmospheres --plot lowg.png

Imports nothing heavy at module level (scipy, matplotlib and casadi inside ``run``).
"""

from __future__ import annotations

import json
import math
import os

from recopt.cli.common import json_text

__all__ = ["add_parser", "run", "load_design_json", "write_history_csv"]


def add_parser(subparsers) -> None:
    """Register ``simulate``."""
    from recopt.cli.common import add_problem_arguments
    from recopt.cli.options import add_atmosphere, add_dive_angle, add_fill, add_optimal_design

    p = subparsers.add_parser(
        "simulate",
        help="point-mass trajectory simulation of a design (dive angle, standard atmosphere, "
             "filling time, Mach number)",
        description=(
            "Fly a design of the problem as a planar point mass (AFFDL-TR-79-3007 Sec. V): "
            "gravity and drag along the velocity, reefed stages ended by their cutters at the "
            "design's times t_DRn (or at q_DRn with --trigger q), the last stage until the "
            "design's final q. Prints per-stage end time [s], altitude [ft], q [psf], peak "
            "load [lbf] beside the closed form's. Exit 0 if the final q is reached, 1 if not, "
            "2 on bad input."),
        epilog=(
            "examples: the report's Sec. IV.A claim that a 25 deg dive loses less altitude "
            "than the vertical case: `recopt simulate problems/rpv_class1.toml "
            "--compare-dive-angles 90,25 --atmosphere standard`; how far the constant-density "
            "assumption is off for the low-g example, with its Mach warning (Sec. V.A.3, "
            "V.A.5): `recopt simulate problems/low_g.toml --compare-atmospheres --plot "
            "lowg.png`; filling time (Recommendation 2): `--fill-constant 8 --fill-exponent 2`."),
    )
    add_problem_arguments(p)
    p.add_argument("--design", default="baseline", metavar="baseline|optimal|FILE.json",
                   help="'baseline': the design `recopt design` prints (default); 'optimal': "
                        "the one `recopt optimize` returns (with --objective/--free); or a "
                        "JSON file written by `recopt design --json` for this problem")
    add_optimal_design(p)
    add_dive_angle(p)
    p.add_argument("--compare-dive-angles", default=None, metavar="DEG,DEG,...",
                   help="simulate at each of these dive angles and print them side by side, "
                        "e.g. 90,25")
    add_atmosphere(p)
    p.add_argument("--compare-atmospheres", action="store_true",
                   help="simulate with constant and with standard density and print both with "
                        "their differences")
    add_fill(p)
    p.add_argument("--fill-diameter", choices=("stage", "nominal"), default="stage",
                   help="D of t_f = n D / V: 'stage' (diameter of a canopy of the stage's own "
                        "drag area, default) or 'nominal' (full-open diameter of its parachute)")
    p.add_argument("--drag-coefficient", type=float, default=None, metavar="CD",
                   help="C_D that turns drag areas into diameters (default 0.544: the report's "
                        "100 ft^2, 15.3 ft ribbon drogue)")
    p.add_argument("--trigger", choices=("time", "q"), default="time",
                   help="what ends a reefed stage: its cutter at the design's time ('time', "
                        "default) or the design's disreef q ('q')")
    p.add_argument("--mach-warning", type=float, default=0.8, metavar="M",
                   help="warn when the Mach number exceeds M (default 0.8)")
    p.add_argument("--plot", default=None, metavar="FILE.png",
                   help="write q, altitude and drag force against time with the stage ends "
                        "marked (written atomically; nothing on error)")
    p.add_argument("--csv", default=None, metavar="FILE.csv",
                   help="write the time history: t [s], x [ft], altitude [ft], V [ft/s], "
                        "gamma [deg], q [psf], drag_area [ft^2], load [lbf], Mach, stage "
                        "(SI with --units si; a case column when comparing; written "
                        "atomically)")
    p.add_argument("--ground", default="0", metavar="ALT|none",
                   help="altitude of the ground [ft, or with units: '300 m'], where the "
                        "flight stops with a warning (default 0, sea level); 'none' flies on "
                        "below it, as the closed form does")
    p.set_defaults(func=run)


# ---------------------------------------------------------------------------


def load_design_json(path, problem):
    """Rebuild a design from ``recopt design --json`` output, for ``problem``.

    The JSON's weight, density and gravity must be the problem's (ProblemError
    otherwise); its q0, alphas, drag areas and parachute stages are re-evaluated by
    :func:`recopt.procedure.evaluate`.
    """
    from recopt.problem import ProblemError
    from recopt.procedure import evaluate

    try:
        with open(path, encoding="utf-8") as fh:
            data = json.load(fh)
    except OSError as exc:
        raise ProblemError("--design", path, f"a readable JSON file ({exc.strerror})") from None
    except json.JSONDecodeError as exc:
        raise ProblemError("--design", path, f"JSON from `recopt design --json` ({exc})") from None
    if isinstance(data, dict) and data.get("model") == "trajectory":
        # its stages carry the flight's alphas and no parachute stage: what it answers is
        # hardware, which a problem file gives
        raise ProblemError("--design", path, "JSON from `recopt design --json` or `recopt "
                           "optimize --json`; a trajectory optimum is hardware: give its "
                           "q0, drag_areas and cutter_times as --set deployment."
                           "dynamic_pressure=Q0 --set design.drag_areas=[...] --set "
                           "design.cutter_times=[...] --set design.stages_per_parachute=[...]")
    if not isinstance(data, dict) or not isinstance(data.get("stages"), list) or "q0" not in data:
        raise ProblemError("--design", path, "JSON from `recopt design --json` (with q0 and "
                                             "stages)")
    units = data.get("units", "report")
    from recopt.units import to_si

    def back(value, kind):
        return float(value) / float(to_si(1.0, kind)) if units == "si" else float(value)

    for key, kind, mine in (("weight", "force", problem.weight),
                            ("density", "density", problem.density),
                            ("gravity", "acceleration", problem.gravity)):
        if key in data and not math.isclose(back(data[key], kind), mine, rel_tol=1e-9):
            raise ProblemError(
                "--design", path,
                f"the design was made for problem {data.get('problem')!r} with {key} = "
                f"{back(data[key], kind):.6g}; this problem ({problem.name!r}) has {key} = "
                f"{mine:.6g}: design it for this problem first")
    stages = data["stages"]
    try:
        q0 = back(data["q0"], "pressure")
        alphas = [float(s["alpha"]) for s in stages]
        areas = [back(s["drag_area"], "area") for s in stages]
        chutes = [int(s["parachute"]) for s in stages]
    except (KeyError, TypeError, ValueError):
        raise ProblemError("--design", path, "a number q0 and stages with alpha, drag_area "
                           "and parachute") from None
    # what no design has (an alpha or drag area out of range is a design that cannot be
    # flown, an answer the flight gives)
    if not stages:
        raise ProblemError("--design", path, "at least one stage")
    if not (math.isfinite(q0) and q0 > 0.0):
        raise ProblemError("--design", path, f"q0 = {q0:g}: a positive dynamic pressure")
    spp = [chutes.count(m) for m in range(1, max(chutes) + 1)]
    return evaluate(problem, q0, alphas, areas, spp,
                    notes=[f"read from {path}"], method=data.get("method", "design"))


def _design(args, problem):
    from recopt.problem import ProblemError

    if args.design == "baseline":
        if args.objective or args.free:
            raise ProblemError("--objective/--free", args.objective or args.free,
                               "only with --design optimal")
        from recopt.procedure import design

        return design(problem), None
    if args.design == "optimal":
        from recopt.optimizer import optimize

        kwargs = {}
        if args.objective:
            kwargs["objective"] = args.objective
        if args.free:
            from recopt.cli.common import comma_list

            kwargs["free"] = comma_list(args.free)
        res = optimize(problem, **kwargs)
        if not res.success:
            return None, res
        return res.design, res
    if args.design.endswith(".json") or os.path.exists(args.design):
        return load_design_json(args.design, problem), None
    raise ProblemError("--design", args.design, "baseline, optimal or a design JSON file")


def _angles(text):
    from recopt.problem import ProblemError
    from recopt.simulator.inputs import DIVE_ANGLES, check_dive_angle

    try:
        out = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ProblemError("--compare-dive-angles", text,
                           f"comma-separated angles {DIVE_ANGLES}, e.g. 90,25") from None
    if not out:
        raise ProblemError("--compare-dive-angles", text, "at least one angle, e.g. 90,25")
    return [check_dive_angle(v, "--compare-dive-angles") for v in out]


def _ground(text):
    """The --ground altitude [ft], or None for 'none'."""
    from recopt.problem import ProblemError
    from recopt.units import UnitError, parse_quantity

    if text.strip().lower() == "none":
        return None
    try:
        value = parse_quantity(float(text) if _is_number(text) else text, "length")
    except UnitError as exc:
        raise ProblemError("--ground", text, f"an altitude [ft] or 'none' ({exc})") from None
    if not math.isfinite(value):
        raise ProblemError("--ground", text, "a finite altitude [ft] or 'none'")
    return value


def _is_number(text):
    try:
        float(text)
    except ValueError:
        return False
    return True


def write_history_csv(results, path, units="report") -> str:
    """Write the time histories of ``results`` to the CSV file ``path`` (atomically).

    One row per sample: ``case`` (with more than one result: "theta0 90, constant"), then
    the columns of :data:`recopt.simulator.HISTORY_COLUMNS` with their units in the header.
    """
    import csv

    from recopt.cli.common import write_atomic
    from recopt.simulator import HISTORY_COLUMNS
    from recopt.units import label

    header = [k if kind is None or kind == "dimensionless" else f"{k} [{label(kind, units)}]"
              for k, (_, kind) in HISTORY_COLUMNS.items()]
    several = len(results) > 1

    def writer(tmp):
        with open(tmp, "w", newline="", encoding="utf-8") as fh:
            out = csv.writer(fh)
            out.writerow((["case"] if several else []) + header)
            for r in results:
                case = f"theta0 {r.settings['dive_angle']:g}, {r.settings['atmosphere']}"
                h = r.history(units)
                for row in zip(*h.values()):
                    out.writerow(([case] if several else [])
                                 + [f"{v:.10g}" if isinstance(v, float) else v for v in row])

    return write_atomic(path, writer)


def run(args) -> int:
    """Run ``recopt simulate``."""
    from recopt.cli.common import EXIT_INFEASIBLE, EXIT_OK, emit, load_from_args
    from recopt.output.files import PLOT_EXTENSIONS, check_outputs
    from recopt.problem import ProblemError
    from recopt.simulator.inputs import check_dive_angle

    problem = load_from_args(args)
    design_file = None if args.design in ("baseline", "optimal") else args.design
    check_outputs([("--plot", args.plot, PLOT_EXTENSIONS), ("--csv", args.csv, (".csv",))],
                  inputs=(args.problem, design_file))
    ground = _ground(args.ground)
    if ground is not None and ground >= problem.deployment_altitude:
        # the flight would stop at once: a ground at or above the deployment is a typo
        raise ProblemError("--ground", args.ground, "an altitude below the deployment "
                           f"altitude ALT_0 = {problem.deployment_altitude:,.6g} ft, or 'none'")
    angles = ([check_dive_angle(args.dive_angle, "--dive-angle")]
              if args.compare_dive_angles is None else _angles(args.compare_dive_angles))
    atmospheres = ["constant", "standard"] if args.compare_atmospheres else [args.atmosphere]
    if args.compare_dive_angles and args.compare_atmospheres:
        raise ProblemError("--compare-dive-angles/--compare-atmospheres", "both",
                           "one comparison at a time")
    # the comparison sets what the single option would: given both, one would be ignored
    if args.compare_dive_angles is not None and args.dive_angle != 90.0:
        raise ProblemError("--dive-angle", args.dive_angle, "not with --compare-dive-angles, "
                           "which gives every dive angle flown")
    if args.compare_atmospheres and args.atmosphere != "constant":
        raise ProblemError("--atmosphere", args.atmosphere, "not with --compare-atmospheres, "
                           "which flies both")
    design, opt = _design(args, problem)
    refusal = _refusal(args, problem, design, opt)
    if refusal is not None:
        emit(refusal)
        return EXIT_INFEASIBLE
    results = _fly(args, design, atmospheres, angles, ground, _simulator_extras(args, problem))
    if args.json:
        text = _results_json(results, problem, args.units)
    else:
        text = render(results, args.units, args.design)
    if args.plot:
        from recopt.output.plots import plot_trajectories

        plot_trajectories(results, args.plot, args.units)
    if args.csv:
        write_history_csv(results, args.csv, args.units)
    emit(text)
    ok = all(r.success and r.loads_within_limit for r in results)
    return EXIT_OK if ok else EXIT_INFEASIBLE


def _refusal(args, problem, design, opt) -> str | None:
    """What to print instead of a flight when there is no design or it cannot be flown."""
    if design is None:
        text = (f"recopt simulate: recopt optimize did not succeed ({opt.status}): "
                f"{opt.message}; nothing simulated")
        if args.json:
            return json_text({"problem": problem.name, "success": False,
                               "message": text}, indent=2)
        return text
    from recopt.simulator import flight_obstacle

    obstacle = flight_obstacle(design, args.trigger)
    if not obstacle:
        return None
    from recopt.units import text as _text

    verdict = [_text(v, args.units) for v in design.violations]
    text = (f"recopt simulate: {problem.name}: the design cannot be flown: {obstacle}; "
            "nothing simulated.\nINFEASIBLE: " + "; ".join(verdict))
    if args.json:
        return json_text({"problem": problem.name, "success": False, "feasible": False,
                           "violations": verdict, "message": text}, indent=2)
    return text


def _simulator_extras(args, problem) -> dict:
    """The simulator's keyword arguments that apply only to some problems or flags."""
    from recopt.simulator.inputs import inflation_setting

    extra = {} if args.drag_coefficient is None else {"drag_coefficient": args.drag_coefficient}
    extra.update(inflation_setting(problem, args.fill_constant, args.fill_exponent))
    return extra


def _fly(args, design, atmospheres, angles, ground, extra: dict) -> list:
    """One flight of ``design`` per atmosphere and dive angle, in that order."""
    import warnings

    from recopt.simulator import MachWarning, simulate

    results = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MachWarning)
        warnings.simplefilter("ignore", UserWarning)
        for atm in atmospheres:
            for theta in angles:
                results.append(simulate(
                    design, dive_angle=theta, atmosphere=atm, fill_constant=args.fill_constant,
                    fill_exponent=args.fill_exponent, trigger=args.trigger,
                    mach_warning=args.mach_warning, fill_diameter=args.fill_diameter,
                    ground=ground, **extra))
    return results


def _results_json(results, problem, units: str) -> str:
    """The flights as JSON: one result's dictionary, or several as ``cases``."""
    from recopt.output import defaults_to_dict

    defaults = {"defaults": defaults_to_dict(problem, units)}
    if len(results) == 1:
        return json_text({**results[0].to_dict(units), **defaults}, indent=2)
    return json_text({"problem": problem.name, "units": units, **defaults,
                       "cases": [r.to_dict(units) for r in results]}, indent=2)


# ---------------------------------------------------------------------------
# Text output
# ---------------------------------------------------------------------------


def _settings_line(r) -> str:
    s = r.settings
    if s.get("inflation") is not None:
        fill = ("the [inflation] model (per-stage n, j, C_k, t_k; D0 of each parachute; "
                f"deployment time {s['deployment_time']:g} s)")
    else:
        fill = None
    fill = fill or ("step drag areas" if not s["fill_constant"] else
            f"filling t_f = n D/V, n = {s['fill_constant']:g}, j = {s['fill_exponent']:g}, "
            f"D from {s['fill_diameter']} drag area, C_D = {s['drag_coefficient']:.3f}")
    trig = ("one stage, no cutter" if r.design.operating_stages == 1
            else "cutters at the design's t_DRn" if s["trigger"] == "time"
            else "disreef at the design's q_DRn")
    return (f"theta0 = {s['dive_angle']:g} deg, {s['atmosphere']} density, {fill}, {trig}")


def _signed(value) -> str:
    """A margin to the pound, a rounding-level negative shown as +0."""
    return f"{0.0 if abs(value) < 0.5 else value:+,.0f}"


def render(results, units="report", which="baseline") -> str:
    """Text report of one or several simulations of one design."""
    from recopt.output import format_table, render_defaults
    from recopt.units import convert, label, text

    def c(v, kind):
        return float(convert(v, kind, units))

    from recopt.output.inflation import load_model_line
    from recopt.util.finite import say

    L = {k: label(k, units) for k in ("time", "length", "pressure", "force")}
    first = results[0]
    d, p = first.design, first.design.problem
    # an optimum's method already says it is one: "optimal (altitude, FATROP)"
    what = d.method if d.method.startswith(which) else f"{which} ({d.method})"
    out = [f"recopt simulate: {p.name}  ({p.source})",
           f"design: {what}, N = {d.operating_stages}, "
           f"q0 = {c(d.q0, 'pressure'):.2f} {L['pressure']}, W_T = {c(p.weight, 'force'):,.0f} "
           f"{L['force']}", *render_defaults(p, units), load_model_line(d), ""]
    for r in results:
        out.append(_settings_line(r))
        headers = ["stage", "ends by", f"t end [{L['time']}]", f"closed t [{L['time']}]",
                   f"altitude [{L['length']}]", f"z [{L['length']}]",
                   f"closed z [{L['length']}]", f"q end [{L['pressure']}]",
                   f"closed q [{L['pressure']}]", f"peak load [{L['force']}]",
                   f"X_S q CDS [{L['force']}]", "peak g", "Mach max"]
        rows = []
        s = d.stages
        # the design's times count from line stretch (the cutters' clock), the flight's
        # from deployment: the closed form's are shown from deployment too, side by side
        t_stretch = r.settings.get("deployment_time") or 0.0
        for st in r.stages:
            n = st.stage - 1
            rows.append([str(st.stage), st.end_trigger, f"{c(st.t_end, 'time'):.3f}",
                         say(c(s.t[n] + t_stretch, 'time'), ".3f", otherwise="-"),
                         f"{c(st.altitude_end, 'length'):,.0f}",
                         f"{c(st.altitude_loss, 'length'):,.1f}",
                         say(c(s.z[n], 'length'), ",.1f", otherwise="-"),
                         f"{c(st.q_end, 'pressure'):.2f}", f"{c(s.q_disreef[n], 'pressure'):.2f}",
                         f"{c(st.peak_load, 'force'):,.0f}", f"{c(st.assumed_load, 'force'):,.0f}",
                         f"{st.peak_g:.2f}", say(st.mach_max, ".3f", otherwise="-")])
        out.append(format_table(headers, rows))
        out.append(f"final: t = {c(r.final_time, 'time'):.3f} {L['time']}, altitude loss = "
                   f"{c(r.altitude_loss, 'length'):,.1f} {L['length']}, q = "
                   f"{c(r.final_q, 'pressure'):.2f} {L['pressure']}, altitude = "
                   f"{c(r.final_altitude, 'length'):,.0f} {L['length']}, downrange = "
                   f"{c(r.stages[-1].downrange_end, 'length'):,.0f} {L['length']}  "
                   f"(closed form: t_N = "
                   f"{say(c(d.total_time + t_stretch, 'time'), '.3f', L['time'])}"
                   f"{' from deployment' if t_stretch else ''}, z_N = "
                   f"{say(c(d.altitude_loss, 'length'), ',.1f', L['length'])})")
        dll = p.design_limit_load
        loads = r.stage_loads()
        # the first of the stages tied within the check's slack: equal loads of a
        # load-limited design differ only by the integrator's round-off
        worst = next(k for k, x in enumerate(loads) if x >= max(loads) * (1.0 - 1e-9))
        verdict = "ok" if r.loads_within_limit else "EXCEEDED"
        out.append(f"load check ({r.load_basis}) against DLL = {c(dll, 'force'):,.0f} "
                   f"{L['force']}: {verdict}; largest {c(loads[worst], 'force'):,.0f} "
                   f"{L['force']} at stage {r.stages[worst].stage} (margin "
                   f"{_signed(c(dll - loads[worst], 'force'))} {L['force']})")
        failed = not r.success and r.stages[-1].end_trigger != "ground"
        if failed:
            out.append(f"FAILED: {text(r.message, units)}")
        for w in r.warnings:
            if not (failed and w == r.message):  # the FAILED line says it already
                out.append(f"warning: {text(w, units)}")
        out.append("")
    if len(results) > 1:
        ref = results[0]
        headers = ["case", f"t final [{L['time']}]", f"altitude loss [{L['length']}]",
                   f"vs first [{L['length']}]", "vs first [%]", "Mach max",
                   f"peak load [{L['force']}]", "max |q - q_first| / q_first at stage ends"]
        rows = []
        for r in results:
            dq = max(abs(a.q_end - b.q_end) / b.q_end for a, b in zip(r.stages, ref.stages))
            rows.append([
                f"theta0 {r.settings['dive_angle']:g}, {r.settings['atmosphere']}",
                f"{c(r.final_time, 'time'):.3f}", f"{c(r.altitude_loss, 'length'):,.1f}",
                f"{c(r.altitude_loss - ref.altitude_loss, 'length'):+,.1f}",
                f"{100 * (r.altitude_loss / ref.altitude_loss - 1):+.2f}",
                say(r.mach_max, ".3f", otherwise="-"), f"{c(r.peak_load, 'force'):,.0f}",
                f"{100 * dq:.1f} %"])
        out.append("comparison (first case = reference):")
        out.append(format_table(headers, rows, ["l"] + ["r"] * 7))
        out.append("")
    if first.settings.get("inflation") is not None:
        # the [inflation] fill and over-inflation are flown: the peak is the opening load
        out.append("peak load: the point mass's largest drag force (canopy + payload) flying "
                   "the [inflation] model, the load checked against DLL; X_S q CDS: the "
                   "closed form's load at the simulated opening q, with the design's X_S.")
    else:
        out.append("peak load: the point mass's largest drag force (canopy + payload); the "
                   "closed form assumes X_S q CDS (+ q (CDS)_M/S) at each opening; a point "
                   "mass cannot produce the opening-shock overshoot X_S.")
    return "\n".join(out)
