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
  (target: <= 10 s on 2 cores), also with the streamed q(t) / altitude(t) band of --plot,
  and the per-sample simulator (``recopt.simulator.simulate``, CasADi cvodes) on 50 of them as its
  peer;
* memory: the peak resident set of closed-form runs streamed to Parquet (default 1e6 and
  1e7 samples; ``--memory-samples 1e6 1e7 1e8`` for the 100-million run, a 21 GiB table for a
  while), each stage's histogram percentiles checked against exact ones from a second pass
  over the table; skipped with --quick, alone with --memory-only.

Writes benchmarks/results/montecarlo.md.
"""

from __future__ import annotations

import argparse
import datetime
import json
import math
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

from _machine import Results  # noqa: E402

from recopt.montecarlo import draw, nominal_from_design, run_montecarlo  # noqa: E402
from recopt.montecarlo.dispersions import read_dispersions  # noqa: E402
from recopt.problem import load_problem  # noqa: E402
from recopt.procedure import design  # noqa: E402

PROBLEM = ROOT / "problems" / "rpv_class1_affdl.toml"
DISPERSIONS = ROOT / "problems" / "dispersions" / "generic.toml"

_MEMORY_SCRIPT = """
import json, resource, sys, time, tomllib
sys.path.insert(0, {src!r})
from recopt.procedure import design
from recopt.montecarlo.dispersions import read_dispersions
from recopt.montecarlo import run_montecarlo
from recopt.problem import load_problem
d = design(load_problem({problem!r}))
disp = read_dispersions(tomllib.load(open({disp!r}, "rb"))["dispersions"])
t0 = time.perf_counter()
r = run_montecarlo(d, disp, samples={samples}, seed=1, workers=0, out={out!r})
seconds = time.perf_counter() - t0
print(json.dumps({{"rss_kib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss,
                  "seconds": seconds, "stages": r.stages, "notes": r.notes,
                  "resolution": r.percentiles["resolution"]["load"]}}))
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
    """The same trajectories one at a time through the simulator (cvodes)."""
    import warnings

    from recopt.simulator import simulate

    for _ in range(count):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            simulate(d, dive_angle=25.0, atmosphere="standard", ground=None)


def memory(samples, out):
    """Peak RSS [MiB], wall time [s] and the run's percentiles of one streamed run."""
    code = _MEMORY_SCRIPT.format(src=str(ROOT / "src"), problem=str(PROBLEM),
                                 disp=str(DISPERSIONS), samples=samples, out=out)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True)
    r = json.loads(proc.stdout.strip().splitlines()[-1])
    r["rss_mib"] = r["rss_kib"] / 1024.0  # ru_maxrss is in KiB on Linux
    r["file_bytes"] = os.path.getsize(out)
    return r


def exact_percentiles(path, column, percentiles, estimates, width):
    """Exact percentiles of ``column`` of the sample table, in bounded memory.

    A second pass over the Parquet file, batch by batch: the values below a bracket
    around each streamed estimate are counted and the few inside it kept, so the order
    statistics numpy's linear interpolation needs are found exactly (the bracket is
    widened until it holds them). Rows with a drawn failure are left out, as the run's
    statistics leave them out.
    """
    import numpy as np
    import pyarrow.parquet as pq

    f = pq.ParquetFile(path)
    failure_cols = [c for c in f.schema_arrow.names
                    if c.startswith(("stage_skipped_", "cutter_never_fires_"))]
    out = []
    for q, est in zip(percentiles, estimates):
        half = 4.0 * max(width, 1e-9 * max(abs(est), 1.0))
        for _ in range(12):
            lo, hi = est - half, est + half
            n = below = 0
            inside = []
            for batch in f.iter_batches(batch_size=1_000_000,
                                        columns=[column] + failure_cols):
                v = batch.column(0).to_numpy(zero_copy_only=False)
                keep = np.ones(v.size, dtype=bool)
                for i in range(1, batch.num_columns):
                    keep &= ~batch.column(i).to_numpy(zero_copy_only=False)
                v = v[keep & np.isfinite(v)]
                n += v.size
                below += int(np.count_nonzero(v < lo))
                inside.append(v[(v >= lo) & (v <= hi)])
            inside = np.sort(np.concatenate(inside))
            h = q / 100.0 * (n - 1)
            i = int(math.floor(h))
            j = min(i + 1, n - 1)
            if below <= i and j < below + inside.size:
                a, b = inside[i - below], inside[j - below]
                out.append(float(a + (h - i) * (b - a)))
                break
            half *= 8.0
        else:
            out.append(math.nan)
    return out


_KEYS = ("p50", "p90", "p99", "p99865")


