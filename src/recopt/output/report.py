"""The design review report: one self-contained HTML file (and a PDF through Chromium).

:func:`build_report` gathers everything a review board reads (the inputs with units and
where each came from, every constraint with its margin and verdict, the stage table and
cutter delays, the optimum beside the report's equal-alpha design, the simulated flight,
the opening forces, the envelope, the ideal N -> infinity limits, and how to reproduce
the run) into a context; :func:`render_html` fills the Jinja2 template shipped with the
package (``templates/report.html.j2``). Figures are inline SVG with the glyphs drawn as
paths, and the page has no script, no external font, style sheet or image: it opens the
same offline, in a browser or printed.
"""

from __future__ import annotations

import contextlib
import datetime
import hashlib
import math
import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from recopt.errors import ProblemError

__all__ = ["Report", "build_report", "render_html", "print_pdf", "find_chromium",
           "SIMULATE_SETTINGS"]

#: --simulate SETTING=VALUE: the settings of :func:`recopt.simulator.simulate` it may change
SIMULATE_SETTINGS = {"dive_angle": float, "atmosphere": str, "fill_constant": float,
                     "fill_exponent": float, "trigger": str}

#: (table, key) of the problem file -> (Problem attribute, unit kind) shown as read
_READ = {
    ("deployment", "dynamic_pressure"): ("deployment_q", "pressure"),
    ("deployment", "weight"): ("weight", "force"),
    ("deployment", "altitude"): ("deployment_altitude", "length"),
    ("final", "dynamic_pressure"): ("final_q", "pressure"),
    ("final", "altitude"): ("final_altitude", "length"),
    ("limits", "design_limit_load"): ("design_limit_load", "force"),
    ("limits", "max_operating_stages"): ("max_operating_stages", "dimensionless"),
    ("limits", "max_parachute_stages"): ("max_parachute_stages", "dimensionless"),
    ("limits", "min_drag_area_ratio"): ("min_drag_area_ratio", "dimensionless"),
    ("limits", "max_cutter_time"): ("max_cutter_time", "time"),
    ("limits", "max_time"): ("max_time", "time"),
    ("limits", "max_altitude_loss"): ("max_altitude_loss", "length"),
    ("limits", "max_snatch_load"): ("max_snatch_load", "force"),
    ("parachute", "shock_factor"): ("shock_factor", "dimensionless"),
    ("parachute", "payload_drag_area"): ("payload_drag_area", "area"),
    ("parachute", "final_drag_area"): ("final_drag_area", "area"),
    ("atmosphere", "density"): ("density", "density"),
    ("atmosphere", "gravity"): ("gravity", "acceleration"),
}


#: a unit in brackets in a schema description, "[psf]"
_UNIT_NOTE = re.compile(r"\s*\[(psf|lbf|ft|ft\^2|s|slug/ft\^3|ft/s\^2|ft/s|lbf/ft)\]")


@dataclass
class Report:
    """A built report: the template's context, the HTML and the verdict."""

    context: dict
    html: str
    feasible: bool  #: the design's verdict (the exit code follows it, as ``recopt design``)
    notes: list = field(default_factory=list)  #: what was left out and why


def _fmt(value, digits=2):
    if value is None:
        return "-"
    if isinstance(value, (int,)) and not isinstance(value, bool):
        return f"{value:,d}"
    if isinstance(value, float):
        if not math.isfinite(value):
            return "-"
        return f"{value:,.{digits}f}"
    return str(value)


def _quantity(value, kind, units, digits=2):
    from recopt.units import convert, label

    if value is None:
        return "-"
    if isinstance(value, tuple):
        return ", ".join(_quantity(v, kind, units, digits) for v in value)
    unit = label(kind, units)
    number = _fmt(float(convert(float(value), kind, units)), digits)
    return number if unit == "-" else f"{number} {unit}"


