"""``recopt montecarlo``: fly a design's hardware many times under its dispersions.

Imports nothing heavy at module level.
"""

from __future__ import annotations

import math

from recopt.cli.common import json_text

__all__ = ["add_parser", "run", "render", "load_dispersions_file"]


def add_parser(subparsers) -> None:
    """Register ``montecarlo``."""
    from recopt.cli.common import add_problem_arguments
    from recopt.cli.options import (
        add_atmosphere,
        add_chunk_size,
        add_dispersions,
        add_dive_angle,
        add_model,
        add_optimal_design,
        add_progress,
        add_scheduler,
        add_seed,
        add_workers,
    )

    p = subparsers.add_parser(
        "montecarlo",
        help="Monte Carlo robustness of a design: dispersed cutter times, drag areas, shock "
             "factors, q0, weight, altitude, density, dive angle; failure cases",
        description=(
            "Fly the hardware of a design (its drag areas and reefing cutter delays) many "
            "times with the dispersions of the problem's [dispersions] table (or "
            "--dispersions FILE): per stage the opening-load percentiles (50, 90, 99, "
            "99.865 %) [lbf] and the probability of exceeding DLL with its 95 % Wilson "
            "interval; the distributions of altitude loss [ft], final q [psf] and total time "
            "[s]; the failure cases apart. The same seed, sample count and chunk size give "
            "the same table, on local cores or a Dask cluster. Exit 0 when the run is done, "
            "1 when there is no design to fly (--design optimal of a problem with no "
            "optimum), 2 on bad input."),
        epilog=(
            "example: `recopt montecarlo problems/rpv_class1_affdl.toml --samples 100000 "
            "--seed 7 --dispersions problems/dispersions/generic.toml --out samples.parquet "
            "--plot mc.png`"),
    )
    add_problem_arguments(p)
    p.add_argument("--design", default="baseline", metavar="baseline|optimal|hardware",
                   help="'baseline': what `recopt design` gives for the file (default); "
                        "'optimal': the optimizer's design (with --objective/--free; the "
                        "trajectory optimum with --model trajectory); "
                        "'hardware': the file's [design] drag_areas and cutter_times")
    add_optimal_design(p)
    add_model(p, help="'closed-form': vertical, constant density, step drag, exact per stage "
                      "(Eqs. 43-45; default); 'trajectory': the vectorized point-mass "
                      "simulator (dive angle, standard atmosphere)")
    p.add_argument("--samples", type=int, default=10_000, metavar="N",
                   help="number of dispersed flights (default 10,000)")
    add_seed(p)
    add_dive_angle(p, only="--model trajectory")
    add_atmosphere(p, only="--model trajectory")
    add_dispersions(p)
    p.add_argument("--out", default=None, metavar="FILE.parquet|FILE.csv",
                   help="the sample table: every input and output of every sample, streamed "
                        "chunk by chunk (written atomically)")
    p.add_argument("--plot", default=None, metavar="FILE.png",
                   help="load histograms per stage with DLL marked, and the q(t) / altitude(t) "
                        "band (5-95 %%) over every flight with the nominal flight")
    add_workers(p)
    add_chunk_size(p, "samples", "100,000 closed form, 2,000 trajectory; with the seed it "
                                 "fixes the table")
    add_scheduler(p)
    add_progress(p)
    p.set_defaults(func=run)


def load_dispersions_file(path):
    """The ``[dispersions]`` table of a TOML file, validated."""
    from recopt.errors import ProblemError
    from recopt.montecarlo.dispersions import read_dispersions
    from recopt.problem import SCHEMA, parse_toml, read_bounded

    try:
        raw = read_bounded(path)
    except OSError as exc:
        raise ProblemError("--dispersions", path, f"a readable TOML file ({exc.strerror})") \
            from None
    # as a problem file is read: bounded, UTF-8 (a byte-order mark allowed), TOML
    data = parse_toml(raw, str(path), "--dispersions", path)
    if "dispersions" not in data:
        raise ProblemError("--dispersions", path, "a TOML file with a [dispersions] table")
    # a problem file's other tables may stand beside it (they are not read); any other
    # table is a misspelt or misplaced one whose dispersions would be silently dropped
    unknown = [t for t in data if t not in SCHEMA]
    if unknown:
        raise ProblemError(f"--dispersions [{unknown[0]}]", path,
                           "unknown table; a dispersions file holds a [dispersions] table "
                           "(beside it only a problem file's tables, which are not read)")
    return read_dispersions(data["dispersions"], source=str(path))


