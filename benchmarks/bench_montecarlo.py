"""Benchmark of recopt.montecarlo (not a test): run `python benchmarks/bench_montecarlo.py`.

Measures, in one run on this machine (whole ``run_montecarlo`` calls, interleaved rounds,
median of the rounds):

* the closed-form model: 1,000,000 samples of the RPV AFFDL hardware
  (problems/rpv_class1_affdl.toml) under problems/dispersions/generic.toml, in this process
  and on 2 worker processes, with and without streaming the sample table to Parquet
  (target: <= 2 s on 2 cores);
* the fairest peer for the closed form: the same flights one sample at a time through
  recopt's own per-design closed form (``recopt.procedure.design`` of the hardware, what a
  user of the API would loop over), on 2,000 samples against the vectorized path on the
  same 2,000 samples;
* the trajectory model: 10,000 samples at a 25 deg dive with the standard atmosphere
  (target: <= 10 s on 2 cores), and the per-sample LSODA simulator (``recopt.simulator.simulate``)
  on 50 of them as its peer;
* memory: the peak resident set of a 10,000,000-sample closed-form run streamed to disk
  against a 1,000,000-sample one (bounded memory: the same order), skipped with --quick.

Writes benchmarks/results/montecarlo.md.
"""

from __future__ import annotations

import argparse
import datetime
import os
import statistics
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _machine import machine_lines  # noqa: E402

from recopt.montecarlo import draw, nominal_from_design, run_montecarlo  # noqa: E402
from recopt.montecarlo.dispersions import read_dispersions  # noqa: E402
from recopt.problem import load_problem  # noqa: E402
from recopt.procedure import design  # noqa: E402

PROBLEM = ROOT / "problems" / "rpv_class1_affdl.toml"
DISPERSIONS = ROOT / "problems" / "dispersions" / "generic.toml"

_MEMORY_SCRIPT = """
import resource, sys, tomllib
sys.path.insert(0, {src!r})
from recopt.procedure import design
from recopt.montecarlo.dispersions import read_dispersions
from recopt.montecarlo import run_montecarlo
from recopt.problem import load_problem
d = design(load_problem({problem!r}))
disp = read_dispersions(tomllib.load(open({disp!r}, "rb"))["dispersions"])
run_montecarlo(d, disp, samples={samples}, seed=1, workers=0, out={out!r})
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
"""


def timed(fn):
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def interleaved(cases: dict, rounds: int) -> dict:
    """Median wall time [s] of each case, the cases run in turn each round."""
    times = {k: [] for k in cases}
    for _ in range(rounds):
        for name, fn in cases.items():
            times[name].append(timed(fn))
    return {k: statistics.median(v) for k, v in times.items()}


def peer_closed_form(d, disp, count):
    """The same flights one at a time: each sample's hardware through design()."""
    p = d.problem
    nominal = nominal_from_design(d)
    s = draw(nominal, disp, 1, 0, count)
    for i in range(count):
        q = p.with_values(deployment_q=float(s["dynamic_pressure"][i]),
                          weight=float(s["weight"][i]),
                          density=p.density * float(s["density"][i]),
                          shock_factor=tuple(float(x) for x in s["shock_factor"][i]))
        q = q.with_design(drag_areas=tuple(float(a) for a in s["drag_area"][i]),
                          cutter_times=tuple(sorted(float(t) for t in s["cutter_time"][i])))
        design(q)


def peer_trajectory(d, disp, count):
    """The same trajectories one at a time through the LSODA simulator."""
    import warnings

    from recopt.simulator import simulate

    for _ in range(count):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            simulate(d, dive_angle=25.0, atmosphere="standard", ground=None)


