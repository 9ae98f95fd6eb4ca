"""Benchmark: CPU time of `recopt optimize` (default certificate) and `recopt simulate`
against `recopt design`.

The issue's target: `recopt optimize FILE` and `recopt simulate FILE` each within 1.5x the
CPU time of `recopt design FILE` on the same file. Each command runs as its own process
(imports, problem file, solve, flight or procedure, output: the whole command). `recopt
optimize` runs twice per round: cold, with an empty build cache (every solver built in the
process, then stored), and warm, with the cache the earlier runs filled (solvers loaded:
what every run after the first on a machine costs); both in a temporary cache directory
(RECOPT_CACHE_DIR), never the user's; `recopt simulate` with the warm cache. The four run
in turn (cold, warm, simulate, design, cold, ...) so a drift in the machine's speed touches
all alike; each round's CPU times (user + sys of the finished child and of the processes it
leaves behind, such as the solver worker `recopt optimize` forks, from the operating
system's accounting) give one ratio each, and the table shows the medians over the rounds.

Run:  .venv/bin/python benchmarks/bench_cli_optimize.py [--repeat 7] [--quick]
Writes benchmarks/results/cli_optimize.md. Not a test: no pass/fail.
"""

from __future__ import annotations

import argparse
import compileall
import os
import shutil
import statistics
import sys
import tempfile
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


def cpu_of(args, cache=None, split=False):
    """(CPU seconds, exit code) of one whole command run as a child process, the CPU of
    every descendant it left behind included (collected here as their subreaper); its
    build cache in the directory ``cache`` (None: the cache off). With ``split``, (CPU,
    exit code, CPU of the descendants alone)."""
    env = dict(os.environ)
    env.pop("RECOPT_NO_CACHE", None)
    if cache is None:
        env["RECOPT_NO_CACHE"] = "1"
    else:
        env["RECOPT_CACHE_DIR"] = cache
    pid = os.fork()
    if pid == 0:  # the child: the command, its output thrown away
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        try:
            os.execve(args[0], args, env)
        finally:
            os._exit(127)
    cpu, code, others = 0.0, None, 0.0
    while True:
        try:
            done, status, usage = os.wait4(-1, 0)
        except ChildProcessError:  # the command and everything it left behind have ended
            return (cpu, code, others) if split else (cpu, code)
        cpu += usage.ru_utime + usage.ru_stime
        if done == pid:
            code = os.waitstatus_to_exitcode(status)
        else:
            others += usage.ru_utime + usage.ru_stime


def _file_rows(py, name, repeat, warm_dir, cold_dir):
    """(file, median CPU of warm optimize, cold optimize, design [s], median ratios warm /
    design and cold / design, exit codes, median CPU of warm optimize's descendants [s],
    median CPU of simulate [s], median ratio simulate / design) over ``repeat`` rounds."""
    path = str(ROOT / "problems" / name)
    design = [py, "-m", "recopt", "design", path]
    opt = [py, "-m", "recopt", "optimize", path, "--objective", "altitude"]
    sim = [py, "-m", "recopt", "simulate", path]
    # warm the file cache, fill the build cache
    cpu_of(design), cpu_of(opt, warm_dir), cpu_of(sim, warm_dir)
    rounds = []
    for _ in range(repeat):
        shutil.rmtree(cold_dir, ignore_errors=True)
        cold, _ = cpu_of(opt, cold_dir)
        warm, code_a, worker = cpu_of(opt, warm_dir, split=True)
        flight, _ = cpu_of(sim, warm_dir)
        plain, code_b = cpu_of(design)
        rounds.append((warm, cold, plain, worker, flight))
    med = [statistics.median(r[i] for r in rounds) for i in range(5)]
    r_warm = statistics.median(r[0] / r[2] for r in rounds)
    r_cold = statistics.median(r[1] / r[2] for r in rounds)
    r_sim = statistics.median(r[4] / r[2] for r in rounds)
    print(f"{name:20s} optimize warm {med[0]:.3f} s (worker {med[3]:.3f} s)  cold "
          f"{med[1]:.3f} s  simulate {med[4]:.3f} s  design {med[2]:.3f} s  ratio warm "
          f"{r_warm:.2f}  cold {r_cold:.2f}  simulate {r_sim:.2f}", flush=True)
    return (name, *med[:3], r_warm, r_cold, code_a, code_b, med[3], med[4], r_sim)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7, help="rounds per file")
    ap.add_argument("--quick", action="store_true", help="3 rounds per file")
    args = ap.parse_args(argv)
    repeat = 3 if args.quick else args.repeat
    results = Results(__file__, "`recopt optimize` and `recopt simulate` against `recopt "
                      "design`: CPU time of the whole command")
    reaped = _subreaper()
    # the package's bytecode, as an installed wheel has it: with PYTHONDONTWRITEBYTECODE set
    # an editable install would compile every imported module of recopt in every process
    compileall.compile_dir(str(ROOT / "src" / "recopt"), quiet=1)
    py = sys.executable
    rows = []
    with tempfile.TemporaryDirectory(prefix="recopt-bench-cache-") as tmp:
        for name in FILES:
            rows.append(_file_rows(py, name, repeat, os.path.join(tmp, "warm"),
                                   os.path.join(tmp, "cold")))
    lines = [f"Measured on {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}: {repeat} "
             "rounds per file, each command a whole process, cold optimize, warm optimize, "
             "simulate and design in turn; CPU = user + sys "
             "of the child" + (" and of every process it left behind (the solver worker "
                              "`recopt optimize` forks), collected as their subreaper"
                              if reaped else " (its solver worker not counted: no "
                              "subreaper on this platform)") + "; the package's bytecode "
             "compiled first, as an installed wheel has it. "
             "`optimize` is `recopt optimize FILE --objective altitude` (the "
             "default check; an infeasible problem is diagnosed, as the command does); "
             "warm: its solvers loaded from the build cache the earlier runs filled (every "
             "run after the first on a machine); cold: an empty cache (the first run, or "
             "after the cache is cleared; it also stores what it builds). `simulate` is "
             "`recopt simulate FILE` (the warm cache).", "",
             "| file | optimize CPU, warm cache [s] | of it, its solver worker [s] | "
             "optimize CPU, cold cache [s] | simulate CPU [s] | design CPU [s] | warm / "
             "design | cold / design | simulate / design | exit codes (optimize, design) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for (name, warm, cold, design, r_warm, r_cold, code_a, code_b, worker, flight,
         r_sim) in rows:
        lines.append(f"| {name} | {warm:.3f} | {worker:.3f} | {cold:.3f} | {flight:.3f} | "
                     f"{design:.3f} | {r_warm:.2f} | {r_cold:.2f} | {r_sim:.2f} | "
                     f"{code_a}, {code_b} |")
    lines += ["", f"Within {TARGET}x of `recopt design` (medians of the rounds' ratios): "
              f"optimize, warm cache {sum(r[4] <= TARGET for r in rows)} of {len(rows)} "
              f"files, cold cache {sum(r[5] <= TARGET for r in rows)} of {len(rows)}; "
              f"simulate {sum(r[10] <= TARGET for r in rows)} of {len(rows)}."]
    print()
    results.write(lines)
    return 0


if __name__ == "__main__":
    sys.exit(main())