def run(args) -> int:
    """Run ``recopt montecarlo``."""
    from recopt.cli.common import EXIT_OK, comma_list, emit, load_from_args
    from recopt.montecarlo import nominal_design, run_montecarlo
    from recopt.montecarlo.run import OUT_EXTENSIONS
    from recopt.output.files import PLOT_EXTENSIONS, check_outputs
    from recopt.util.progress import wanted

    problem = load_from_args(args)
    # before the design is made (--design optimal runs the optimizer) and any sample flown
    check_outputs([("--out", args.out, OUT_EXTENSIONS), ("--plot", args.plot, PLOT_EXTENSIONS)],
                  inputs=(args.problem, args.dispersions))
    dispersions = load_dispersions_file(args.dispersions) if args.dispersions else None
    design, note = nominal_design(problem, args.design, args.objective,
                                  comma_list(args.free) if args.free else None, args.model,
                                  args.dive_angle, args.atmosphere)
    result = run_montecarlo(design, dispersions, samples=args.samples, seed=args.seed,
                            model=args.model, dive_angle=args.dive_angle,
                            atmosphere=args.atmosphere, out=args.out, workers=args.workers,
                            scheduler=args.scheduler, chunk_size=args.chunk_size,
                            progress=wanted(args.progress), design_note=note,
                            keep_plot_data=bool(args.plot), units=args.units)
    if args.plot:
        from recopt.output.plots import plot_montecarlo

        plot_montecarlo(result, args.plot, units=args.units)
        result.outputs.append(str(args.plot))
    if args.json:
        out = montecarlo_dict(result, args.units)
        out.update({"problem": problem.name, "source": problem.source, "units": args.units})
        emit(json_text(out, indent=2))
    else:
        emit(render(problem, result, args.units, robust_command(args)))
    import sys

    from recopt.output.cautions import design_warnings

    # the nominal design's warnings, as recopt design prints them: the samples fly the same
    # deployment, so a Mach number past the report's subsonic technique is theirs too
    flown = args.atmosphere if args.model == "trajectory" else None
    for line in design_warnings(design, args.units, flown):
        sys.stderr.write(f"recopt: warning: {line}\n")
    return EXIT_OK


# ---------------------------------------------------------------------------
# Units of the output
# ---------------------------------------------------------------------------

#: unit kind of each end-of-flight quantity and limit (report units in the result)
_KINDS = {"altitude_loss": "length", "final_q": "pressure", "total_time": "time",
          "max_altitude_loss": "length", "final_altitude": "length", "max_time": "time",
          "design_limit_load": "force", "load": "force", "q0": "pressure"}


def _each(value, kind, units):
    """``value`` (a number, None, a list or a dict of them) converted to ``units``."""
    from recopt.units import convert

    if isinstance(value, dict):
        return {k: _each(v, kind, units) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_each(v, kind, units) for v in value]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return value
    return convert(value, kind, units)


def _limits(limits, units):
    return {name: {**lim, "limit": _each(lim["limit"], _KINDS[name], units)}
            for name, lim in limits.items()}


def _dispersions_in(used, units):
    """The dispersions as drawn, their absolute widths (and absolute inputs) in ``units``."""
    from recopt.montecarlo.dispersions import DISPERSION_KEYS

    out = {}
    for name, d in used.items():
        if not isinstance(d, dict) or name not in DISPERSION_KEYS:
            out[name] = d
            continue
        kind = DISPERSION_KEYS[name][0]
        d = dict(d)
        for key in ("sigma", "half_width"):
            if key in d and not d["relative"]:
                d[key] = _each(d[key], kind, units)
        # a density width is drawn as a fraction of the nominal density
        for key in ("sigma_abs", "half_width_abs"):
            if key in d and name != "density":
                d[key] = _each(d[key], kind, units)
        out[name] = d
    return out