def memory(samples, out):
    code = _MEMORY_SCRIPT.format(src=str(ROOT / "src"), problem=str(PROBLEM),
                                 disp=str(DISPERSIONS), samples=samples, out=out)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True)
    return int(proc.stdout.strip().splitlines()[-1]) / 1024.0  # MiB (ru_maxrss in KiB)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer rounds, no memory run")
    args = ap.parse_args(argv)
    rounds = 1 if args.quick else 3
    header = machine_lines()
    d = design(load_problem(PROBLEM))
    disp = read_dispersions(tomllib.loads(DISPERSIONS.read_text())["dispersions"])
    tmp = tempfile.mkdtemp(prefix="bench_mc_")
    parquet = os.path.join(tmp, "samples.parquet")
    run_montecarlo(d, disp, samples=1000, seed=1, workers=2)  # warm the fork server
    big = interleaved({
        "1e6, this process": lambda: run_montecarlo(d, disp, samples=1_000_000, seed=1,
                                                    workers=0),
        "1e6, 2 workers": lambda: run_montecarlo(d, disp, samples=1_000_000, seed=1,
                                                 workers=2),
        "1e6, this process, --out parquet": lambda: run_montecarlo(
            d, disp, samples=1_000_000, seed=1, workers=0, out=parquet),
    }, rounds)
    small = interleaved({
        "vectorized": lambda: run_montecarlo(d, disp, samples=2000, seed=1, workers=0),
        "per sample (design())": lambda: peer_closed_form(d, disp, 2000),
    }, rounds)
    traj = interleaved({
        "1e4, this process": lambda: run_montecarlo(d, disp, samples=10_000, seed=1,
                                                    model="trajectory", dive_angle=25.0,
                                                    atmosphere="standard", workers=0),
        "1e4, 2 workers": lambda: run_montecarlo(d, disp, samples=10_000, seed=1,
                                                 model="trajectory", dive_angle=25.0,
                                                 atmosphere="standard", workers=2),
    }, rounds)
    batch50 = interleaved({
        "batch RK4, 50": lambda: run_montecarlo(d, disp, samples=50, seed=1,
                                                model="trajectory", dive_angle=25.0,
                                                atmosphere="standard", workers=0),
        "LSODA per sample, 50": lambda: peer_trajectory(d, disp, 50),
    }, rounds)
    lines = ["# Monte Carlo (recopt.montecarlo)", "",
             f"Written by `benchmarks/bench_montecarlo.py{' --quick' if args.quick else ''}` "
             f"on {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC; median "
             f"of {rounds} interleaved round(s), whole `run_montecarlo` calls. LOADED MACHINE "
             "unless the load average below says otherwise: the figures are not quiet-machine "
             "figures.", "", "## Machine", "", *header, "",
             "## Closed-form model, RPV AFFDL hardware, generic dispersions", "",
             "| run | wall [s] | samples/s |", "|---|---:|---:|"]
    for name, sec in big.items():
        lines.append(f"| {name} | {sec:.2f} | {1e6 / sec:,.0f} |")
    lines += ["", "Target: 1,000,000 samples <= 2 s on 2 cores.", "",
              "## Fairest peer for the closed form: one sample at a time (2,000 samples)", "",
              "| run | wall [s] |", "|---|---:|"]
    lines += [f"| {name} | {sec:.3f} |" for name, sec in small.items()]
    lines += ["", f"Ratio per sample / vectorized: "
              f"{small['per sample (design())'] / small['vectorized']:.0f}x.", "",
              "## Trajectory model: 25 deg dive, standard atmosphere", "",
              "| run | wall [s] | samples/s |", "|---|---:|---:|"]
    lines += [f"| {name} | {sec:.2f} | {1e4 / sec:,.0f} |" for name, sec in traj.items()]
    lines += ["", "Target: 10,000 samples <= 10 s on 2 cores.", "",
              "Peer: the LSODA simulator one trajectory at a time (the nominal hardware, "
              "50 flights):", "", "| run | wall [s] |", "|---|---:|"]
    lines += [f"| {name} | {sec:.3f} |" for name, sec in batch50.items()]
    if not args.quick:
        m1 = memory(1_000_000, os.path.join(tmp, "m1.parquet"))
        m10 = memory(10_000_000, os.path.join(tmp, "m10.parquet"))
        lines += ["", "## Memory (closed form, streamed to Parquet)", "",
                  "| samples | peak RSS [MiB] |", "|---:|---:|",
                  f"| 1,000,000 | {m1:,.0f} |", f"| 10,000,000 | {m10:,.0f} |", "",
                  "Per-chunk memory is fixed (100,000 samples); the percentiles keep every "
                  "value up to 2,000,000 samples and a 65,536-bin histogram beyond, so the "
                  "peak does not grow with the sample count past that."]
    out = ROOT / "benchmarks" / "results" / "montecarlo.md"
    out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
