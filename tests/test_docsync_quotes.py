"""The numbers the pages quote from recopt's output are the numbers it prints now.

Each quote is a phrase of a page (README.md or docs/*.md) with its quoted numbers written
``{}``, and what recopt answers for each: values of the ``--json`` of the commands the page
names, and their exit codes. The test finds the phrase on the page (whitespace collapsed),
runs the commands in this process and compares every number with the digits the page shows:
the reference values are the page's own, and the tolerance, half a unit of the last digit
shown, is the page's rounding. The page's tables of numbers are compared cell by cell the
same way. Only commands that answer in milliseconds are here (the closed form, its
optimizer, the simulator); the Monte Carlo and trajectory-optimizer figures are not.
"""

import json
import math
import re
from functools import cache

import pytest

from helpers import ROOT, cli
from recopt.core import staging

NUMBER = r"([-+]?(?:\d[\d,]*)?\.?\d+)"
RPV, LOW_G, CREW, AFFDL = (f"problems/{n}.toml" for n in
                           ("rpv_class1", "low_g", "crew_escape", "rpv_class1_affdl"))
PAYLOAD = "docs/examples/payload_si.toml"
COMPUTED = "parachute.shock_factor=computed"


@cache
def _page(name):
    return " ".join((ROOT / name).read_text(encoding="utf-8").split())


@cache
def run(*argv):
    """(the --json of ``recopt ARGV``, its exit code); each command runs once per process."""
    done = cli(*argv, "--json")
    assert done.returncode in (0, 1), f"recopt {' '.join(argv)}: {done.stderr[-500:]}"
    return json.loads(done.stdout), done.returncode


def _off(text, value):
    """Whether ``value`` is not what the page's ``text`` shows, to the digits it shows."""
    quoted = float(text.replace(",", ""))
    digits = len(text.partition(".")[2])
    return not abs(value - quoted) <= 0.5 * 10.0 ** -digits + 1e-12 * abs(quoted)


def _stage(d, n, key):
    return d["stages"][n - 1][key]


def _constraint(d, name, key):
    return next(c[key] for c in d["constraints"] if c["name"] == name)


def _over_dll(d):
    """The stages whose opening load a flight's load check finds above DLL."""
    return [s["stage"] for s in d["load_check"]["stages"] if not s["met"]]


def _quick_start(_):
    d, code = run("design", RPV)
    return [d["q0"], _stage(d, 3, "drag_area"), d["altitude_loss"],
            -_constraint(d, "max_altitude_loss", "margin"), code]


def _rpv_row(_):
    d, _ = run("design", RPV)
    return [d["q0"], *(s["drag_area"] for s in d["stages"]), _stage(d, 1, "t"),
            _stage(d, 2, "t"), d["altitude_loss"]]


def _both_classes(_):
    d, _ = run("design", "problems/rpv_both_classes.toml")
    return [d["required_operating_stages"], _constraint(d, "operating_stages", "limit")]


def _low_g_row(_):
    d, _ = run("design", LOW_G)
    split = set(d["stages_per_parachute"])  # the page's one N_m stands for every parachute
    return [d["operating_stages"], d["parachute_stages"],
            split.pop() if len(split) == 1 else math.nan]


def _crew_row(_):
    d, _ = run("design", CREW)
    return [_stage(d, 2, "drag_area"), d["total_time"], d["altitude_loss"]]


def _affdl(_):
    d, _ = run("design", AFFDL)
    return [_stage(d, 1, "load"), _stage(d, 2, "load"),
            _constraint(d, "design_limit_load", "limit"), d["altitude_loss"]]


def _design_row(_):
    d, code = run("design", RPV)
    return [-_constraint(d, "max_altitude_loss", "margin"), code]


def _optimize_row(_):
    d, code = run("optimize", RPV, "--objective", "q0")
    return [d["value"], code]


def _simulate_row(_):
    d, code = run("simulate", RPV, "--compare-dive-angles", "90,25", "--atmosphere", "standard")
    vertical, dive = d["cases"]
    return [vertical["final"]["altitude_loss"], dive["final"]["altitude_loss"],
            *_over_dll(vertical), code]


def _tutorial_design(_):
    d, _ = run("design", PAYLOAD, "--units", "si")
    return [d["operating_stages"], _stage(d, 1, "alpha"), _stage(d, 1, "drag_area"),
            _stage(d, 1, "t"), _stage(d, 2, "drag_area"), d["altitude_loss"]]