def _failure(f, units):
    return {**f, "max_load": _each(f["max_load"], "force", units),
            "p99_load": _each(f["p99_load"], "force", units),
            "altitude_loss": _each(f["altitude_loss"], "length", units),
            "total_time": f["total_time"], "limits": _limits(f["limits"], units)}


def montecarlo_dict(result, units="report") -> dict:
    """The JSON object of ``recopt montecarlo --json`` in ``units`` ('report' or 'si')."""
    from recopt.units import text

    d = result.to_dict()
    if units == "report":
        return d
    n = d["nominal"]
    res = d["percentiles"].get("resolution")
    d.update({
        "design": {**d["design"], "q0": _each(d["design"]["q0"], "pressure", units),
                   "drag_areas": _each(d["design"]["drag_areas"], "area", units)},
        "dispersions": _dispersions_in(d["dispersions"], units),
        "design_limit_load": _each(d["design_limit_load"], "force", units),
        "stages": [{**st, "load": _each(st["load"], "force", units),
                    "nominal_load": _each(st["nominal_load"], "force", units)}
                   for st in d["stages"]],
        "altitude_loss": _each(d["altitude_loss"], "length", units),
        "final_q": _each(d["final_q"], "pressure", units),
        "limits": _limits(d["limits"], units),
        "failures": [_failure(f, units) for f in d["failures"]],
        "nominal": {**n, "loads": _each(n["loads"], "force", units),
                    "q_open": _each(n["q_open"], "pressure", units),
                    "altitude_loss": _each(n["altitude_loss"], "length", units),
                    "final_q": _each(n["final_q"], "pressure", units)},
        "notes": [text(note, units) for note in d["notes"]],
    })
    if res is not None:
        d["percentiles"] = {**d["percentiles"], "resolution": {
            k: _each(v, _KINDS[k], units) for k, v in res.items()}}
    return d


# ---------------------------------------------------------------------------
# Text output
# ---------------------------------------------------------------------------


def _n(v, digits=1, comma=True):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return f"{v:,.{digits}f}" if comma else f"{v:.{digits}f}"


def _p(p, ci):
    if p is None:
        return "-", "-"
    return f"{p:.4%}", f"[{ci[0]:.4%}, {ci[1]:.4%}]"


def _own_delays(nom) -> str:
    """With two or more parachutes, the delays the cutters are drawn on (each from its own
    parachute's deployment: they differ from the times from deployment)."""
    if tuple(nom.cutter_delays) == tuple(nom.cutter_times):
        return ""
    return (" (drawn as delays from each cutter's own parachute deployment: "
            + ", ".join(f"{t:.3f}" for t in nom.cutter_delays) + " s)")


def _dispersion_lines(used, units="report"):
    from recopt.montecarlo.dispersions import DISPERSION_KEYS
    from recopt.units import label

    lines = []
    for name, d in used.items():
        if not isinstance(d, dict):
            lines.append(f"  {name}: {d}")
            continue
        if d["distribution"] == "normal":
            width, what = d["sigma"], f"normal, truncated at {d['truncate']:g} sigma, 1-sigma"
            absolute = d["sigma_abs"]
        else:
            width, what = d["half_width"], "uniform, half-width"
            absolute = d["half_width_abs"]
        width = width if isinstance(width, list) else [width]
        absolute = absolute if isinstance(absolute, list) else [absolute]
        kind = DISPERSION_KEYS[name][0] if name in DISPERSION_KEYS else "dimensionless"
        unit = {"dimensionless": "", "angle": " deg"}.get(kind)
        unit = f" {label(kind, units)}" if unit is None else unit
        rel = ", ".join(f"{w:.4g}" for w in width) + (" (fraction)" if d["relative"] else unit)
        # the density's absolute width is a factor on the model's density (its note says so)
        ab = ("none (no cutter to scatter)" if absolute == [None] else
              ", ".join(f"{a:.4g}" for a in absolute) + ("" if "note" in d else unit))
        lines.append(f"  {name}: {what} {rel} = {ab}" + (f"  ({d['note']})" if "note" in d
                                                          else ""))
    return lines or ["  none: every sample is the nominal flight"]


