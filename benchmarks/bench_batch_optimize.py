"""Benchmark: optimized designs per second, the batch interior point against optimize().

Load-limited problems (the low-g physics of Sec. IV.B: W_T = 6000 lbf, DLL = 16800 lbf,
X_S = 1.5, q_F = 67 psf, one air density) with q0 drawn per case so that N stages can
reach q_F (q0 = q_F x U(1.5, 0.8 beta^-N), beta = W_T X_S / DLL), N = 3..6, one parachute
stage, objectives altitude and time. Three lines, measured in one run:

* ``optimize_columns`` (recopt.optimizer.interior): every case of one N in one call, in
  one process and split over 2 worker processes (the same cases; the wall time of the
  whole map: the cases sent, solved, and the designs sent back);
* ``optimize()`` case by case (FATROP, the default path, certificate included) on a
  subset, the per-case alternative.

Every batch answer is re-checked and certified inside the call (a design counts only
with status "optimal" and certified); the table gives how many were. Warm: each process
solves a small batch of a structure before it is timed (the CasADi graph is built once
per structure), the worker processes every structure in their initializer.

Run:  .venv/bin/python benchmarks/bench_batch_optimize.py [--cases 20000] [--quick]
Writes benchmarks/results/batch_optimize.md. Not a test: no pass/fail.
"""

from __future__ import annotations

import argparse
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(HERE))

from _machine import Results  # noqa: E402

TARGET = 20000.0  #: optimized designs per second on 2 cores (the issue's)
PHYSICS = dict(final_q=67.0, weight=6000.0, design_limit_load=16800.0, shock_factor=1.5,
               density=0.001722, gravity=32.2)


def draws(n, count, seed):
    beta = PHYSICS["weight"] * PHYSICS["shock_factor"] / PHYSICS["design_limit_load"]
    rng = np.random.default_rng(seed)
    return PHYSICS["final_q"] * rng.uniform(1.5, 0.8 * beta ** -n, count)


def warm():
    """Build every structure's graph once in this process (a worker's initializer): the
    2-process line is then as warm as the 1-process one."""
    from recopt.optimizer import optimize_columns

    for objective in ("altitude", "time"):
        for n in range(3, 7):
            optimize_columns(objective, (n,), q0=draws(n, 16, 0), **PHYSICS)


def solve(args):
    """One worker's share: (seconds, optimal and certified count, most iterations, the
    designs: alphas, values, statuses, CPU seconds) of optimize_columns."""
    objective, n, q0 = args
    from recopt.optimizer import optimize_columns

    optimize_columns(objective, (n,), q0=q0[:16], **PHYSICS)  # warm: graph and imports
    t0, c0 = time.perf_counter(), time.process_time()
    r = optimize_columns(objective, (n,), q0=q0, **PHYSICS)
    seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
    good = int(((r.status == "optimal") & (r.certified == 1.0)).sum())
    return seconds, good, int(r.iterations.max()), (r.alpha, r.value, r.status), cpu


def per_case(objective, n, q0):
    """(seconds per case, optimal and certified count) of optimize() case by case."""
    from recopt.optimizer import optimize
    from recopt.problem import Problem

    def problem(q):
        return Problem(deployment_q=float(q), deployment_altitude=1e6, name="bench",
                       **{k: v for k, v in PHYSICS.items()})

    optimize(problem(q0[0]), objective, stages=n, diagnose=False)
    t0 = time.perf_counter()
    good = 0
    for q in q0:
        r = optimize(problem(q), objective, stages=n, diagnose=False)
        good += bool(r.success and r.certified)
    return (time.perf_counter() - t0) / len(q0), good


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=20000, help="cases per N and objective")
    ap.add_argument("--per-case", type=int, default=100, help="cases of the optimize() line")
    ap.add_argument("--quick", action="store_true", help="2,000 cases, 30 per case")
    args = ap.parse_args(argv)
    cases, subset = (2000, 30) if args.quick else (args.cases, args.per_case)
    results = Results(__file__, "Optimized designs per second")
    rows = []
    with ProcessPoolExecutor(2, initializer=warm) as pool:
        list(pool.map(solve, [("altitude", 3, draws(3, 16, 0))] * 2))  # start the workers
        for objective in ("altitude", "time"):
            for n in range(3, 7):
                q0 = draws(n, cases, seed=n)
                one = solve((objective, n, q0))
                t0 = time.perf_counter()
                halves = list(pool.map(solve, [(objective, n, q0[: cases // 2]),
                                               (objective, n, q0[cases // 2:])]))
                two = time.perf_counter() - t0
                loop, loop_good = per_case(objective, n, q0[:subset])
                rows.append({"objective": objective, "n": n, "one": cases / one[0],
                             "two": cases / two, "cpu": cases / one[4],
                             "good": one[1], "iters": one[2],
                             "two_good": sum(h[1] for h in halves), "loop": 1.0 / loop,
                             "loop_good": loop_good})
                print(f"{objective:8s} N={n}: 1 process {cases / one[0]:9.0f}/s "
                      f"({cases / one[4]:.0f}/CPU-s), 2 processes {cases / two:9.0f}/s, "
                      f"optimize() {1.0 / loop:7.0f}/s", flush=True)
    lines = [f"Measured on {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}: {cases} "
             "load-limited cases per N and objective (low-g physics, q0 drawn so that N "
             "stages reach q_F, one parachute stage). **batch**: "
             "`recopt.optimizer.optimize_columns`, every case of one N in one call, each "
             "answer re-checked and certified by the duality gap inside the call; "
             "**2 processes**: the same cases split over two worker processes (wall time "
             "of the whole map: the cases sent, solved, the designs sent back; each worker "
             f"warmed on every structure first, as the 1-process line is on its own); "
             f"**optimize()**: the default path case by case on "
             f"{subset} of the cases (FATROP, certificate included). **CPU**: the 1-process "
             "call's designs per CPU second of its process (less sensitive than wall time "
             "to other jobs on the machine).", "",
             "| objective | N | batch, 1 process [designs/s] | batch, 1 process "
             "[designs/CPU-s] | batch, 2 processes [designs/s] "
             "| optimize() [designs/s] | batch / optimize() | optimal + certified (1 proc, "
             "2 proc, optimize) | max iterations |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['objective']} | {r['n']} | {r['one']:.0f} | {r['cpu']:.0f} | "
                     f"{r['two']:.0f} | "
                     f"{r['loop']:.0f} | {r['one'] / r['loop']:.0f}x | {r['good']}/{cases}, "
                     f"{r['two_good']}/{cases}, {r['loop_good']}/{subset} | {r['iters']} |")
    two = [r["two"] for r in rows]
    lines += ["", "## Summary", "",
              f"* 2 processes: {min(two):.0f} to {max(two):.0f} optimized designs/s "
              f"(target >= {TARGET:.0f}/s on 2 cores): met in "
              f"{sum(t >= TARGET for t in two)} of {len(two)} cases.",
              f"* 2 processes / 1 process: {min(r['two'] / r['one'] for r in rows):.2f} to "
              f"{max(r['two'] / r['one'] for r in rows):.2f}."]
    print()
    results.write(lines)
    return 0


if __name__ == "__main__":
    sys.exit(main())
