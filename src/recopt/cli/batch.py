"""``recopt batch`` and ``recopt envelope`` (heavy libraries imported inside the runs)."""

from __future__ import annotations

import sys

from recopt.cli.common import (
    EXIT_INFEASIBLE,
    EXIT_OK,
    add_problem_arguments,
    comma_list,
    emit,
    json_text,
    load_from_args,
    write_atomic,
)
from recopt.cli.options import (
    add_atmosphere,
    add_chunk_size,
    add_dive_angle,
    add_max_stages,
    add_model,
    add_progress,
    add_scheduler,
    add_units,
    add_workers,
    refuse_trajectory_options,
)
from recopt.optimizer import FREE_VARIABLES as _FREE  # imports no casadi
from recopt.optimizer import OBJECTIVES
from recopt.util.progress import wanted

__all__ = ["add_parser", "run_batch", "run_envelope"]

_OBJECTIVES = tuple(OBJECTIVES)


def add_parser(subparsers) -> None:
    """Register ``batch`` and ``envelope``."""
    # long, and clearest so: one flat list of both subcommands' options, in --help's order
    p = subparsers.add_parser(
        "batch",
        help="run many problems: a folder of problem files or a sweep file (grid, random, "
             "Latin hypercube) on local cores or a Dask cluster",
        description=(
            "Run every case of a folder of problem files (*.toml) or of a sweep file (TOML: "
            "[base] problem, [sweep] keys to vary over a grid or a random / Latin-hypercube "
            "sample; see recopt.batch) through the design procedure, optionally the "
            "optimizer and the simulator, and write one table (CSV and/or Parquet): the "
            "case's inputs, outputs in report units (psf, lbf, ft, s, ft^2, slug/ft^3), "
            "status (feasible, infeasible, not_converged, bad_input, error), reason and "
            "solver statistics. A failed case is a row; it never stops the batch. Finished "
            "chunks are streamed to OUT.parts/ so an interrupted batch continues with "
            "--resume. Prints the throughput. Exit 0 when the batch completed, 2 on bad "
            "input."),
    )
    p.add_argument("cases", metavar="DIR_OR_SWEEP",
                   help="a folder of problem files, or a sweep file (TOML)")
    p.add_argument("--optimize", metavar="OBJECTIVE", choices=_OBJECTIVES, default=None,
                   help="also run recopt optimize with this objective: "
                        + ", ".join(_OBJECTIVES))
    p.add_argument("--free", nargs="+", metavar="VAR", default=None,
                   help="free variables of the optimizer: alpha, drag_area, q0, comma- or "
                        "space-separated as in recopt optimize (default: the optimizer's, alpha)")
    p.add_argument("--time-limit", type=float, default=None, metavar="SECONDS",
                   help="with --optimize: wall-time limit of each case's optimization [s] "
                        "(default: recopt optimize's); a case stopped there is a "
                        "not_converged row")
    p.add_argument("--certify", action="store_true",
                   help="with --optimize: run the optimizer's independent global check and "
                        "its diagnosis of failures (slower; opt_certified column)")
    p.add_argument("--simulate", action="store_true",
                   help="also fly each case's final design with recopt simulate (vertical, "
                        "constant density)")
    p.add_argument("--stages", type=int, default=None, metavar="N",
                   help="operating stages N of every case (default: each problem's)")
    p.add_argument("--out", metavar="FILE.csv", default=None,
                   help="CSV table to write (default: <name>_results.csv unless --parquet); "
                        "its folder must exist")
    p.add_argument("--parquet", metavar="FILE.parquet", default=None,
                   help="Parquet table to write")
    add_workers(p)
    add_chunk_size(p, "cases", "500, or 5,000 for a design-only sweep run as columns; one "
                              "part file each")
    add_scheduler(p)
    p.add_argument("--connect-timeout", type=float, default=None, metavar="SECONDS",
                   help="with --scheduler: longest wait for the scheduler to answer "
                        "(default 10 s); one that does not is bad input (exit 2)")
    p.add_argument("--resume", action="store_true",
                   help="continue an interrupted batch (same cases, options and outputs): "
                        "finished case ids are skipped")
    p.add_argument("--plot", metavar="FILE.png", default=None,
                   help="for a sweep varying deployment.altitude and "
                        "deployment.dynamic_pressure (and optionally deployment.weight): plot "
                        "the largest feasible q0 of the grid against altitude, one curve per "
                        "weight (the envelope read off the table)")
    add_progress(p)
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    add_units(p)
    p.set_defaults(func=run_batch)

    e = subparsers.add_parser(
        "envelope",
        help="largest deployment q0 meeting every constraint, over altitude (and weight): "
             "equal-alpha and optimal designs, plotted",
        description=(
            "The deployment envelope of Sec. IV.A: at each deployment altitude (and weight, "
            "or any problem key) the largest q0 [psf] whose design meets every constraint, "
            "for the report's equal-alpha procedure (bisection on q0, best N up to "
            "max_operating_stages) and for the optimal per-stage alphas (recopt optimize "
            "--objective q0). The design density at each altitude is the standard-"
            "atmosphere mean of ALT_0 and ALT_F (--density standard, the report's rule; "
            "used even when the file fixes a density) or the file's (--density problem). "
            "Exit 0 if every point has a feasible equal-alpha design, 1 otherwise."),
    )
    add_problem_arguments(e)
    e.add_argument("--over", action="append", metavar="NAME=LO:HI:N", required=True,
                   help="a grid: altitude=LO:HI:N [ft], weight=LO:HI:N [lbf], or "
                        "TABLE.KEY=LO:HI:N (report units); the first is the plot's x axis, "
                        "a second one gives one curve per value; repeatable (at most 2)")
    e.add_argument("--plot", metavar="FILE.png", default=None, help="write the envelope plot")
    e.add_argument("--csv", metavar="FILE", default=None, help="write the envelope table (CSV)")
    e.add_argument("--density", choices=("standard", "problem"), default="standard",
                   help="design density at each point (default standard; see above)")
    e.add_argument("--no-optimal", action="store_true",
                   help="only the equal-alpha envelope (no optimizer)")
    e.add_argument("--free", nargs="+", metavar="VAR", default=None,
                   help="free variables of the optimal design besides q0: alpha, drag_area, "
                        "comma- or space-separated (default alpha)")
    add_max_stages(e, what="the largest N tried")
    add_progress(e)
    add_model(e, help="trajectory: add the largest q0 on the simulated flight (recopt "
                      "optimize --model trajectory --objective q0, the optimal N) to the "
                      "closed-form curves (default closed-form)")
    add_dive_angle(e, only="--model trajectory")
    add_atmosphere(e, default="standard", only="--model trajectory")
    e.add_argument("--hardware", choices=("optimized", "fixed"), default="optimized",
                   help="with --model trajectory: re-optimize drag areas and cutter times at each "
                        "point (default), or fly one set across the grid ([design] "
                        "drag_areas and cutter_times, else the file's own trajectory "
                        "optimum): the largest q0 that hardware survives at each point")
    e.set_defaults(func=run_envelope)