def robust_command(args) -> str:
    """The closing sentence of a run that breaks a limit (:func:`robust_hint`) for ``args``."""
    from recopt.montecarlo.robust import robust_hint

    return robust_hint(args.problem, args.objective, args.free, args.dispersions,
                       args.overrides, args.model, args.dive_angle, args.atmosphere)


def render(problem, r, units="report", robust=None) -> str:
    """The text report of a run, in ``units`` ('report' or 'si'); ``robust``: the sentence
    naming the command that designs for its dispersions, shown when a sample breaks a limit."""
    from recopt.output import drag_area_text, fixed, format_table
    from recopt.units import convert, label, text

    d = montecarlo_dict(r, units)
    nom = r.nominal
    model = ("closed form (vertical, constant density, step drag; Eqs. 43-45 per stage)"
             if nom.model == "closed-form" else
             f"trajectory (point mass, dive angle {nom.dive_angle:g} deg, {nom.atmosphere} "
             "density, step drag, vectorized RK4)")
    force, length, pressure = (label(k, units) for k in ("force", "length", "pressure"))
    lines = [f"recopt montecarlo: {problem.name}  ({problem.source})", "",
             f"design: {text(r.design_note, units)}", f"model: {model}",
             f"hardware: q0 = {fixed(d['design']['q0'])} {pressure}; drag areas "
             + ", ".join(drag_area_text(a) for a in d["design"]["drag_areas"])
             + f" {label('area', units)}; "
             + ("cutters at " + ", ".join(f"{t:.3f}" for t in nom.cutter_times)
                + " s from deployment" + _own_delays(nom) if nom.cutter_times
                else "no cutter (one stage, no reefing)") + "; X_S "
             + ", ".join(f"{x:g}" for x in nom.shock_factors),
             f"samples: {r.samples:,}   seed: {r.seed}   chunk size: {r.chunk_size:,}   "
             f"({r.seconds:.2f} s, workers: {r.workers})", "dispersions:"]
    lines += _dispersion_lines(d["dispersions"], units)
    lines += ["", f"opening loads [{force}], DLL = {d['design_limit_load']:,.0f} {force} "
                  "(X_S q_open (C_D S)_n + payload):"]
    rows = []
    for st in d["stages"]:
        p, ci = _p(st["p_exceed"], st["p_exceed_ci"])
        ld = st["load"]
        rows.append([str(st["stage"]), _n(st["nominal_load"], 0), _n(ld["mean"], 0),
                     _n(ld["p50"], 0), _n(ld["p90"], 0), _n(ld["p99"], 0), _n(ld["p99865"], 0),
                     p, ci])
    p, ci = _p(r.any_exceed["p_exceed"], r.any_exceed["p_exceed_ci"])
    rows.append(["any", "", "", "", "", "", "", p, ci])
    lines.append(format_table(["stage", "nominal", "mean", "p50", "p90", "p99", "p99.865",
                               "P(> DLL)", "95 % CI (Wilson)"], rows,
                              ["r"] * 7 + ["r", "l"]))
    lines += ["", "end of the flight (the end q reached in the last stage):"]
    rows = []
    for key, name, digits in (("altitude_loss", f"altitude loss [{length}]", 0),
                              ("total_time", "total time [s]", 2),
                              ("final_q", f"final q [{pressure}]", 2)):
        s = d[key]
        rows.append([name, _n(convert(r.nominal_flight[key], _KINDS[key], units), digits),
                     _n(s["mean"], digits), _n(s["p50"], digits), _n(s["p90"], digits),
                     _n(s["p99"], digits), _n(s["p99865"], digits)])
    lines.append(format_table(["quantity", "nominal", "mean", "p50", "p90", "p99", "p99.865"],
                              rows, ["l"] + ["r"] * 6))
    if d["limits"]:
        lines += ["", "limits:"]
        names = {"final_q": "final q <= q_F", "max_altitude_loss": "altitude loss <= z_N max",
                 "final_altitude": "final altitude >= ALT_F", "max_time": "total time <= t_F"}
        for name, lim in d["limits"].items():
            p, ci = _p(lim["p_exceed"], lim["p_exceed_ci"])
            lines.append(f"  {names.get(name, name)} ({lim['limit']:,.6g} "
                         f"{label(_KINDS[name], units)}): violated in {p} of samples, "
                         f"95 % CI {ci}")
    if r.not_reached:
        lines.append(f"  {r.not_reached:,} sample(s) never reach the end q: the last open stage's "
                     "terminal q is above it (counted as violating every limit of the end state)")
    if d["failures"]:
        lines += ["", "failure cases (apart from the dispersed samples):"]
        for f in d["failures"]:
            p, ci = _p(f["p_exceed"], f["p_exceed_ci"])
            loads = ", ".join(_n(v, 0) for v in f["p99_load"])
            lines.append(f"  {f['case']}: {f['samples']:,} samples, P(any load > DLL) = {p} "
                         f"{ci}; p99 loads {loads} {force}; {f['not_reached']:,} never reach "
                         "the end q")
    for note in d["notes"]:
        lines.append(f"note: {note}")
    from recopt.montecarlo.robust import breaks_a_limit

    if robust and breaks_a_limit(d):
        lines += ["", robust]
    if r.outputs:
        lines.append("written: " + ", ".join(r.outputs))
    return "\n".join(lines)