def _inputs(problem, file_data, overrides, units, design=None):
    """One row per key of the problem schema: value given, value read, source. The read
    value is the one ``design`` uses, where the design works it out rather than reads it
    (q0 of ``deployment_q`` "alpha" or "final_drag_area", shock factors "computed")."""
    from recopt.problem import SCHEMA

    rows = []
    set_keys = {(t, k) for t, k, _ in overrides}
    for table, keys in SCHEMA.items():
        for key, spec in keys.items():
            description = spec[-1]
            if (table, key) in set_keys:
                source = "--set"
                given = [v for t, k, v in overrides if (t, k) == (table, key)][-1]
            elif key in file_data.get(table, {}):
                source, given = "file", file_data[table][key]
            else:
                source, given = "default", None
            read = "-"
            if (table, key) in _READ:
                attribute, kind = _READ[(table, key)]
                value = getattr(problem, attribute, None)
                digits = 6 if kind in ("density", "dimensionless") else 2
                if kind == "dimensionless" and isinstance(value, int):
                    read = str(value)
                elif value is not None:
                    read = _quantity(value, kind, units, digits)
            elif table == "inflation" and problem.inflation is not None:
                read = _inflation_read(problem.inflation, key, units)
            elif table == "design":
                value = getattr(problem.design, key, None)
                read = "-" if value is None else str(list(value) if isinstance(value, tuple)
                                                      else value)
            read = _worked_out(table, key, problem, design, units) or read
            if source == "default" and read == "-":
                continue  # an optional key left out: nothing to review
            rows.append({"table": table, "key": key, "given": "-" if given is None
                         else _given_text(given), "read": read, "source": source,
                         # the unit is the "read" column's (report or SI)
                         "description": _UNIT_NOTE.sub("", description)})
    return rows


def _given_text(value) -> str:
    """A value of the problem file as its TOML writes it: an inline table as
    ``{ reefed = 8.0, disreef = 4.0 }``, not Python's ``{'reefed': 8.0, ...}``."""
    def inner(v):  # a string inside a table or a list keeps its quotes
        return f'"{v}"' if isinstance(v, str) else _given_text(v)

    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {inner(v)}" for k, v in value.items()) + " }"
    if isinstance(value, list):
        return "[" + ", ".join(inner(v) for v in value) + "]"
    return str(value)


def _inflation_read(model, key, units) -> str:
    """The value an ``[inflation]`` key is read as (one value, one per stage or parachute
    stage, or reefed and disreef ones), in ``units``; "-" for none."""
    from recopt.inflation.model import INFLATION_KEYS, STAGE_VALUE_KINDS

    kind = {"diameters": "length", "positive": "dimensionless",
            "stage_values": STAGE_VALUE_KINDS.get(key, "dimensionless")}.get(
        INFLATION_KEYS[key][0], INFLATION_KEYS[key][0])
    value = getattr(model, key, None)
    if key == "drag_coefficient" and model.nominal_diameter is not None:
        value = None  # D0 is given: C_D0 is not used

    def one(v):
        return f"{v:g}" if kind == "dimensionless" else _quantity(v, kind, units)
    if value is None:
        return "-"
    if isinstance(value, dict):
        return ", ".join(f"{role} {one(v)}" for role, v in value.items())
    if isinstance(value, tuple):
        return ", ".join(one(v) for v in value)
    return one(value)


def _worked_out(table, key, problem, design, units):
    """The design's own value of a key it works out, or None where it uses the file's
    (or no design is given)."""
    if design is None:
        return None
    if (table, key) == ("deployment", "dynamic_pressure") and design.q0 != problem.deployment_q:
        return (f"{_quantity(design.q0, 'pressure', units)} (deployment_q = "
                f"{problem.design.deployment_q})")
    if (table, key) == ("parachute", "shock_factor") and problem.computed_shock_factor:
        # one stage's effective X_S is a float, several stages' a tuple
        return "computed: " + ", ".join(
            f"{x:.4f}" for x in design.problem.shock_factors(design.operating_stages))
    return None


def _constraints(design, units):
    from recopt.output.text import constraint_rows

    return constraint_rows(design, units)


def _stage_table(design, units):
    from recopt.output.text import stage_table_cells

    return stage_table_cells(design.rows(), units)


