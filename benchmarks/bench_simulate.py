"""Benchmark of recopt.simulator (not a test): run `python benchmarks/bench_simulate.py`.

Measures, in one run on this machine:
* one six-stage vertical descent to q_F (the low-g design of Sec. IV.B, N = 6, M = 2) with
  `simulate` (cvodes, rtol 1e-10), target <= 5 ms per simulation, and the same design with the
  standard atmosphere, a 25 deg dive and a finite filling time;
* `simulate_batch` (vectorised fixed-step RK4) throughput over 1,000 and 10,000 designs;
* the accuracy of each against the closed form, so speed is not bought with error;
* the CPU time of the whole `recopt simulate FILE` process against `recopt design FILE` (target
  <= 1.5x), interleaved, with the import of numpy alone and of numpy with casadi beside them
  (the simulator's integrator's share of the start-up).
Writes benchmarks/results/simulate.md.
"""

from __future__ import annotations

import datetime
import statistics
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _machine import Results  # noqa: E402

from recopt.problem import load_problem  # noqa: E402
from recopt.procedure import design, evaluate  # noqa: E402
from recopt.simulator import MachWarning, batch_inputs, simulate, simulate_batch  # noqa: E402


def per_call(fn, repeat=15, number=20):
    """Wall and CPU time per call [s]: (median wall, best wall, median CPU) over rounds."""
    fn()
    wall, cpu = [], []
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        for _ in range(number):
            fn()
        wall.append((time.perf_counter() - t0) / number)
        cpu.append((time.process_time() - c0) / number)
    return statistics.median(wall), min(wall), statistics.median(cpu)


def closed_form_error(d, r):
    s = d.stages
    return max(max(abs(a.q_end / s.q_disreef[n] - 1), abs(a.dt / s.dt[n] - 1),
                   abs(a.dz / s.dz[n] - 1), abs(a.altitude_loss / s.z[n] - 1))
               for n, a in enumerate(r.stages))


def cli_cpu(commands: dict, rounds: int) -> dict:
    """CPU seconds (user + system) of each whole command, one list per command; the
    commands run in turn, round after round, so machine drift hits them alike."""
    import resource
    import subprocess

    out = {name: [] for name in commands}
    for _ in range(rounds):
        for name, cmd in commands.items():
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                           cwd=ROOT, check=False)
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            out[name].append(after.ru_utime - before.ru_utime + after.ru_stime
                             - before.ru_stime)
    return out


def cli_section(rounds: int) -> list:
    """`recopt simulate` against `recopt design` on the same files, whole processes."""
    import compileall

    # the package's bytecode, as an installed wheel has it: with PYTHONDONTWRITEBYTECODE set
    # an editable install would compile every imported module of recopt in every process
    compileall.compile_dir(str(ROOT / "src" / "recopt"), quiet=1)
    py = sys.executable
    files = ("low_g", "rpv_class1")
    commands = {"python -c 'import numpy'": [py, "-c", "import numpy"],
                "python -c 'import numpy, casadi'": [py, "-c", "import numpy, casadi"]}
    for f in files:
        path = str(ROOT / "problems" / f"{f}.toml")
        commands[f"recopt design problems/{f}.toml"] = [py, "-m", "recopt", "design", path]
        commands[f"recopt simulate problems/{f}.toml"] = [py, "-m", "recopt", "simulate", path]
    cpu = cli_cpu(commands, rounds)
    med = {k: statistics.median(v) for k, v in cpu.items()}
    lines = ["## The command: `recopt simulate` against `recopt design` (target: within 1.5x "
             "the CPU time)", "",
             f"Whole processes (`python -m recopt ...`), CPU time (user + system) from "
             f"getrusage, {rounds} interleaved rounds, medians; ratios per round (the design "
             "and the simulate of a file in the same round); the package's bytecode compiled "
             "first, as an installed wheel has it.", "",
             "| command | CPU s (median) |", "|---|---:|"]
    lines += [f"| `{k}` | {v:.3f} |" for k, v in med.items()]
    lines.append("")
    for f in files:
        d, s = cpu[f"recopt design problems/{f}.toml"], cpu[f"recopt simulate problems/{f}.toml"]
        ratios = sorted(b / a for a, b in zip(d, s))
        lines.append(f"- {f}: simulate / design median {statistics.median(ratios):.2f}x "
                     f"(range {ratios[0]:.2f}-{ratios[-1]:.2f}x)")
    floor = med["python -c 'import numpy, casadi'"] - med["python -c 'import numpy'"]
    design = med["recopt design problems/low_g.toml"]
    lines += [f"- importing casadi (the simulator's integrator, cvodes) costs {floor:.3f} s of "
              f"CPU by itself, {floor / design:.2f}x the whole `recopt design` command; "
              "`recopt simulate` imports no SciPy", ""]
    return lines


