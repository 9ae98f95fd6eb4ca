"""Run every benchmark (benchmarks/bench_*.py) and write benchmarks/RESULTS.md.

Usage: ``.venv/bin/python benchmarks/run_all.py [--quick] [--only NAME ...]``

Each ``bench_*.py`` is run in its own process (``--quick`` is passed on when given) and
writes its own ``benchmarks/results/*.md``; this script then writes ``RESULTS.md``:
the machine (``benchmarks/_machine.py``: nproc, CPU model, memory, load average, Python
and library versions), each benchmark's exit status and wall time, and every results
file in full. Figures are measured in one run on one machine; none is a pass/fail test.
"""

from __future__ import annotations

import argparse
import datetime
import os
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from _machine import RESULTS, machine_lines  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="pass --quick to every benchmark")
    ap.add_argument("--only", nargs="+", metavar="NAME", default=None,
                    help="run only these (e.g. batch optimize); RESULTS.md still lists "
                         "every results file present")
    args = ap.parse_args(argv)
    scripts = sorted(HERE.glob("bench_*.py"))
    if args.only:
        scripts = [s for s in scripts if s.stem.removeprefix("bench_") in args.only]
    header = machine_lines()
    runs = []
    for script in scripts:
        cmd = [sys.executable, str(script)] + (["--quick"] if args.quick else [])
        print(f"== {script.name}", flush=True)
        t = time.perf_counter()
        proc = subprocess.run(cmd, cwd=HERE.parent)
        runs.append((script.name, proc.returncode, time.perf_counter() - t))
    lines = ["# recopt benchmarks", "",
             f"Written by `benchmarks/run_all.py{' --quick' if args.quick else ''}` on "
             f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC. "
             + ("Every figure was measured in this run on this machine"
                if not args.only else "The scripts listed below ran in this run on this "
                "machine; every other section is the results file of an earlier run (its "
                "Machine list says when it started)")
             + "; ratios are taken within one run. Other processes may share the machine: "
             "see the load average.", "",
             "## Machine", "", *header, "", "## Benchmarks run", "",
             "| script | exit | wall [s] |", "|---|---:|---:|"]
    lines += [f"| {name} | {rc} | {sec:.1f} |" for name, rc, sec in runs]
    for res in sorted(RESULTS.glob("*.md")):
        text = res.read_text().strip()
        # demote the file's headings one level under its own section
        text = "\n".join("#" + ln if ln.startswith("#") else ln for ln in text.splitlines())
        lines += ["", f"## {res.stem} (benchmarks/results/{res.name})", "", text]
    out = HERE / "RESULTS.md"
    tmp = out.with_suffix(".tmp")
    tmp.write_text("\n".join(lines) + "\n")
    os.replace(tmp, out)
    print(f"wrote {out}")
    return 0 if all(rc == 0 for _, rc, _ in runs) else 1


if __name__ == "__main__":
    sys.exit(main())