# ---------------------------------------------------------------------------
# recopt optimize --robust P
# ---------------------------------------------------------------------------


def add_robust_arguments(p) -> None:
    """``--robust P`` and its Monte Carlo options, for ``recopt optimize``."""
    from recopt.cli.options import add_dispersions, add_seed

    p.add_argument("--robust", type=float, default=None, metavar="P",
                   help="the best design whose opening loads stay below DLL (and altitude "
                        "and time within their limits) with probability >= P under the "
                        "dispersions ([dispersions] or --dispersions), for instance 0.99865 "
                        "(one-sided 3 sigma) with --dispersions "
                        "problems/dispersions/generic.toml; limits backed off "
                        "by margins from the Monte Carlo, iterated to a fixed point; "
                        "with --model trajectory the trajectory optimizer and the "
                        "trajectory Monte Carlo at --dive-angle and --atmosphere")
    add_dispersions(p, only="--robust")
    p.add_argument("--robust-samples", type=int, default=None, metavar="N",
                   help="with --robust: Monte Carlo samples per iteration and of the check "
                        "(default 20,000 closed form, 4,000 trajectory, raised to the "
                        "fewest whose largest bounds each limit's quantile with 97.5 %% "
                        "confidence: 5,464 at P = 0.99865 over two limits; fewer given is "
                        "bad input)")
    add_seed(p, only="--robust", note="; the check uses a fresh one")


def run_robust(args, problem, optimize_kwargs) -> int:
    """Run ``recopt optimize --robust P``."""
    from recopt.cli.common import EXIT_INFEASIBLE, EXIT_OK, emit
    from recopt.errors import ProblemError
    from recopt.montecarlo.robust import robust_optimize

    if args.stages == "auto":
        raise ProblemError("--stages", "auto", "one N with --robust (a whole number)")
    stages = None if args.stages is None else int(args.stages)
    dispersions = load_dispersions_file(args.dispersions) if args.dispersions else None
    model = getattr(args, "model", "closed-form")
    free = args.free
    if model == "trajectory":
        if getattr(args, "fill_constant", None) is not None:
            raise ProblemError("--fill-constant", args.fill_constant,
                               "--robust optimizes the step model only (no fill constant)")
        free = None if args.free == "alpha" else args.free
        optimize_kwargs = {}
    r = robust_optimize(problem, args.robust, dispersions, args.objective, free, stages,
                        samples=args.robust_samples, seed=args.seed, model=model,
                        dive_angle=getattr(args, "dive_angle", 90.0),
                        atmosphere=getattr(args, "atmosphere", "constant"),
                        **optimize_kwargs)
    units = args.units
    if args.json:
        out = {"problem": problem.name, "source": problem.source, "units": units,
               "objective": args.objective, "robust": robust_dict(r, units),
               "nominal": r.nominal.to_dict(units) if r.nominal is not None else None,
               "design": r.design.to_dict(units) if r.design is not None else None}
        emit(json_text(out, indent=2, default=str))
    else:
        emit(render_robust(problem, r, units))
    return EXIT_OK if r.success else EXIT_INFEASIBLE