def main() -> None:
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true",
                        help="fewer rounds and no 10,000-case batch (for run_all.py --quick)")
    args = parser.parse_args()
    repeat, sizes = (5, (1000,)) if args.quick else (15, (1000, 10000))
    results = Results(__file__, "Trajectory simulation (recopt.simulator)")
    warnings.simplefilter("ignore", MachWarning)
    warnings.simplefilter("ignore", UserWarning)
    p = load_problem(ROOT / "problems" / "low_g.toml")
    d = design(p)
    assert d.operating_stages == 6
    lines = [f"Run {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M UTC}; other "
             "jobs may share the machine: medians and best rounds both shown.", "",
             "## One simulation (`simulate`, CasADi's cvodes, Adams-Moulton with Newton "
             "iterations on the exact Jacobian, rtol 1e-10)", "",
             "Six-stage vertical descent to q_F: problems/low_g.toml (Sec. IV.B, N = 6, M = 2), "
             "cutters at the design's times, flown on below the ground (`ground=None`: its "
             "altitude loss from 20,000 ft exceeds 20,000 ft, and the closed form has no ground)."
             f" Median of {repeat} rounds of 20 calls (best round in "
             "brackets) and the process's CPU time, which other jobs on the machine do not "
             "inflate. Target: <= 5 ms per simulation (vertical, constant density, step drag).",
             "", "| case | wall ms per simulation, median (best) | CPU ms per simulation "
             "(median) | max rel. difference from the closed form |", "|---|---|---|---|"]
    cases = [
        ("vertical, constant density, step drag (the target case)", {}),
        ("vertical, q trigger", {"trigger": "q"}),
        ("vertical, standard atmosphere", {"atmosphere": "standard"}),
        ("25 deg dive, constant density", {"dive_angle": 25.0}),
        ("vertical, filling n = 8, j = 2", {"fill_constant": 8.0, "fill_exponent": 2.0}),
    ]
    target_ms, per_ms = None, {}
    for label, kw in cases:
        # ground=None: the closed form flies on below sea level, so the comparison does too
        med, best, cpu = per_call(lambda kw=kw: simulate(d, ground=None, **kw), repeat=repeat)
        r = simulate(d, ground=None, **kw)
        err = closed_form_error(d, r)
        comparable = not kw or kw.get("trigger") == "q"
        lines.append(f"| {label} | {med * 1e3:.2f} ({best * 1e3:.2f}) | {cpu * 1e3:.2f} | "
                     f"{err:.1e}{'' if comparable else ' (not comparable: physics differs)'} |")
        if not kw:
            target_ms, target_best, target_cpu = med * 1e3, best * 1e3, cpu * 1e3
        if set(kw) <= {"atmosphere"}:
            per_ms[kw.get("atmosphere", "constant")] = med * 1e3
    lines += ["", f"Target case: {target_ms:.2f} ms wall (median), {target_best:.2f} ms (best), "
              f"{target_cpu:.2f} ms CPU per simulation: "
              f"{'meets' if target_ms <= 5.0 else 'misses'} the 5 ms target by the wall-clock "
              f"median, {'meets' if target_cpu <= 5.0 else 'misses'} it by CPU time.", ""]

    lines += ["## Many at once (`simulate_batch`: numpy, fixed-step explicit RK4, 200 steps per "
              "reefed stage, secant on the last step for q_F)", "",
              "Random six-stage designs of the low-g problem (q0 in [0.5, 1] x 748 psf, alphas "
              "in [0.2, 0.9], load-limited drag areas), vertical, step drag, cutter times.", "",
              "| cases | atmosphere | total [s] | us per case | speed-up over `simulate` (same "
              "atmosphere, vertical, step) | "
              "max rel. difference from the closed form (t, q, z of every stage) |",
              "|---|---|---|---|---|---|"]
    rng = np.random.default_rng(1)
    pool = [evaluate(p, 748.0 * rng.uniform(0.5, 1.0), list(rng.uniform(0.2, 0.9, 6)))
            for _ in range(1000)]
    t_cf = np.array([x.stages.t for x in pool])
    q_cf = np.array([x.stages.q_disreef for x in pool])
    z_cf = np.array([x.stages.z for x in pool])
    for cases_n in sizes:
        reps = cases_n // len(pool)
        kw = batch_inputs(pool)
        kw = {k: (np.concatenate([v] * reps) if isinstance(v, np.ndarray) else v)
              for k, v in kw.items()}
        for atm in ("constant", "standard"):
            t0 = time.perf_counter()
            r = simulate_batch(**kw, atmosphere=atm)
            el = time.perf_counter() - t0
            if atm == "constant":
                tt, qq, zz = (np.concatenate([a] * reps) for a in (t_cf, q_cf, z_cf))
                err = max(np.max(abs(r.t_end / tt - 1)), np.max(abs(r.q_end / qq - 1)),
                          np.max(abs(r.altitude_loss / zz - 1)))
                err_s = f"{err:.1e}"
            else:
                # simulate_batch has no ground: the comparison flies on below it too
                one = [simulate(x, atmosphere="standard", ground=None) for x in pool[:20]]
                err = max(abs(r.altitude_loss[i, -1] / one[i].altitude_loss - 1)
                          for i in range(20))
                err_s = f"{err:.1e} (final z vs `simulate`, 20 cases)"
            lines.append(f"| {cases_n:,} | {atm} | {el:.3f} | {el / cases_n * 1e6:.1f} | "
                         f"{per_ms[atm] / 1e3 / (el / cases_n):.0f}x | {err_s} |")
    lines += ["", "Ratios are within this one run. `simulate_batch` is a fixed-step explicit "
              "method on the vertical equations only (no dive angle, no filling time); "
              "`simulate` is the general, adaptive, stiff-capable path.", ""]
    lines += cli_section(rounds=3 if args.quick else 9)
    results.write(lines)


if __name__ == "__main__":
    main()