def _tutorial_optimize(_):
    d, _ = run("optimize", PAYLOAD, "--objective", "altitude", "--units", "si")
    return [d["value"], d["baseline"]["altitude_loss"]]


def _tutorial_flight(_):
    flown, code = run("simulate", PAYLOAD, "--units", "si", "--atmosphere", "standard")
    designed, _ = run("design", PAYLOAD, "--units", "si")
    over = _over_dll(flown)
    check = flown["load_check"]
    return [*over, flown["stages"][over[0] - 2]["q"], _stage(designed, over[0] - 1, "q_disreef"),
            check["stages"][over[0] - 1]["load"] / 1e3, check["design_limit_load"] / 1e3, code,
            flown["final"]["altitude_loss"], flown["closed_form"]["altitude_loss"]]


def _rpv_q0(_):
    d, _ = run("optimize", RPV, "--objective", "q0")
    free = d["without_final_canopy"]
    return [d["value"], *(s["alpha"] for s in d["stages"]), d["cutter_time"], d["gain"]["q0"],
            d["baseline"]["q0"], free["q0"], free["drag_area"][-1]]


def _low_g_savings(_):
    d, _ = run("optimize", LOW_G, "--stages", "auto")
    gain = {r["operating_stages"]: r["gain"]["altitude_loss"] for r in d["rows"]}
    # "then less with each N": the saving falls from N = 5 on
    falling = all(gain[n] > gain[n + 1] for n in range(5, 10))
    return [gain[4], 4, gain[5] if falling else math.nan, 5, gain[10], 10]


def _shock_factors(d):
    return [s["shock_factor"] for s in d["stages"]]


def _low_g_computed(_):
    d, _ = run("design", LOW_G, "--set", COMPUTED)
    given, _ = run("design", LOW_G)
    return [*_shock_factors(d), d["operating_stages"], _stage(d, 1, "drag_area"),
            _stage(d, 6, "drag_area"), _stage(d, 1, "alpha"), d["total_time"],
            d["altitude_loss"], given["altitude_loss"]]


def _low_g_overinflated(_):
    d, _ = run("design", LOW_G, "--set", COMPUTED, "--set", "inflation.overinflation=1.5")
    return [*_shock_factors(d), d["altitude_loss"]]


def _rpv_computed(_):
    d, _ = run("design", RPV, "--set", COMPUTED)
    opt, _ = run("optimize", RPV, "--objective", "q0", "--set", COMPUTED)
    given, _ = run("optimize", RPV, "--objective", "q0")
    return [*_shock_factors(d), opt["value"], given["value"], opt["altitude_loss"]]


def _rpv_overinflated(_):
    over = ("--set", COMPUTED, "--set", "inflation.overinflation=1.5")
    d, _ = run("design", RPV, *over)
    opt, _ = run("optimize", RPV, "--objective", "q0", *over)
    return [*_shock_factors(d), opt["value"]]


def _rpv_computed_procedure(_):
    d, _ = run("design", RPV, "--set", COMPUTED)
    return [d["q0"]]


def _stage_count_table(_):
    d, _ = run("design", LOW_G, "--stages", "all")
    first = d["rows"][0]
    return [first["N_m"], first["alpha"]]


def _exact_low_g_n4(_):
    d, _ = run("design", LOW_G, "--stages", "all")
    first = d["rows"][0]
    return [first["N"], first["alpha"], first["t_F"], first["z_F"]]


def _quote(page, phrase, answer, slow=False):
    return pytest.param(page, phrase, answer, id=f"{page}: {answer.__name__.strip('_')}",
                        marks=[pytest.mark.slow] if slow else [])