def run_batch(args) -> int:
    """Run ``recopt batch``."""
    from recopt.batch import load_cases
    from recopt.batch import run_batch as _run
    from recopt.batch.pool import DEFAULT_CONNECT_TIMEOUT
    from recopt.problem import ProblemError

    options = None

    def check_command(cases):
        # before a random or Latin hypercube sample is drawn: a bad option or output is
        # refused without it
        nonlocal options
        options = _batch_options(args, getattr(cases, "run", {}) or {})
        if args.plot:
            keys = set(getattr(cases, "keys", []))
            if not {"deployment.altitude", "deployment.dynamic_pressure"} <= keys:
                raise ProblemError("--plot", args.plot, "needs a sweep that varies "
                                   "deployment.altitude and deployment.dynamic_pressure")
        _check_outputs(args, cases)

    cases = load_cases(args.cases, before_sampling=check_command)
    try:
        summary = _run(cases, out=args.out, parquet=args.parquet, options=options,
                       workers=args.workers, chunk_size=args.chunk_size,
                       scheduler=args.scheduler, resume=args.resume,
                       progress=wanted(args.progress),
                       connect_timeout=(DEFAULT_CONNECT_TIMEOUT if args.connect_timeout is None
                                        else args.connect_timeout))
    except KeyboardInterrupt:
        sys.stderr.write("recopt batch: interrupted; the finished chunks are kept: run the "
                         "same command with --resume to continue\n")
        return 130
    if args.plot:
        from recopt.batch.envelope import envelope_from_table, plot_envelope

        table = envelope_from_table(summary.outputs[0], units=args.units)
        summary.outputs.append(plot_envelope(table.in_units(args.units), args.plot))
    if args.json:
        emit(json_text(summary.to_dict(), indent=2))
    else:
        emit(_batch_summary_text(summary))
    return EXIT_OK


