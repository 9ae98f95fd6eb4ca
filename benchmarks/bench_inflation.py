"""Benchmark of the opening loads from the inflation (not a test).

Run ``python benchmarks/bench_inflation.py``. Measures, in one run on this machine:

* the computed opening loads of a six-stage design (problems/low_g.toml, N = 6, M = 2; the
  [inflation] defaults): every stage's fill integrated with the simulator's dynamics,
  target <= 20 ms;
* the design procedure with ``shock_factor = "computed"`` (the fixed point) against the
  same procedure with the given X_S, the whole ``recopt.design(problem)`` call each,
  interleaved round by round; target: at most 10x in CPU time; and that call part by part (the
  first, middle and settling trials, the report of the design returned, and the rest:
  the iteration's own bookkeeping), each part timed in the same rounds;
* the accuracy that speed buys: the integrated X1 against Pflanz's closed form over
  A = 0.01..100, j = 1/2, 1, 2 (no gravity, constant density), and the fixed point's
  iterations.

Writes benchmarks/results/inflation.md.
"""

from __future__ import annotations

import datetime
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _machine import Results  # noqa: E402

import recopt  # noqa: E402
from recopt.inflation import fill_opening, opening_loads, pflanz_x1  # noqa: E402
from recopt.inflation.computed import _WarmDesigns, attach  # noqa: E402
from recopt.inflation.loads import effective_shock_factors  # noqa: E402
from recopt.inflation.model import InflationModel  # noqa: E402
from recopt.procedure import design  # noqa: E402
from recopt.procedure.flow import flow_chart  # noqa: E402


def rounds(fns, repeat, number):
    """Interleaved rounds: per function, the wall and CPU seconds per call of each round."""
    for fn in fns:
        fn()
    wall = [[] for _ in fns]
    cpu = [[] for _ in fns]
    for _ in range(repeat):
        for k, fn in enumerate(fns):
            t0, c0 = time.perf_counter(), time.process_time()
            for _ in range(number):
                fn()
            wall[k].append((time.perf_counter() - t0) / number)
            cpu[k].append((time.process_time() - c0) / number)
    return wall, cpu


def pflanz_error():
    worst, mass, rho, area, speed = 0.0, 1.0, 0.002, 10.0, 300.0
    for j in (0.5, 1.0, 2.0):
        for a in np.logspace(-2, 2, 21):
            t_f = 2.0 * mass / (rho * area * speed * a)
            _, canopy, _ = fill_opening(speed, 1e4, 0.0, area, t_f, j, weight=mass * 32.2,
                                        gravity=32.2, density=rho, include_gravity=False)
            x1 = canopy / (0.5 * rho * speed**2 * area)
            worst = max(worst, abs(x1 / pflanz_x1(a, j) - 1.0))
    return worst