def robust_dict(r, units="report") -> dict:
    """The ``robust`` object of ``recopt optimize --robust P --json`` in ``units``."""
    from recopt.optimizer import OBJECTIVE_KINDS
    from recopt.units import text

    d = r.to_dict()
    if units == "report":
        return d
    value_kind = OBJECTIVE_KINDS.get(r.result.objective if r.result is not None else None,
                                     "dimensionless")
    check = d["check"]
    if check:
        check = {**check, "stages": [{**st, "load": _each(st["load"], "force", units),
                                      "nominal_load": _each(st["nominal_load"], "force",
                                                            units)}
                                     for st in check["stages"]],
                 "limits": _limits(check["limits"], units)}
    d.update({
        "message": text(d["message"], units),
        "limits": {k: _each(v, _KINDS[k], units) for k, v in d["limits"].items()},
        "iterations": [{**it, "q0": _each(it["q0"], "pressure", units),
                        "value": _each(it["value"], value_kind, units)}
                       for it in d["iterations"]],
        "check": check,
        "price": {k: {**v, "nominal": _each(v["nominal"], _KINDS[k], units),
                      "robust": _each(v["robust"], _KINDS[k], units)}
                  for k, v in d["price"].items()},
    })
    return d


def render_robust(problem, r, units="report") -> str:
    """Text of ``recopt optimize --robust P``, in ``units`` ('report' or 'si')."""
    from recopt.units import text

    trajectory = r.model == "trajectory"
    flights = (f"trajectory flights (dive angle {r.settings['dive_angle']:g} deg, "
               f"{r.settings['atmosphere']} atmosphere, batch RK4)" if trajectory
               else "closed-form flights")
    lines = [f"recopt optimize --robust {r.probability:g}: {problem.name}  ({problem.source})",
             "", f"status: {r.status.upper().replace('_', ' ')}: {text(r.message, units)}",
             f"Monte Carlo: {r.samples:,} {flights} per iteration, seed {r.seed}"]
    # what the search ended with is robust only when its status says so
    what = "robust {}" if r.status == "robust" else "the last iteration's {} (NOT robust)"
    if r.design is not None and trajectory:
        lines += _robust_hardware_lines(r.result, units, what)
    elif r.design is not None:
        lines += _robust_design_lines(problem, r, units, what)
    lines += _iteration_lines(r, units)
    if r.design is not None:
        lines += _price_lines(r, units)
    if r.check:
        lines += _check_lines(r.check)
    return "\n".join(lines)


def _robust_hardware_lines(result, units, what="robust {}") -> list:
    """The trajectory optimum of the backed-off limits: its hardware and its stages."""
    from recopt.output import drag_area_text, fixed, format_table
    from recopt.units import convert, label

    pressure, force, length = (label(k, units) for k in ("pressure", "force", "length"))

    def cv(value, kind):
        return None if value is None else convert(float(value), kind, units)

    return ["", f"{what.format('hardware')} (the trajectory optimum of the backed-off limits): "
                f"q0 = {fixed(cv(result.q0, 'pressure'))} {pressure}; drag areas "
                + ", ".join(drag_area_text(cv(a, "area")) for a in result.drag_areas)
                + f" {label('area', units)}; cutters at "
                + (", ".join(f"{t:.3f}" for t in result.cutter_times) or "-")
                + " s from deployment",
            format_table(["stage", f"q open [{pressure}]", f"load [{force}]", "t end [s]",
                          f"z end [{length}]"],
                         [[str(k + 1), _n(cv(st["q_start"], "pressure"), 1),
                           _n(cv(st["load"], "force"), 0), _n(st["t"], 2),
                           _n(cv(st["z"], "length"), 0)]
                          for k, st in enumerate(result.stages)],
                         ["r"] * 5)]


