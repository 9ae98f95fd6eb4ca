"""Benchmark: the dynamic-programming global check (recopt.globalcheck.dp_optimum).

The payload / canopy chain (RPV with its existing canopy, crew escape with payload drag)
solved on one uniform grid of 3000 ln q nodes (``refine=1``) against the default: a
300-node grid refined 10x within two steps of its path (the same resolution there),
interleaved, and the Sec. II-III chain of the low-g problem (load-limited stages; edge
costs from one row per shock factor, scaled by q or sqrt q; the load-limited stages of
the chain use that too, in both columns). Values and brackets are printed beside the
times so that a faster answer can be seen to be the same answer.

Run:  .venv/bin/python benchmarks/bench_dp.py [--repeat 5]
Writes benchmarks/results/dp.md. Not a test: no pass/fail.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(HERE))

from _machine import Results  # noqa: E402

from recopt.globalcheck import dp_optimum  # noqa: E402
from recopt.problem import load_problem  # noqa: E402

ALPHA_MAX = 1.0 - 1e-4


def cases():
    rpv = load_problem(ROOT / "problems" / "rpv_class1.toml").with_values(deployment_q=360.0)
    crew = load_problem(ROOT / "problems" / "crew_escape.toml")
    low = load_problem(ROOT / "problems" / "low_g.toml").with_values(final_altitude=None)
    return [("rpv_class1 N=3 q0=360", rpv, 3, [3], True),
            ("crew_escape N=2", crew, 2, [2], True),
            ("crew_escape N=3", crew, 3, [3], True),
            ("low_g N=6", low, 6, [3, 3], False),
            ("low_g N=10", low, 10, None, False)]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--quick", action="store_true", help="2 solves per case (run_all.py --quick)")
    args = ap.parse_args(argv)
    if args.quick:
        args.repeat = 2
    import scipy.optimize  # noqa: F401  (the polish's import, not a DP cost)

    results = Results(__file__, "Dynamic-programming check")
    lines = [f"Median of {args.repeat} interleaved solves per case (objective altitude and "
             "time, alpha <= 1 - 1e-4).", "",
             "| case | objective | uniform 3000 [ms] | refined [ms] | uniform / refined "
             "| value uniform | value refined | bracket refined |",
             "|---|---|---|---|---|---|---|---|"]
    for label, p, n, spp, chain in cases():
        for objective in ("altitude", "time"):
            modes = {"uniform": 1, "refined": None} if chain else {"refined": None}
            times = {m: [] for m in modes}
            out = {}
            for _ in range(args.repeat):
                for m, refine in modes.items():
                    t0 = time.perf_counter()
                    out[m] = dp_optimum(p, n, objective, stages_per_parachute=spp,
                                        alpha_max=ALPHA_MAX, refine=refine)
                    times[m].append(time.perf_counter() - t0)
            med = {m: statistics.median(v) for m, v in times.items()}
            r = out["refined"]
            u = out.get("uniform")
            lines.append(
                f"| {label} | {objective} | "
                f"{med['uniform'] * 1e3:.1f} | " if u else f"| {label} | {objective} | - | ")
            lines[-1] += (f"{med['refined'] * 1e3:.1f} | "
                          + (f"{med['uniform'] / med['refined']:.1f} | " if u else "- | ")
                          + (f"{u.value:.10g} | " if u else "- | ")
                          + f"{r.value:.10g} | [{r.lower_bound:.10g}, {r.upper_bound:.10g}] |")
            print(lines[-1], flush=True)
    results.write(lines)
    return 0


if __name__ == "__main__":
    sys.exit(main())