def _check_outputs(args, cases) -> None:
    """ProblemError for an output that cannot be written, is one of the batch's inputs
    (its problem files, or its sweep file and the problem file its [base] names) or is
    another of its outputs; before the batch runs, not after it: the plot is written last."""
    from recopt.output.files import PLOT_EXTENSIONS, check_outputs

    inputs = list(getattr(cases, "files", [])) + [getattr(cases, "source", None),
                                                  getattr(cases, "base_file", None)]
    check_outputs([("--out", args.out, (".csv",)), ("--parquet", args.parquet, (".parquet",)),
                   ("--plot", args.plot, PLOT_EXTENSIONS)], inputs)


def _batch_options(args, run: dict):
    """The batch's options from the command line, else the sweep file's ``[run]`` table."""
    from recopt.batch import BatchOptions
    from recopt.problem import ProblemError

    optimize = args.optimize or run.get("optimize")
    if optimize is not None and optimize not in _OBJECTIVES:
        raise ProblemError("[run] optimize", optimize, f"one of {', '.join(_OBJECTIVES)}")
    if optimize is None:
        _refuse_optimizer_flags(args, run)
    if args.connect_timeout is not None and args.scheduler is None:
        # it bounds the wait for a scheduler: on local cores it would be ignored
        raise ProblemError("--connect-timeout", args.connect_timeout, "only with --scheduler "
                           "ADDRESS")
    free = _free_variables(args.free or run.get("free"))
    stages = _stage_count(args.stages if args.stages is not None else run.get("stages"))
    if args.time_limit is not None:
        # checked once here, not once per case (every row would be bad_input)
        from recopt.optimizer.solve import check_time_limit

        check_time_limit(args.time_limit)
    return BatchOptions(optimize=optimize, free=tuple(free) if free else None,
                        simulate=bool(args.simulate or run.get("simulate", False)),
                        stages=stages, certify=args.certify,
                        time_limit=args.time_limit, units=args.units)


def _refuse_optimizer_flags(args, run: dict) -> None:
    """ProblemError for a flag or ``[run]`` key that sets up each case's optimization, in a
    batch that optimizes nothing: it would be ignored."""
    from recopt.problem import ProblemError

    for flag, value in (("--free", args.free), ("--certify", args.certify or None),
                        ("--time-limit", args.time_limit), ("[run] free", run.get("free"))):
        if value is not None:
            raise ProblemError(flag, value, "only with --optimize OBJECTIVE (or [run] "
                               "optimize)")


def _free_variables(free):
    """The optimizer's free variables as a list (``--free`` or ``[run] free``, comma- or
    space-separated), or None; ProblemError for one the optimizer does not know."""
    from recopt.problem import ProblemError

    if free is None:
        return None
    free = list(comma_list(free))
    bad = [f for f in free if f not in _FREE]
    if bad:
        raise ProblemError("[run] free", free, f"each one of {', '.join(_FREE)}")
    return free


def _stage_count(stages):
    """``--stages`` (or ``[run] stages``), checked: None or a whole number of stages."""
    from recopt.problem import ProblemError
    from recopt.procedure import MAX_OPERATING_STAGES

    if stages is not None and (isinstance(stages, bool) or not isinstance(stages, int)
                               or not 1 <= stages <= MAX_OPERATING_STAGES):
        raise ProblemError("--stages", stages,
                           f"a whole number from 1 to {MAX_OPERATING_STAGES}")
    return stages


def _batch_summary_text(summary) -> str:
    """The human-readable summary of a finished batch: throughput, verdict counts, files."""
    where = (f"Dask scheduler {summary.workers}" if isinstance(summary.workers, str)
             else "this process" if summary.workers == 0
             else f"{summary.workers} worker process{'es' if summary.workers > 1 else ''}")
    lines = [f"{summary.ran} cases in {summary.seconds:.2f} s: {summary.rate:,.0f} cases/s "
             f"on {where}"]
    if summary.skipped:
        lines.append(f"resumed: {summary.skipped} cases already finished were skipped")
    lines.append(f"{summary.ran - summary.failed - summary.infeasible} feasible, "
                 f"{summary.infeasible} infeasible, {summary.failed} failed "
                 "(see the status and reason columns)")
    lines.append("written: " + ", ".join(summary.outputs))
    return "\n".join(lines)