def memory_section(counts, folder) -> list:
    """The "Memory" section: peak RSS of streamed runs, and the percentiles checked exactly."""
    from recopt.montecarlo.stats import PERCENTILES

    rows, checks = [], []
    for n in counts:
        path = os.path.join(folder, f"m{n}.parquet")
        r = memory(n, path)
        rows.append(f"| {n:,} | {r['rss_mib']:,.0f} | {r['seconds']:,.1f} | "
                    f"{r['file_bytes'] / 2**30:,.2f} |")
        for k, st in enumerate(r["stages"]):
            width = r["resolution"][k]
            est = [st["load"][key] for key in _KEYS]
            t0 = time.perf_counter()
            exact = exact_percentiles(path, f"load_{k + 1}", PERCENTILES, est, width)
            worst = max(abs(a - b) for a, b in zip(est, exact))
            checks.append(f"| {n:,} | {k + 1} | {width:.3g} | "
                          + " | ".join(f"{a:,.2f} / {b:,.2f}" for a, b in zip(est, exact))
                          + f" | {worst:.3g} | {time.perf_counter() - t0:,.0f} |")
        os.remove(path)  # a 1e8 table is some 20 GiB
    return ["", "## Memory (closed form, streamed to Parquet)", "",
            "Each run in a fresh process, in that process (`workers=0`), the sample table "
            "streamed to Parquet row group by row group (100,000 samples a chunk). LOADED "
            "MACHINE unless the load average above says otherwise (the seconds are not "
            "quiet-machine figures; the RSS is).", "",
            "| samples | peak RSS [MiB] | wall [s] | table [GiB] |", "|---:|---:|---:|---:|",
            *rows, "",
            "Per-chunk memory is fixed; the percentiles keep every value up to 2,000,000 "
            "samples and beyond that a 65,536-bin histogram per quantity over the range of "
            "the first 2,000,000 values widened by half its span on each side (the exact "
            "minimum and maximum kept, values outside counted), so the peak does not grow "
            "with the sample count. A histogram percentile has an exact rank and is within "
            "one bin width of the true value.", "",
            "Streamed percentile against the exact one, from a second pass over the table "
            "in bounded memory (the values below a bracket around the estimate counted, "
            "the few inside it kept and sorted; numpy's linear interpolation):", "",
            "| samples | stage | bin width [lbf] | p50 streamed / exact [lbf] | p90 | p99 | "
            "p99.865 | largest error [lbf] | check [s] |",
            "|---:|---:|---:|---:|---:|---:|---:|---:|---:|", *checks]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer rounds, no memory run")
    ap.add_argument("--memory-samples", type=lambda v: int(float(v)), nargs="+",
                    default=[1_000_000, 10_000_000], metavar="N",
                    help="sample counts of the memory runs (default 1e6 1e7; 1e8 writes a "
                         "table of some 20 GiB for a while)")
    ap.add_argument("--memory-only", action="store_true",
                    help="run only the memory runs and replace the Memory section of "
                         "benchmarks/results/montecarlo.md")
    args = ap.parse_args(argv)
    results = Results(__file__, "Monte Carlo (recopt.montecarlo)")
    out = results.path
    if args.memory_only:
        tmp = tempfile.mkdtemp(prefix="bench_mc_")
        text = out.read_text() if out.exists() else "# Monte Carlo (recopt.montecarlo)\n"
        head = [ln for ln in text.split("\n## Memory")[0].rstrip("\n").split("\n")
                if not ln.startswith("Memory section written by")]
        while len(head) > 1 and head[1] == "" and len(head) > 2 and head[2] == "":
            head.pop(1)
        lines = head + memory_section(args.memory_samples, tmp)
        lines[1:1] = ["", f"Memory section written by `benchmarks/bench_montecarlo.py "
                          f"--memory-only` on "
                          f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} "
                          "UTC; load average then: "
                          + ", ".join(f"{x:.2f}" for x in os.getloadavg()) + "."]
        out.write_text("\n".join(lines) + "\n")
        print("\n".join(lines))
        return 0
    rounds = 1 if args.quick else 3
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
        "1e4, 2 workers, with the q(t) band (--plot)": lambda: run_montecarlo(
            d, disp, samples=10_000, seed=1, model="trajectory", dive_angle=25.0,
            atmosphere="standard", workers=2, keep_plot_data=True),
    }, rounds)
    batch50 = interleaved({
        "batch RK4, 50": lambda: run_montecarlo(d, disp, samples=50, seed=1,
                                                model="trajectory", dive_angle=25.0,
                                                atmosphere="standard", workers=0),
        "simulator per sample, 50": lambda: peer_trajectory(d, disp, 50),
    }, rounds)
    lines = [f"Written by `benchmarks/bench_montecarlo.py{' --quick' if args.quick else ''}` "
             f"on {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC; median "
             f"of {rounds} interleaved round(s), whole `run_montecarlo` calls.", "",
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
              "Peer: the simulator (cvodes) one trajectory at a time (the nominal hardware, "
              "50 flights):", "", "| run | wall [s] |", "|---|---:|"]
    lines += [f"| {name} | {sec:.3f} |" for name, sec in batch50.items()]
    if not args.quick:
        lines += memory_section(args.memory_samples, tmp)
    results.write(lines)
    return 0


if __name__ == "__main__":
    sys.exit(main())
