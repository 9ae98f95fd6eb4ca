"""Benchmark: CPU time of `recopt optimize` (default certificate) against `recopt design`.

The issue's target: `recopt optimize FILE` within 1.5x the CPU time of `recopt design FILE`
on the same file. Each command runs as its own process (imports, problem file, solve or
procedure, output: the whole command), the two in turn (A B A B ...) so a drift in the
machine's speed touches both alike; each pair's CPU time (user + sys of the finished
child and of the processes it leaves behind, such as the solver worker `recopt optimize`
forks, from the operating system's accounting) gives one ratio, and the table shows the
median over the pairs.

Run:  .venv/bin/python benchmarks/bench_cli_optimize.py [--repeat 7] [--quick]
Writes benchmarks/results/cli_optimize.md. Not a test: no pass/fail.
"""

from __future__ import annotations

import argparse
import compileall
import os
import statistics
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

from _machine import Results  # noqa: E402

TARGET = 1.5
_PR_SET_CHILD_SUBREAPER = 36  # prctl option (Linux, <linux/prctl.h>)
FILES = ("low_g.toml", "rpv_class1.toml", "crew_escape.toml")


def _subreaper() -> bool:
    """Make this process the reaper of its orphaned descendants (Linux), so that the CPU
    time of a process the command leaves behind (the solver worker that `recopt optimize`
    forks, which ends just after it) is collected and counted here."""
    try:
        import ctypes

        return ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def cpu_of(args):
    """(CPU seconds, exit code) of one whole command run as a child process, the CPU of
    every descendant it left behind included (collected here as their subreaper)."""
    pid = os.fork()
    if pid == 0:  # the child: the command, its output thrown away
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        try:
            os.execv(args[0], args)
        finally:
            os._exit(127)
    cpu, code = 0.0, None
    while True:
        try:
            done, status, usage = os.wait4(-1, 0)
        except ChildProcessError:  # the command and everything it left behind have ended
            return cpu, code
        cpu += usage.ru_utime + usage.ru_stime
        if done == pid:
            code = os.waitstatus_to_exitcode(status)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7, help="pairs per file")
    ap.add_argument("--quick", action="store_true", help="3 pairs per file")
    args = ap.parse_args(argv)
    repeat = 3 if args.quick else args.repeat
    results = Results(__file__, "`recopt optimize` against `recopt design`: CPU time of the "
                  "whole command")
    reaped = _subreaper()
    # the package's bytecode, as an installed wheel has it: with PYTHONDONTWRITEBYTECODE set
    # an editable install would compile every imported module of recopt in every process
    compileall.compile_dir(str(ROOT / "src" / "recopt"), quiet=1)
    py = sys.executable
    rows = []
    for name in FILES:
        path = str(ROOT / "problems" / name)
        design = [py, "-m", "recopt", "design", path]
        opt = [py, "-m", "recopt", "optimize", path, "--objective", "altitude"]
        cpu_of(design), cpu_of(opt)  # warm the file cache
        pairs = []
        for _ in range(repeat):
            a, code_a = cpu_of(opt)
            b, code_b = cpu_of(design)
            pairs.append((a, b))
        ratio = statistics.median(a / b for a, b in pairs)
        rows.append((name, statistics.median(a for a, _ in pairs),
                     statistics.median(b for _, b in pairs), ratio, code_a, code_b))
        print(f"{name:20s} optimize {rows[-1][1]:.3f} s  design {rows[-1][2]:.3f} s  "
              f"ratio {ratio:.2f}", flush=True)
    lines = [f"Measured on {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}: {repeat} "
             "pairs per file, each command a whole process, the two in turn; CPU = user + sys "
             "of the child" + (" and of every process it left behind (the solver worker "
                              "`recopt optimize` forks), collected as their subreaper"
                              if reaped else " (its solver worker not counted: no "
                              "subreaper on this platform)") + "; the package's bytecode "
             "compiled first, as an installed wheel has it. "
             "`optimize` is `recopt optimize FILE --objective altitude` (the "
             "default check; an infeasible problem is diagnosed, as the command does).", "",
             "| file | optimize CPU [s] | design CPU [s] | optimize / design (median of pairs) "
             "| exit codes (optimize, design) |", "|---|---|---|---|---|"]
    for name, a, b, ratio, code_a, code_b in rows:
        lines.append(f"| {name} | {a:.3f} | {b:.3f} | {ratio:.2f} | {code_a}, {code_b} |")
    met = sum(r[3] <= TARGET for r in rows)
    lines += ["", f"Within {TARGET}x of `recopt design`: {met} of {len(rows)} files."]
    print()
    results.write(lines)
    return 0


if __name__ == "__main__":
    sys.exit(main())