def _robust_design_lines(problem, r, units, what="robust {}") -> list:
    """The closed-form robust design against the true limits, and the limits backed off."""
    from recopt.output import fixed, format_table, render_stage_rows
    from recopt.units import convert, label

    limits = r.limits()
    names = {"design_limit_load": ("DLL", problem.design_limit_load),
             "max_altitude_loss": ("max altitude loss", problem.max_altitude_loss),
             "final_altitude": ("ALT_F", problem.final_altitude),
             "max_time": ("max time", problem.max_time)}
    rows = []
    for key, (name, true) in names.items():
        if true is not None and limits.get(key) is not None:
            kind = _KINDS[key]
            unit = label(kind, units)
            rows.append([name, f"{convert(true, kind, units):,.6g} {unit}",
                         f"{convert(limits[key], kind, units):,.6g} {unit}"])
    return ["", f"{what.format('design')}: q0 = {fixed(convert(r.design.q0, 'pressure', units))} "
                f"{label('pressure', units)} (constraints against the true limits)",
            render_stage_rows(r.design.rows(), units),
            "", "limits backed off (the optimizer's):",
            format_table(["limit", "true", "backed off"], rows, ["l", "r", "r"])]


def _iteration_lines(r, units) -> list:
    """The fixed-point iterations' table (nothing if none ran)."""
    from recopt.optimizer import OBJECTIVE_KINDS
    from recopt.output import format_table
    from recopt.units import convert
    from recopt.util.finite import say

    value_kind = OBJECTIVE_KINDS.get(r.result.objective if r.result is not None else None,
                                     "dimensionless")
    # a quantile of flights that never reach q_F is unbounded: said in words, never "inf"
    rows = [[str(i), ", ".join(f"{k} {say(v, '.4f')}" for k, v in it["factors"].items()),
             ", ".join(f"{k} {say(v, '.4f')}" for k, v in it["quantiles"].items()),
             say(convert(it["value"], value_kind, units), ".6g")]
            for i, it in enumerate(r.iterations)]
    if not rows:
        return []
    return ["", "fixed-point iterations (quantile: an upper 97.5 % bound of each limit "
                "ratio's P-quantile, Bonferroni over the limit kinds):",
            format_table(["it", "back-off factors", "quantile / limit", "objective"],
                         rows, ["r", "l", "l", "r"])]


def _price_lines(r, units) -> list:
    """The price of robustness: the nominal optimum against the robust one."""
    from recopt.output import format_table
    from recopt.units import convert, label
    from recopt.util.finite import signed_percent

    rows = [[key.replace("_", " "), _n(convert(v["nominal"], _KINDS[key], units), 2),
             _n(convert(v["robust"], _KINDS[key], units), 2),
             signed_percent(v["change_percent"])]
            for key, v in r.price().items()]
    what = "; each optimum's re-flight" if r.model == "trajectory" else ""
    robust = r.status == "robust"
    last = "robust optimum" if robust else "the last iteration's optimum, NOT robust"
    return ["", f"price of robustness (nominal optimum vs {last}; "
                f"{label('pressure', units)}, {label('length', units)}, s{what}):",
            format_table(["quantity", "nominal", "robust" if robust else "last", "change"], rows,
                         ["l", "r", "r", "r"])]


def _check_lines(c) -> list:
    """The fresh-seed check: the joint exceedance and each stage's."""
    p, ci = _p(c["p_exceed"], c["p_exceed_ci"])
    lines = ["", f"check (fresh seed {c['seed']}, {c['samples']:,} flights): some limit "
                 f"exceeded in {p} of flights, 95 % CI {ci}; target <= "
                 f"{c['target']:.4%}: {'met' if c['met'] else 'NOT met'}"]
    for st in c["stages"]:
        p, ci = _p(st["p_exceed"], st["p_exceed_ci"])
        lines.append(f"  stage {st['stage']}: P(load > DLL) = {p} {ci}")
    return lines