def run_envelope(args) -> int:
    """Run ``recopt envelope``."""
    from recopt.batch.envelope import envelope, plot_envelope
    from recopt.output.cautions import envelope_mach_note
    from recopt.output.files import PLOT_EXTENSIONS, check_outputs

    problem = load_from_args(args)
    if args.model == "closed-form":
        refuse_trajectory_options(args, atmosphere_default="standard")
    over, free = _envelope_grids(args)
    # before the envelope is solved, not after it: the outputs are written last
    check_outputs([("--csv", args.csv, (".csv",)), ("--plot", args.plot, PLOT_EXTENSIONS)],
                  inputs=(args.problem,))
    res = envelope(problem, over, optimal=not args.no_optimal, density=args.density,
                   max_stages=args.max_stages, free=free, model=args.model,
                   dive_angle=args.dive_angle, atmosphere=args.atmosphere,
                   hardware=args.hardware, progress=args.progress)
    mach = envelope_mach_note(res.rows, res.keys, problem)
    if mach is not None:
        res.notes.append(mach)
    res = res.in_units(args.units)
    written = []
    if args.csv:
        write_atomic(args.csv, lambda tmp: res.table.to_csv(tmp, index=False))
        written.append(args.csv)
    if args.plot:
        written.append(plot_envelope(res, args.plot))
    if args.json:
        emit(json_text({**res.to_dict(), "written": written}, indent=2))
    else:
        emit(_envelope_text(res, written))
    ok = all(r["equal_alpha_q0"] == r["equal_alpha_q0"] for r in res.rows)
    sys.stdout.flush()
    return EXIT_OK if ok else EXIT_INFEASIBLE


def _envelope_grids(args):
    """The checked ``--over`` grids and ``--free`` variables of ``recopt envelope``."""
    from recopt.batch.envelope import parse_over
    from recopt.problem import ProblemError

    over = [parse_over(o) for o in args.over]
    if len(over) > 2:
        raise ProblemError("--over", args.over, "at most two grids (x axis and curves)")
    if len({k for k, _ in over}) != len(over):
        raise ProblemError("--over", args.over, "each key at most once")
    if args.free is not None and args.no_optimal:
        # the free variables are the optimal design's: without it they would be ignored
        raise ProblemError("--free", ",".join(args.free), "not with --no-optimal (the free "
                           "variables of the optimal design)")
    free = comma_list(args.free or ["alpha"])
    bad = [f for f in free if f not in ("alpha", "drag_area")]
    if bad:
        raise ProblemError("--free", ",".join(free), "each one of alpha, drag_area")
    return over, free


def _envelope_text(res, written: list) -> str:
    """The envelope as a table in ``res.units``, its notes and the files written."""
    from recopt import output
    from recopt.batch.envelope import axis_unit
    from recopt.units import label

    headers = [k + (f" [{axis_unit(k, res.units)}]" if axis_unit(k, res.units) else "")
               for k in res.keys]
    q_unit = label("pressure", res.units)
    headers += [f"rho [{label('density', res.units)}]", f"equal-alpha q0 [{q_unit}]", "N",
                "binding"]
    if res.optimal:
        headers += [f"optimal q0 [{q_unit}]", "N", "binding", "status"]
    if res.trajectory:
        headers += [f"trajectory q0 [{q_unit}]", "status"]
    rows = [_envelope_row(res, r) for r in res.rows]
    text = [f"Deployment envelope: {res.problem}", *(f"  {n}" for n in res.notes), "",
            output.format_table(headers, rows)]
    if written:
        text += ["", "written: " + ", ".join(written)]
    return "\n".join(text)


def _envelope_row(res, r: dict) -> list:
    """One envelope point's cells, in the columns of :func:`_envelope_text`."""
    # ten significant figures: a grid point of up to ten digits reads as it was given
    cells = [f"{r[k]:,.10g}" for k in res.keys]
    # six significant digits, as every other density: a fixed point would show the air high
    # above a balloon or a probe test as 0.000011 or 0.000000
    cells += ["-" if r["density"] is None else f"{r['density']:.6g}",
              _q(r["equal_alpha_q0"]), str(r["equal_alpha_N"] or "-"),
              r["equal_alpha_binding"] or "-"]
    if res.optimal:
        cells += [_q(r["optimal_q0"]), str(r["optimal_N"] or "-"),
                  r["optimal_binding"] or "-", r["optimal_status"]]
    if res.trajectory:
        cells += [_q(r["trajectory_q0"]), r["trajectory_status"]]
    return cells


def _q(v):
    return "-" if v is None or v != v else f"{v:.2f}"
