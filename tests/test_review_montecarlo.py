"""Review: the Monte Carlo statistics recomputed from the sample table the run writes.

The reference of every figure is this file's own arithmetic on the table of
``recopt montecarlo --out``: numpy's mean and linear-interpolation percentile (the
definition docs/montecarlo.md "Monte Carlo robustness" states for up to 2,000,000
samples), counts of loads above DLL, and the Wilson score interval written out below
(Wilson 1927, z the two-sided 95 % normal quantile). Both sides do the same float
operations on the same numbers, so they agree to rounding: 1e-12 relative.

The AFFDL design with the generic dispersions and seed 7 has 5 of its 20,000 flights with
a last canopy whose terminal q stays above q_F: they never reach it, so their altitude
loss and time to q_F are unbounded and rank above every other flight's.
"""

import math

import numpy as np
import pandas as pd
import pytest

from helpers import problem, problem_path
from recopt import design
from recopt.cli.montecarlo import load_dispersions_file
from recopt.montecarlo import run_montecarlo

Z95 = 1.959963984540054  # scipy.stats.norm.ppf(0.975)
SAMPLES, SEED = 20_000, 7


def wilson(k, n, z=Z95):
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half


def percentile(values, q):
    """The linear-interpolation percentile of ``values``, +inf ranking above every number."""
    x = np.sort(np.asarray(values, dtype=float))
    rank = q / 100.0 * (x.size - 1)
    lo, hi = math.floor(rank), math.ceil(rank)
    if math.isinf(x[hi]):
        return math.inf
    return float(x[lo] + (x[hi] - x[lo]) * (rank - lo))


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("mc") / "samples.parquet"
    affdl = design(problem("rpv_class1_affdl"))
    dispersions = load_dispersions_file(problem_path("dispersions/generic.toml"))
    r = run_montecarlo(affdl, dispersions, samples=SAMPLES, seed=SEED, workers=0, out=str(out))
    return affdl, r, pd.read_parquet(out)


def test_load_statistics_and_wilson_intervals_from_the_table(run):
    affdl, r, table = run
    assert len(table) == SAMPLES
    dll = affdl.problem.design_limit_load
    any_over = np.zeros(SAMPLES, dtype=bool)
    for stage in r.stages:
        load = table[f"load_{stage['stage']}"].to_numpy()
        assert stage["load"]["mean"] == pytest.approx(load.mean(), rel=1e-12)
        for key, q in (("p50", 50), ("p90", 90), ("p99", 99), ("p99865", 99.865)):
            assert stage["load"][key] == pytest.approx(np.percentile(load, q), rel=1e-12), key
        over = load > dll
        any_over |= over
        assert stage["exceed"] == over.sum()
        assert stage["p_exceed_ci"] == pytest.approx(wilson(over.sum(), SAMPLES), rel=1e-12)
    assert r.any_exceed["exceed"] == any_over.sum()


def test_flights_that_never_reach_q_f_rank_above_every_other_flight(run):
    # was: the altitude loss and total time of those flights were dropped, so their
    # percentiles were those of the flights that reach q_F: the 99.865 % altitude loss
    # 9,062.9 ft instead of 9,114.5 ft, below the unbounded truth of every dropped flight,
    # while the same run counted those flights against every limit
    affdl, r, table = run
    reached = table["reached"].to_numpy()
    assert (~reached).sum() == r.not_reached == 5
    for key in ("altitude_loss", "total_time"):
        values = np.where(reached, table[key].to_numpy(), np.inf)
        summary = getattr(r, key)
        assert summary["mean"] == math.inf  # unbounded: to_dict's JSON makes it null
        for name, q in (("p50", 50), ("p90", 90), ("p99", 99), ("p99865", 99.865)):
            want = percentile(values, q)
            assert summary[name] == pytest.approx(want, rel=1e-12), (key, name)
        dropped = np.percentile(values[reached], 99.865)
        assert summary["p99865"] > dropped, (key, summary["p99865"], dropped)
    # the final q of such a flight is its terminal q, a number: it stays in the statistics
    final_q = table["final_q"].to_numpy()
    assert r.final_q["mean"] == pytest.approx(final_q.mean(), rel=1e-12)
    # the limits count those flights as violated, as before
    lost = np.where(reached, table["altitude_loss"].to_numpy(), np.inf)
    assert r.limits["max_altitude_loss"]["exceed"] == (lost > 7000.0 * (1 + 1e-9)).sum()