def _flight(design, settings, units):
    import warnings

    from recopt.output.plots import figure_svg, trajectory_figure
    from recopt.simulator import simulate
    from recopt.simulator.inputs import inflation_setting
    from recopt.units import text
    from recopt.util.finite import say

    fills = inflation_setting(design.problem, settings.get("fill_constant"),
                              settings.get("fill_exponent", 1.0),
                              ("--simulate fill_constant", "--simulate fill_exponent"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        flight = simulate(design, **settings, **fills)
    fig = trajectory_figure(flight, units, speed=True)
    events = [{"stage": s.stage, "trigger": s.end_trigger,
               "t": f"{s.t_end:.3f}", "altitude": _quantity(s.altitude_end, "length", units, 0),
               "q": _quantity(s.q_end, "pressure", units),
               "speed": _quantity(s.speed_end, "velocity", units, 1),
               "peak_load": _quantity(s.peak_load, "force", units, 0),
               "mach": say(s.mach_max, ".3f", otherwise="-")} for s in flight.stages]
    return {"svg": figure_svg(fig), "events": events, "success": flight.success,
            "message": text(flight.message, units),
            "warnings": [text(w, units) for w in flight.warnings],
            "settings": _settings_text(flight.settings)}


#: the simulator's fill options, which it flies only with a fill constant of its own
_FILL_OPTIONS = ("fill_exponent", "fill_diameter", "drag_coefficient")


def _settings_text(settings) -> str:
    """The simulated flight's settings, those it flew: a step-drag flight or the
    problem's [inflation] fills leave the simulator's own fill options unused."""
    unused = _FILL_OPTIONS if settings.get("fill_constant") is None else ()
    return ", ".join(_setting(k, v) for k, v in settings.items()
                     if v is not None and k != "final_q" and k not in unused)


def _setting(key, value) -> str:
    """One setting of the simulated flight, with its unit."""
    if key == "inflation":  # the model's parameters are the inputs' and the chart's
        return "the fills of the problem's [inflation] table"
    unit = {"dive_angle": " deg", "deployment_time": " s"}.get(key, "")
    return f"{key} = {value:g}{unit}" if isinstance(value, float) else f"{key} = {value}{unit}"


def _opening_forces(design, units):
    """The opening-force chart where the problem has an [inflation] table, else None."""
    if getattr(design.problem, "inflation", None) is None:
        return None
    from recopt.output.load_chart import opening_force_figure
    from recopt.output.plots import figure_svg

    return {"svg": figure_svg(opening_force_figure(design, units))}


def _envelope(problem, over, units):
    from recopt.batch.envelope import envelope
    from recopt.output.cautions import envelope_mach_note
    from recopt.output.plots import envelope_figure, figure_svg
    from recopt.units import text

    res = envelope(problem, over)
    mach = envelope_mach_note(res.rows, res.keys, problem)
    if mach is not None:
        res.notes.append(mach)
    res = res.in_units(units)
    return {"svg": figure_svg(envelope_figure(res)), **_envelope_table(res),
            "notes": [text(n, units) for n in res.notes]}


def _envelope_table(res) -> dict:
    """The envelope table's header labels and rows, in ``res.units``."""
    from recopt.output.plots import binding_label, has_q0
    from recopt.units import label

    def binding(r, prefix):
        text = r.get(f"{prefix}_binding") or ""
        # a point with no q0 holds the reason, a sentence, where the binding names are
        return binding_label(text) if has_q0(r.get(f"{prefix}_q0")) else text or "-"

    # every grid key's value, the curves' too: a second grid repeats each x value; six
    # significant digits, so that a ratio or a converted grid value keeps its digits
    rows = [{"keys": [f"{r[k]:,.6g}" for k in res.keys], "equal": _fmt(r["equal_alpha_q0"]),
             "equal_binding": binding(r, "equal_alpha"),
             "optimal": _fmt(r.get("optimal_q0")),
             "optimal_binding": binding(r, "optimal")}
            for r in res.rows]
    return {"rows": rows, "labels": [res.axis_label(k) for k in res.keys],
            "q_unit": label("pressure", res.units)}


def _default_envelope(problem):
    """Deployment altitude from half to one and a half times ALT_0, above ALT_F: 5 points."""
    lo = 0.5 * problem.deployment_altitude
    if problem.final_altitude is not None:
        lo = max(lo, problem.final_altitude + 0.1 * problem.deployment_altitude)
    hi = 1.5 * problem.deployment_altitude
    if not hi > lo:
        return None
    return [("deployment.altitude", [lo + (hi - lo) * i / 4 for i in range(5)])]


def _comparison(baseline, optimum, units):
    """Rows of the optimal design beside the report's equal-alpha design."""
    from recopt.output.text import drag_area_text
    from recopt.records import reefing_needed
    from recopt.units import label

    def q(d, attr, kind, digits=2):
        return _quantity(getattr(d, attr), kind, units, digits)

    def delay(d):  # a design that reefs nothing has no cutter, not one at 0 s
        return "no cutter" if reefing_needed(d) is False else q(d, "cutter_time", "time")

    rows = [("q0", q(baseline, "q0", "pressure"), q(optimum, "q0", "pressure")),
            ("total time t_N", q(baseline, "total_time", "time"),
             q(optimum, "total_time", "time")),
            ("altitude loss z_N", q(baseline, "altitude_loss", "length", 0),
             q(optimum, "altitude_loss", "length", 0)),
            ("longest cutter delay", delay(baseline), delay(optimum)),
            ("alphas", ", ".join(f"{a:.4f}" for a in baseline.stages.alpha),
             ", ".join(f"{a:.4f}" for a in optimum.stages.alpha)),
            # as the stage tables show them: a stage shrunk to no canopy is not "0.00"
            (f"drag areas [{label('area', units)}]",
             ", ".join(drag_area_text(float(x))
                       for x in _conv_all(baseline.stages.drag_area, units)),
             ", ".join(drag_area_text(float(x))
                       for x in _conv_all(optimum.stages.drag_area, units))),
            ("feasible", "yes" if baseline.feasible else "no",
             "yes" if optimum.feasible else "no")]
    return [{"what": a, "baseline": b, "optimum": c} for a, b, c in rows]


def _conv_all(values, units):
    from recopt.units import convert

    return [convert(float(v), "area", units) for v in values]


#: each limit of the Monte Carlo's end state: the event that violates it, the limit's kind
#: each end-state limit's event, its unit kind and most decimals (those of the limit's
#: constraint row, trailing zeros left off: a q_F of 0.8 psf is "0.8 psf", not "1 psf")
_LIMIT_EVENTS = {"final_q": ("final q above q_F", "pressure", 2),
                 "max_altitude_loss": ("altitude loss above its limit", "length", 0),
                 "final_altitude": ("final altitude below ALT_F", "length", 0),
                 "max_time": ("total time above t_F", "time", 2)}


def _limit_text(value, kind, units, digits) -> str:
    """A limit as given: at most ``digits`` decimals, trailing zeros left off."""
    number, _, unit = _quantity(value, kind, units, digits).partition(" ")
    if "." in number:
        number = number.rstrip("0").rstrip(".")
    return f"{number} {unit}" if unit else number


def _montecarlo(design, samples, dispersions, seed, units):
    """Percentiles of the opening loads, altitude loss, time and final q over samples."""
    from recopt.montecarlo import PERCENTILES, run_montecarlo
    from recopt.montecarlo.robust import breaks_a_limit
    from recopt.units import label, text

    r = run_montecarlo(design, dispersions, samples=samples, seed=seed, workers=0).to_dict()
    keys = ("mean", "p50", "p90", "p99", "p99865")

    def row(what, summary, kind, digits):
        return {"what": f"{what} [{label(kind, units)}]",
                "values": [_quantity(summary[k], kind, units, digits).split(" ")[0]
                           if summary[k] is not None and math.isfinite(summary[k]) else "-"
                           for k in keys]}

    rows = [row(f"opening load, stage {s['stage']}", s["load"], "force", 0)
            for s in r["stages"]]
    rows += [row("altitude loss z_N", r["altitude_loss"], "length", 0),
             row("total time t_N", r["total_time"], "time", 2),
             row("final q", r["final_q"], "pressure", 2)]

    def chance(p, ci):
        return f"{100 * p:.2f} % (95 % CI {100 * ci[0]:.2f} - {100 * ci[1]:.2f} %)"

    dll = _quantity(r["design_limit_load"], "force", units, 0)
    exceed = [{"what": f"stage {s['stage']} load above DLL = {dll}",
               "p": chance(s["p_exceed"], s["p_exceed_ci"])} for s in r["stages"]]
    exceed.append({"what": f"any stage's load above DLL = {dll}",
                   "p": chance(r["any_stage"]["p_exceed"], r["any_stage"]["p_exceed_ci"])})
    for name, v in r["limits"].items():
        what, kind, digits = _LIMIT_EVENTS[name]
        exceed.append({"what": f"{what} = {_limit_text(v['limit'], kind, units, digits)}",
                       "p": chance(v["p_exceed"], v["p_exceed_ci"])})
    return {"samples": r["samples"], "seed": r["seed"], "model": r["model"],
            "columns": ["mean"] + [f"P{p:g}" for p in PERCENTILES], "rows": rows,
            "exceed": exceed, "dispersed": sorted(r["dispersions"]),
            "not_reached": r["not_reached"],
            "notes": [text(n, units) for n in r["notes"]],
            # the robust-design command, set by build_report where a sample breaks a limit
            "exceeds": breaks_a_limit(r), "robust": None}


def _version():
    from recopt import __version__

    return __version__


def _design_context(d, problem, path, file_data, parsed, units) -> dict:
    """The template's fields of the design: inputs, verdict, stage table, ideal limits."""
    from recopt.output.cautions import design_warnings
    from recopt.output.text import no_reefing_line
    from recopt.procedure.canopy import final_area_note
    from recopt.procedure.density import density_note
    from recopt.units import label, text

    return {
        "title": f"Recovery system design review: {problem.name}",
        "problem": problem.name, "description": file_data.get("problem", {})
        .get("description", ""), "source": str(path), "units": units,
        "unit_names": {k: label(k, units) for k in ("pressure", "force", "length", "area",
                                                      "time", "density", "velocity")},
        "feasible": d.feasible,
        "violations": [text(v, units) for v in d.violations],
        "diagnosis": [text(x, units) for x in d.diagnosis],
        "procedure": [text(x, units) for x in d.notes],
        # what recopt design prints beside its tables: its stderr warnings and its notes
        "warnings": design_warnings(d, units),
        "design_notes": [text(x, units) for x in (final_area_note(d), density_note(problem))
                         if x is not None],
        "summary": {
            "N": d.operating_stages, "M": d.parachute_stages,
            "q0": _quantity(d.q0, "pressure", units),
            "total_time": _quantity(d.total_time, "time", units),
            "altitude_loss": _quantity(d.altitude_loss, "length", units, 0),
            "final_q": _quantity(d.final_q, "pressure", units),
            "method": d.method},
        "inputs": _inputs(problem, file_data, parsed, units, d),
        "constraints": _constraints(d, units),
        "stages": _stage_table(d, units),
        # a cutter's clock starts when its own parachute deploys (Design.cutter_delays)
        "cutter_delays": [{"stage": i + 1, "t": f"{x:.2f}", "parachute": int(d.parachute[i])}
                          for i, x in enumerate(d.cutter_delays) if x is not None],
        "no_reefing": no_reefing_line(d),
        "ideal": {"time": _quantity(d.ideal_time, "time", units),
                  "altitude_loss": _quantity(d.ideal_altitude_loss, "length", units, 0),
                  "time_ratio": f"{d.total_time / d.ideal_time:.3f}"
                  if d.ideal_time and math.isfinite(d.ideal_time) else "-",
                  "altitude_ratio": f"{d.altitude_loss / d.ideal_altitude_loss:.3f}"
                  if d.ideal_altitude_loss and math.isfinite(d.ideal_altitude_loss) else "-"},
    }


def _optimum_context(r, objective, units) -> dict:
    """The template's fields of the optimum beside the equal-alpha design."""
    from recopt.optimizer import OBJECTIVES
    from recopt.units import text
    from recopt.util.finite import signed_percent

    # what the optimizer's column is, as recopt optimize titles its table and gain line
    if r.design is r.baseline:
        column, gain_note = "no solver point", "no solver point"
    elif r.success or r.limit_only:
        column, gain_note = "optimal", None
    else:
        column = "where the solver stopped (not a design to fly)"
        gain_note = "no feasible optimum; the table below is where the solver stopped"
    return {
        "column": column, "gain_note": gain_note,
        "objective": text(OBJECTIVES[objective], units),
        "status": r.status, "success": r.success, "message": text(r.message, units),
        "certified": {True: "yes", False: "NO", None: "not certified"}[r.certified]
        + (f" ({r.certified_by})" if r.certified_by else ""),
        # the optimizer's baseline, named as `recopt optimize` names it: with an existing
        # final canopy it is not the design of section 3
        "baseline": f"baseline ({r.baseline.method})",
        "comparison": _comparison(r.baseline, r.design, units),
        "stages": _stage_table(r.design, units),
        "gain": {k: signed_percent(v) for k, v in r.gain.items()},
        "active": [{"description": a["description"],
                    "cost": "-" if a["cost"] is None else
                    f"{a['cost']:+.6g} {a['cost_unit']}"} for a in r.active_in(units)],
    }


def build_report(path, overrides=(), units="report", objective=None, simulate=None,
                 envelope_over="default", montecarlo=None, seed=None, command=None,
                 dispersions=None, progress=False) -> Report:
    """Build the review report of the problem file ``path``.

    Parameters
    ----------
    path : str or Path
        The problem file.
    overrides : list of str
        ``TABLE.KEY=VALUE`` changes (the CLI's ``--set``), shown as the inputs' source.
    units : {"report", "si"}
    objective : str, optional
        Also optimize (:data:`recopt.optimizer.OBJECTIVES`) and show the optimum beside
        the equal-alpha design.
    simulate : dict, optional
        Settings of the simulated flight (:data:`SIMULATE_SETTINGS`); default vertical,
        constant density, step drag areas.
    envelope_over : list of (str, list), "default" or None
        Grid of the envelope (as ``recopt envelope --over``); "default": deployment
        altitude around ALT_0 (:func:`_default_envelope`); None: no envelope.
    montecarlo : int, optional
        Monte Carlo samples of the flown design's hardware (:mod:`recopt.montecarlo`,
        closed-form model) for the percentile table.
    seed : int, optional
        Seed of the random parts (default 0 for the Monte Carlo), recorded in the
        reproducibility block.
    dispersions : Dispersions, optional
        Of the Monte Carlo; default the problem's ``[dispersions]``.
    progress : bool or None
        A bar of the report's steps on stderr (None: when stderr is a terminal).
    command : str, optional
        The command line, recorded in the reproducibility block.
    """
    from recopt.problem import load_problem, parse_overrides, parse_toml, read_bounded
    from recopt.procedure import design as run_design
    from recopt.util.progress import steps

    _check_arguments(units, simulate, envelope_over)
    problem = load_problem(path, overrides)  # the path and the overrides checked first
    path = Path(path)
    raw = read_bounded(path)
    parsed = parse_overrides(overrides)
    file_data = parse_toml(raw, str(path))
    # design, flight and opening forces, and the optional steps asked for
    planned = 3 + sum(1 for x in (objective, envelope_over, montecarlo) if x)
    bar = steps(planned, "report", enabled=progress)
    notes = []
    with _step(bar, "design"):
        d = run_design(problem)
    ctx = _design_context(d, problem, path, file_data, parsed, units)
    ctx["optimum"], flown = None, d
    if objective is not None:
        with _step(bar, "optimize"):
            ctx["optimum"], flown = _optimum(problem, objective, d, units)
    with _step(bar, "flight"):
        from recopt.simulator.inputs import refuse_unflyable

        refuse_unflyable(flown, "no report written")
        ctx["flight"] = _flight(flown, dict(simulate or {}), units)
    with _step(bar, "opening forces"):
        ctx["flight"]["which"] = "optimal" if flown is not d else "baseline"
        ctx["opening_forces"] = _opening_forces_or_note(d, units, notes)
        over = _default_envelope(problem) if envelope_over == "default" else envelope_over
    with _step(bar, "envelope", counted=bool(envelope_over)):
        ctx["envelope"] = _envelope(problem, over, units) if over else None
    # the seed the Monte Carlo runs with (its default 0 when none is given); none without it
    used_seed = None if montecarlo is None else (0 if seed is None else seed)
    with _step(bar, "Monte Carlo", counted=bool(montecarlo)):
        ctx["montecarlo"] = (None if montecarlo is None else
                             _montecarlo(flown, montecarlo, dispersions, used_seed, units))
        if ctx["montecarlo"] and ctx["montecarlo"]["exceeds"]:
            from recopt.montecarlo.robust import robust_hint

            # the same dispersions: the file they were read from (None: the problem's own)
            given = None if dispersions is None else dispersions.source
            ctx["montecarlo"]["robust"] = robust_hint(path, objective, dispersions=given,
                                                      overrides=overrides)
        ctx["notes"] = notes
        ctx["reproduce"] = _reproduce(raw, path, command, used_seed, overrides)
    bar.close()
    return Report(context=ctx, html=render_html(ctx), feasible=d.feasible, notes=notes)


def _check_arguments(units, simulate, envelope_over) -> None:
    """ProblemError for an argument of :func:`build_report` that is none of those its
    docstring allows (an unknown unit system would be labelled as one)."""
    from recopt.units import check_system

    check_system(units)
    if simulate is not None and (not isinstance(simulate, dict)
                                 or not set(simulate) <= set(SIMULATE_SETTINGS)):
        raise ProblemError("simulate", simulate, "a dict of settings, each one of "
                           + ", ".join(SIMULATE_SETTINGS))
    if envelope_over in (None, "default"):
        return
    try:
        pairs = [(key, list(values)) for key, values in envelope_over]
    except (TypeError, ValueError):
        pairs = None
    if not pairs or not all(isinstance(key, str) for key, _ in pairs):
        raise ProblemError("envelope_over", envelope_over, 'a list of ("table.key", values) '
                           'pairs, "default" or None')


@contextlib.contextmanager
def _step(bar, name, counted=True):
    """A step of the report's progress bar: named while it runs, counted when done (if it
    is one of the planned steps)."""
    bar.set_description_str(f"report: {name}")
    yield
    if counted:
        bar.update()


def _optimum(problem, objective, d, units):
    """(the optimum's template fields, the design to fly: the optimum if found, else d)."""
    from recopt.optimizer import optimize
    from recopt.optimizer.sensitivity import limit_load_slope, slope_text

    r = optimize(problem, objective)
    context = _optimum_context(r, objective, units)
    slope = limit_load_slope(problem, r)
    context["dll_slope"] = None if slope is None else slope_text(slope, units)
    return context, r.design if r.success else d


def _opening_forces_or_note(d, units, notes):
    """The opening-force chart's fields, or None with a note if the inflation model
    refuses the design."""
    try:
        return _opening_forces(d, units)
    except (ValueError, ArithmeticError) as exc:
        notes.append(f"opening-force chart not drawn: {exc}")
        return None


def _reproduce(raw, path, command, seed, overrides) -> dict:
    """The reproducibility block: version, the file's hash, command, seed, date."""
    return {
        "version": _version(), "sha256": hashlib.sha256(raw).hexdigest(),
        "command": command or f"recopt report {path}", "seed": "-" if seed is None else seed,
        "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC"),
        "overrides": list(overrides)}


def render_html(context: dict) -> str:
    """The report's HTML from the package template (Jinja2, autoescaped; SVG kept)."""
    import jinja2

    env = jinja2.Environment(loader=jinja2.PackageLoader("recopt.output", "templates"),
                             autoescape=jinja2.select_autoescape(["html", "j2"]),
                             undefined=jinja2.StrictUndefined, trim_blocks=True,
                             lstrip_blocks=True)
    from markupsafe import Markup

    return env.get_template("report.html.j2").render(**context, Markup=Markup)


def find_chromium() -> str | None:
    """The Chromium executable on PATH (Debian's ``chromium``), or None."""
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        found = shutil.which(name)
        if found:
            return found
    return None


def chromium_command(executable, profile, *args) -> list:
    """Headless Chromium with no network side traffic, a throwaway profile, and ``args``."""
    return [executable, "--headless", "--no-sandbox", "--disable-gpu",
            "--disable-background-networking", "--disable-component-update", "--disable-sync",
            "--no-first-run", f"--user-data-dir={profile}", *args]


def print_pdf(html_path, pdf_path, timeout=120.0) -> str:
    """Print the HTML file to PDF with headless Chromium (RuntimeError if it cannot)."""
    exe = find_chromium()
    if exe is None:
        raise RuntimeError("no Chromium found (Debian: apt-get install chromium)")
    with tempfile.TemporaryDirectory(prefix="recopt-chromium-") as profile:
        tmp_pdf = Path(profile) / "report.pdf"
        cmd = chromium_command(exe, profile, "--no-pdf-header-footer",
                               f"--print-to-pdf={tmp_pdf}", Path(html_path).resolve().as_uri())
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
        if proc.returncode != 0 or not tmp_pdf.exists() or tmp_pdf.stat().st_size == 0:
            raise RuntimeError(f"Chromium did not print the PDF (exit {proc.returncode}): "
                               f"{proc.stderr.strip()[-300:]}")
        from recopt.output.files import write_atomic

        return write_atomic(pdf_path, lambda tmp: shutil.copyfile(tmp_pdf, tmp))