QUOTES = [
    _quote("README.md", "RPV Class I design (Sec. IV.A: q0 = {} psf, the existing {} ft^2 canopy, "
           "{} ft altitude loss, {} ft over the 7,000 ft limit, so it exits with code {}:",
           _quick_start),
    _quote("README.md", "| `problems/rpv_both_classes.toml` | Sec. IV.A, Classes I + II | "
           "N = {} > {}: infeasible", _both_classes),
    _quote("README.md", "| `problems/rpv_class1.toml` | Sec. IV.A, final preliminary design | "
           "q0 = {} psf, (C_D S) = {}, {}, {} ft^2, cutters at {} and {} s, z_N = {} ft |",
           _rpv_row),
    _quote("README.md", "| `problems/low_g.toml` | Sec. IV.B | N = {}, M = {}, N_m = {};",
           _low_g_row),
    _quote("README.md", "| `problems/crew_escape.toml` | Sec. IV.C | payload drag 7 ft^2, "
           "DAR-limited {} ft^2 second stage, {} s, {} ft |", _crew_row),
    _quote("README.md", "given by its hardware | two reefed stages open at {} and {} lbf "
           "against the {} lbf DLL; {} ft lost |", _affdl),
    _quote("README.md", "| design | `recopt design problems/rpv_class1.toml` | the report's "
           "final RPV design, {} ft over its altitude limit | {} |", _design_row),
    _quote("README.md", "| optimize | `recopt optimize problems/rpv_class1.toml --objective q0` "
           "| the largest q0 that meets every constraint: {} psf | {} |", _optimize_row),
    _quote("README.md", "--atmosphere standard` | the Class I design flown at 90 and 25 deg: "
           "{} and {} ft lost; flown vertically, stages {} and {} open above DLL | {} |",
           _simulate_row),
    _quote("docs/problem-files.md", "its two reefed stages open at {} and {} lbf against the "
           "{} lbf DLL, and it loses {} ft", _affdl),
    _quote("docs/tutorial.md", "The first prints the stage table ({} operating stages from "
           "Eq. 20, equal alpha {} from Eq. 19: a {} m^2 reefed stage disreefing at {} s into "
           "an {} m^2 canopy, {} m lost)", _tutorial_design),
    _quote("docs/tutorial.md", "the per-stage alphas that lose the least altitude ({} m "
           "against the equal-alpha {} m)", _tutorial_optimize),
    _quote("docs/tutorial.md", "stage {} opens at {} Pa instead of {} Pa, and its opening load "
           "X_S q (C_D S) is {} kN, over the {} kN DLL, so the command exits {} (the altitude "
           "loss is {} m instead of {} m)", _tutorial_flight),
    _quote("docs/optimize.md", "the largest q0 meeting every constraint is **{} psf** (alphas "
           "{}, {}, {}; the altitude limit binds, the 12 s cutter limit does not: {} s), {} % "
           "above the report's procedure done exactly (one reefed alpha, {} psf); without the "
           "canopy, {} psf with a {} ft^2 last stage.", _rpv_q0),
    _quote("docs/optimize.md", "save {} % (N = {}), {} % (N = {}), then less with each N down "
           "to {} % (N = {}) of the equal-alpha altitude loss", _low_g_savings),
    _quote("docs/inflation.md", "| low g | 1 | {} {} {} {} {} {} | N = {}, CDS {} ... {} ft^2, "
           "alpha {}, on the fills' timeline t_N = {} s, z_N = {} ft (8,835 ft with step "
           "openings; {} with X_S = 1.5)", _low_g_computed),
    _quote("docs/inflation.md", "| low g | 1.5 | {} {} {} {} {} {} | z_N = {} ft: still "
           "infeasible |", _low_g_overinflated),
    _quote("docs/inflation.md", "| RPV | 1 | {} {} {} (procedure) | `recopt optimize "
           "--objective q0`: the largest q0 meeting every constraint with the fills flown is "
           "{} psf (717.57 with step openings; {} with X_S = 1.5), its altitude loss {} ft |",
           _rpv_computed, slow=True),
    _quote("docs/inflation.md", "| RPV | 1.5 | {} {} {} (procedure) | largest q0 {} psf",
           _rpv_overinflated, slow=True),
    _quote("docs/inflation.md", "near X_S = 1 means q0 = {} psf, above the 748 psf required "
           "and infeasible by altitude", _rpv_computed_procedure),
    _quote("docs/errata.md", "recopt prints Eq. (30) at the exact alpha ({} at {}: `recopt "
           "design problems/low_g.toml --stages all`)", _stage_count_table),
    _quote("docs/errata.md", "the exact alpha for N = {} is {} and gives t_F = {} s, z_F = {} ft",
           _exact_low_g_n4),
    _quote("docs/report-examples.md", "The exact low-g alpha for N = {} is {} (Eq. 19; .9757 has "
           "been quoted for it), and it is .97554 that yields t_F = {} s and z_F = {} ft",
           _exact_low_g_n4),
]