def test_a_percentile_among_the_unbounded_flights_is_unbounded():
    from recopt.montecarlo import Accumulator

    acc = Accumulator()
    acc.add(np.array([1.0, 2.0, 3.0, np.inf, np.nan]))
    # four ranked values (the NaN is missing): 1, 2, 3, +inf
    assert acc.percentile(50.0) == pytest.approx(2.5)  # between 2 and 3
    assert acc.percentile(200.0 / 3.0) == pytest.approx(3.0)  # the rank of 3 itself
    assert acc.percentile(90.0) == math.inf  # between 3 and +inf
    assert acc.summary()["mean"] == math.inf and acc.missing == 1


@pytest.mark.slow
def test_report_monte_carlo_table_is_the_run_and_shows_no_non_finite_number(run, tmp_path):
    import html
    import re

    from helpers import cli

    affdl, r, _ = run
    out = tmp_path / "review.html"
    done = cli("report", problem_path("rpv_class1_affdl.toml"), "--montecarlo", str(SAMPLES),
               "--dispersions", problem_path("dispersions/generic.toml"), "--seed", str(SEED),
               "--envelope", "none", "--no-progress", "-o", out)
    assert done.returncode == 1, done.stderr  # the AFFDL design breaks DLL: infeasible
    page = out.read_text()
    table = page[page.index('<table id="montecarlo">'):]
    table = table[:table.index("</table>")]
    rows = {html.unescape(m.group(1)): re.findall(r'<td class="num">([^<]*)</td>', m.group(2))
            for m in re.finditer(r"<tr><th>([^<]*)</th>(.*?)</tr>", table)}

    def shown(v, digits):
        return "-" if not math.isfinite(v) else f"{v:,.{digits}f}"

    keys = ("mean", "p50", "p90", "p99", "p99865")
    for stage in r.stages:
        assert rows[f"opening load, stage {stage['stage']} [lbf]"] == [
            shown(stage["load"][k], 0) for k in keys]
    assert rows["altitude loss z_N [ft]"] == [shown(r.altitude_loss[k], 0) for k in keys]
    assert rows["total time t_N [s]"] == [shown(r.total_time[k], 2) for k in keys]
    assert rows["altitude loss z_N [ft]"][0] == "-"  # the unbounded mean, said in words
    # every chance with the limit it is of, its value and unit (were: "max_altitude_loss
    # violated", the JSON key, no value), and the run's figures
    events = page[page.index('<table id="montecarlo-exceed">'):]
    events = {html.unescape(what): p for what, p in re.findall(
        r'<tr><td>([^<]*)</td><td class="num">([^<]*)</td></tr>',
        events[:events.index("</table>")])}

    def chance(v):
        lo, hi = v["p_exceed_ci"]
        return f"{100 * v['p_exceed']:.2f} % (95 % CI {100 * lo:.2f} - {100 * hi:.2f} %)"

    assert events == {
        **{f"stage {s['stage']} load above DLL = 16,800 lbf": chance(s) for s in r.stages},
        "any stage's load above DLL = 16,800 lbf": chance(r.any_exceed),
        "final q above q_F = 50 psf": chance(r.limits["final_q"]),
        "altitude loss above its limit = 7,000 ft": chance(r.limits["max_altitude_loss"]),
        "final altitude below ALT_F = 3,000 ft": chance(r.limits["final_altitude"])}
    assert "5 sample(s) did not reach q_F" in page
    # the page's words (no figure, no style sheet): no number Python or JSON prints for
    # a missing or unbounded value
    text = re.sub(r"<svg.*?</svg>|<style.*?</style>", "", page, flags=re.S)
    text = re.sub(r"<[^>]+>", " ", text)
    bad = re.search(r".{0,60}\b(nan|NaN|inf|Inf|Infinity|None|null)\b.{0,60}", text, re.S)
    assert bad is None, bad


@pytest.mark.slow
def test_report_records_the_seed_its_monte_carlo_ran_with(tmp_path):
    # was: "seed -" in the reproducibility block when --seed was left out, while the
    # Monte Carlo section said (and ran with) its default seed 0
    import re

    from helpers import cli

    out = tmp_path / "review.html"
    done = cli("report", problem_path("rpv_class1.toml"), "--montecarlo", "200",
               "--dispersions", problem_path("dispersions/generic.toml"), "--envelope", "none",
               "--no-progress", "-o", out)
    assert done.returncode == 1, done.stderr  # the file's design is infeasible by altitude
    page = out.read_text()
    assert "model, seed 0)" in page
    assert re.search(r'<tr><th>seed</th><td class="mono">0</td></tr>', page), \
        page[page.index("<th>seed</th>") - 20:page.index("<th>seed</th>") + 60]
