"""Benchmark: what FATROP's time bound costs the warm ``optimize()`` call.

FATROP takes no time limit, so recopt runs it in a worker process it can end
(``recopt.optimizer.watchdog``). This measures the whole warm call (solver and baseline
cached) both ways: **bounded** (the package as it is) and **in-process** (the same call
with FATROP run in the calling process, unbounded: for comparison only, never a mode of
the package). Each way runs in its own process, rounds alternate between them (A B A B
...) so a drift in the machine's speed touches both alike; the figures are medians over
every call of every round, the ratio is of those medians.

Cases: those of ``bench_optimize`` that FATROP solves with ``solver="fatrop"`` (the RPV
and crew-escape problems: their default call is now the in-process interior point of
``recopt.optimizer.smallnlp``, FATROP its fallback; the low-g cases take the compiled
interior point), objectives altitude and time, with the global check and without it
(``check=False``).

Run:  .venv/bin/python benchmarks/bench_fatrop_bound.py [--rounds 6] [--calls 100] [--quick]
Writes benchmarks/results/fatrop_bound.md. Not a test: no pass/fail.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(HERE))

from _machine import Results  # noqa: E402

MODES = ("bounded", "in-process")


def _measure(mode: str, calls: int) -> dict:
    """{case|objective|check: [seconds per call]} of ``calls`` warm calls, in this process."""
    from bench_optimize import cases

    from recopt.optimizer import engine, optimize

    if mode == "in-process":
        bounded = engine._timeout

        def unbounded(s, deadline):
            return None if s.solver == "fatrop" else bounded(s, deadline)
        engine._timeout = unbounded
    out = {}
    for name, problem, n in cases():
        for objective in ("altitude", "time"):
            for check in (True, False):
                if problem.payload_drag_area == 0.0 and problem.final_drag_area is None:
                    continue  # the compiled interior point's cases: no FATROP by default
                r = optimize(problem, objective, stages=n, check=check,
                             solver="fatrop")  # builds, warms
                if r.solver != "fatrop":
                    continue
                times = []
                for _ in range(calls):
                    t = time.perf_counter()
                    optimize(problem, objective, stages=n, check=check, solver="fatrop")
                    times.append(time.perf_counter() - t)
                out[f"{name}|{objective}|{check}"] = times
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=6)
    ap.add_argument("--calls", type=int, default=100)
    ap.add_argument("--quick", action="store_true", help="2 rounds of 10 calls")
    ap.add_argument("--mode", choices=MODES, help=argparse.SUPPRESS)  # one round, as JSON
    args = ap.parse_args(argv)
    if args.mode:
        print(json.dumps(_measure(args.mode, args.calls)))
        return 0
    rounds, calls = (2, 10) if args.quick else (args.rounds, args.calls)
    results = Results(__file__, "FATROP's time bound: its cost on the warm optimize() call")
    times = {mode: {} for mode in MODES}
    for _ in range(rounds):
        for mode in MODES:
            proc = subprocess.run([sys.executable, __file__, "--mode", mode, "--calls",
                                   str(calls)], capture_output=True, text=True, check=True)
            for key, values in json.loads(proc.stdout).items():
                times[mode].setdefault(key, []).extend(values)
    lines = [f"{rounds} rounds x {calls} warm calls per case and way, each way in its own "
             "process, rounds alternating; medians of every call. **bounded**: FATROP in "
             "its worker process (the package); **in-process**: FATROP in the calling "
             "process (unbounded, for comparison only).", "",
             "| case | objective | call | bounded [ms] | in-process [ms] | bounded - "
             "in-process [ms] | ratio |", "|---|---|---|---:|---:|---:|---:|"]
    for key in times["bounded"]:
        name, objective, check = key.split("|")
        a = statistics.median(times["bounded"][key])
        b = statistics.median(times["in-process"][key])
        call = 'solver="fatrop", checked' if check == "True" else 'solver="fatrop", check=False'
        lines.append(f"| {name} | {objective} | {call} | {a * 1e3:.3f} | {b * 1e3:.3f} | "
                     f"{(a - b) * 1e3:+.3f} | {a / b:.2f} |")
    results.write(lines)
    return 0


if __name__ == "__main__":
    sys.exit(main())