@pytest.mark.parametrize("page, phrase, answer", QUOTES)
def test_quoted_numbers_are_recopts(page, phrase, answer):
    found = re.search(NUMBER.join(map(re.escape, phrase.split("{}"))), _page(page))
    assert found, f"{page} no longer says: {phrase}"
    values = answer(run)
    shown = found.groups()
    assert len(values) == len(shown), f"{page} quotes {shown}; recopt answers {values}"
    wrong = [(t, v) for t, v in zip(shown, values) if _off(t, v)]
    assert not wrong, (f"{page}: {phrase!r} quotes {shown}; recopt prints {values} "
                       f"(page, recopt: {wrong})")


def test_readme_eq20_comment():
    # README.md, Python API: the snippet's last line and the value its comment gives
    found = re.search(r"staging\.operating_stages\(748, 50, 1\.0, 6000, 1\.5, 16800\) +"
                      r"# Eq\. \(20\): " + NUMBER, _page("README.md"))
    assert found, "README.md's Python API no longer ends with the Eq. (20) call"
    value = staging.operating_stages(748, 50, 1.0, 6000, 1.5, 16800)
    assert not _off(found.group(1), value), f"the comment says {found.group(1)}, it is {value}"


def _table(page, title):
    """The rows of the first Markdown table after the line that starts with ``title``."""
    lines = (ROOT / page).read_text(encoding="utf-8").splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(title))
    rows = []
    for line in lines[start + 1:]:
        if line.startswith("|"):
            rows.append([c.strip() for c in line.strip("|").split("|")])
        elif rows:
            break
    return rows[0], rows[2:]  # the header; the rows under its |---| line


# docs/inflation.md's tables of the loads computed from the inflation: column -> JSON key
INFLATION_COLUMNS = {"CDS [ft^2]": "drag_area", "q open [psf]": "q_start", "t_f [s]": "fill_time",
                     "A": "ballistic_parameter", "R_m": "mass_ratio", "X1": "x1",
                     "X1 Pflanz": "x1_pflanz", "computed load [lbf]": "inflation_load",
                     "X_S q CDS [lbf]": "load"}


@pytest.mark.parametrize("path, title", [(RPV, "RPV Class I (Sec. IV.A, q0 ="),
                                         (LOW_G, "Low g (Sec. IV.B, N = 6")],
                         ids=["rpv_class1", "low_g"])
def test_inflation_tables_are_recopts(path, title):
    # docs/inflation.md: "`recopt design problems/rpv_class1.toml --set inflation.fill_constant=14`"
    assert "--set inflation.fill_constant=14`" in _page("docs/inflation.md")
    d, _ = run("design", path, "--set", "inflation.fill_constant=14")
    header, rows = _table("docs/inflation.md", title)
    assert len(rows) == len(d["stages"]), f"{len(rows)} rows for {len(d['stages'])} stages"
    wrong = []
    for row, stage in zip(rows, d["stages"]):
        for column, text in zip(header, row):
            key = INFLATION_COLUMNS.get(column)
            if key and _off(text, stage[key]):
                wrong.append(f"stage {stage['stage']} {column}: page {text}, "
                             f"recopt {stage[key]:.6g}")
    assert not wrong, f"docs/inflation.md's {title} table: {wrong}"


# docs/report-examples.md's trial steps: the symbol of each comment -> the design's JSON
TRIAL_VALUES = {"q0": lambda d: d["q0"], "t_DR2": lambda d: _stage(d, 2, "t"),
                "z": lambda d: d["altitude_loss"], "z_N": lambda d: d["altitude_loss"],
                "N": lambda d: d["operating_stages"]}


def _trial_steps():
    text = (ROOT / "docs" / "report-examples.md").read_text(encoding="utf-8")
    block = text.split("## The trial steps of Sec. IV.A", 1)[1].split("```")[1]
    return [line.partition("#") for line in block.splitlines() if line.startswith("recopt ")]


@pytest.mark.parametrize("command, comment", [(c, m) for c, _, m in _trial_steps()],
                         ids=[m.strip() for _, _, m in _trial_steps()])
def test_trial_steps_are_recopts(command, comment):
    quoted = re.findall(r"\b(q0|t_DR2|z_N|z|N) = " + NUMBER, comment)
    assert quoted, f"no number in the comment {comment!r}"
    d, _ = run(*command.split()[1:])
    wrong = [(key, text, TRIAL_VALUES[key](d)) for key, text in quoted
             if _off(text, TRIAL_VALUES[key](d))]
    assert not wrong, f"`{command.strip()}` # {comment.strip()}: (symbol, page, recopt) {wrong}"