def main() -> None:
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer rounds (run_all.py --quick)")
    args = parser.parse_args()
    repeat = 5 if args.quick else 15
    results = Results(__file__, "Opening loads from the inflation (recopt.inflation)")
    path = ROOT / "problems" / "low_g.toml"
    given = recopt.load_problem(path)
    computed = recopt.load_problem(path, ['parachute.shock_factor="computed"'])
    d = recopt.design(given)
    assert d.operating_stages == 6
    dc = recopt.design(computed)
    iterations = dc.inflation.iterations
    # the steady state of a long-running process: every CasADi Function the calls use
    # compiled to C (recopt.util.native) before timing, as it is after 512 calls anyway
    from recopt.util import native

    compiled = native.prepare()
    # the parts of the call: a middle trial at the converged X_S (one compiled call:
    # Eq. (19)'s alpha by Newton from the last trial's, the stages, the six fills, the
    # effective X_S), the first trial (the procedure's own alpha root, then one compiled
    # call for the fills with their slopes), the settling trial (the checked procedure and
    # its fills) and the report of the design returned
    model = computed.inflation or InflationModel()
    trial = given.with_values(shock_factor=tuple(s.shock_factor for s in dc.inflation.stages))
    light = design(trial, checked=False)
    warm = _WarmDesigns(None, model)
    warm(trial)
    assert warm.quick(trial, trial.shock_factor) is not None
    guess = computed.inflation_guess()
    first_trial = computed.with_values(shock_factor=guess, computed_shock_factor=False,
                                       inflation=None)

    def first():
        return _WarmDesigns(None, model).quick(computed, guess, True, lambda: first_trial)

    assert first() is not None
    flown = effective_shock_factors(light)[3]
    # the settling trial's checked procedure solves Eq. (19) from the last trial's alpha
    near = warm.alpha

    def checked():
        return flow_chart(trial, alpha_near=near)

    def report():
        d = checked()
        flown.timeline = False
        return attach(d, opening_loads(d, flown=flown), computed)

    (w_loads,), (c_loads,) = rounds([lambda: opening_loads(d)], repeat, 5)
    fns = {"given": lambda: recopt.design(given), "computed": lambda: recopt.design(computed),
           "quick": lambda: warm.quick(trial, trial.shock_factor),
           "fills": lambda: effective_shock_factors(light),
           "first": first,
           "checked": checked,
           "report": report}
    wall, cpu = rounds(list(fns.values()), repeat, 3)
    wall, cpu = dict(zip(fns, wall)), dict(zip(fns, cpu))
    w_given, w_comp, c_given = wall["given"], wall["computed"], cpu["given"]
    ratios = [b / a for a, b in zip(w_given, w_comp)]
    cpu_ratios = [b / a for a, b in zip(c_given, cpu["computed"])]
    loads_ms = statistics.median(w_loads) * 1e3
    ratio = statistics.median(ratios)
    cpu_given = statistics.median(c_given)
    units = {k: statistics.median(v) / cpu_given for k, v in cpu.items()}
    step_units, fill_units = units["quick"], units["fills"]
    # the computed-load call, part by part (CPU, in given-X_S procedures): the first trial,
    # the middle ones, the settling one, the report; what is left is the iteration's own
    # bookkeeping (each trial's problem, Anderson's least squares)
    parts = [("first trial: the procedure's alpha root, then one compiled call for its "
              "fills and their slopes", units["first"]),
             (f"{iterations - 2} middle trials: one compiled call each",
              (iterations - 2) * step_units),
             ("settling trial: the checked procedure (its alpha root from the last trial's) "
              "and the fills",
              units["checked"] + fill_units),
             ("report of the design returned: its loads and timeline from the fills flown, "
              "the constraints again", units["report"] - units["checked"])]
    total = statistics.median(cpu_ratios)
    parts.append(("the rest: the iteration's bookkeeping (trial problems, Anderson's step) "
                  "and what the parts cost more within the call than alone",
                  total - sum(v for _, v in parts)))
    err = pflanz_error()

    lines = [
        f"Run {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M UTC}. **Loaded "
        "machine** unless the machine lines show a load near 0 (other jobs share the cores); "
        "the ratios are taken within one run, round by round, and the CPU-time columns are "
        "less affected than wall time.", "",
        "## Computed loads of a six-stage design", "",
        "problems/low_g.toml (N = 6, M = 2), the [inflation] defaults (n = 14, j = 1, C_k = 1, "
        "D0 from C_D0 = 0.544): `opening_loads(design)`, every stage's fill marched with "
        "the simulator's equations (fixed Runge-Kutta steps), all stages in one compiled "
        "call. "
        f"Median of {repeat} rounds of 5 calls.", "",
        "| what | wall ms, median (best) | CPU ms, median | target |", "|---|---|---|---|",
        f"| computed loads, 6 stages | {loads_ms:.2f} ({min(w_loads) * 1e3:.2f}) | "
        f"{statistics.median(c_loads) * 1e3:.2f} | <= 20 ms: "
        f"{'met' if loads_ms <= 20.0 else 'missed'} |", "",
        "## The design procedure: computed loads against the given X_S", "",
        "The whole `recopt.design(problem)` call on the same problem file, given X_S = 1.5 "
        "against `shock_factor = \"computed\"` (the fixed point design -> loads -> X_S per "
        f"stage -> design, {iterations} iterations here to a relative change of X_S below "
        f"1e-10), interleaved round by round with the parts of the call, {repeat} "
        f"rounds of 3 calls each; {compiled} CasADi Function(s) compiled to C before timing "
        "(`recopt.util.native.prepare`).", "",
        "| call | wall ms, median (best) | CPU ms, median | CPU, in given-X_S procedures |",
        "|---|---|---|---|",
        f"| given X_S: `design(problem)` | {statistics.median(w_given) * 1e3:.3f} "
        f"({min(w_given) * 1e3:.3f}) | {cpu_given * 1e3:.3f} | 1 |",
        f"| computed loads: `design(problem)` | {statistics.median(w_comp) * 1e3:.2f} "
        f"({min(w_comp) * 1e3:.2f}) | {statistics.median(cpu['computed']) * 1e3:.2f} | "
        f"{statistics.median(cpu_ratios):.1f} |",
        f"| a middle trial, one compiled call (`_WarmDesigns.quick`) | "
        f"{statistics.median(wall['quick']) * 1e3:.3f} | "
        f"{statistics.median(cpu['quick']) * 1e3:.3f} | {step_units:.2f} |",
        f"| the fills of a designed trial (`effective_shock_factors`) | "
        f"{statistics.median(wall['fills']) * 1e3:.3f} | "
        f"{statistics.median(cpu['fills']) * 1e3:.3f} | {fill_units:.2f} |", "",
        f"**Ratio computed / given, median of the per-round ratios: {ratio:.1f}x wall, "
        f"{total:.1f}x CPU. Target <= 10x (CPU: wall time counts the other jobs that share "
        f"the cores): {'met' if total <= 10.0 else 'missed'}.** "
        f"Where it goes, the {iterations} iterations part by part (CPU, in given-X_S "
        "procedures, each part timed in the same rounds):", "",
        "| part | CPU, in given-X_S procedures |", "|---|---|",
        *[f"| {what} | {v:.2f} |" for what, v in parts], "",
        "## Accuracy bought", "",
        f"Integrated X1 against Pflanz's closed form X1(A, j), no gravity, constant density, "
        f"A = 0.01..100 (21 values per j), j = 1/2, 1, 2: largest relative difference "
        f"{err:.1e} (docs/inflation.md documents 1e-6; docs/theory.md, \"The fill, integrated\").",
        "",
    ]
    results.write(lines)


if __name__ == "__main__":
    main()
