"""Monte Carlo of a staged design: ``recopt montecarlo`` and :mod:`recopt.montecarlo`.

Statistical tolerances: a probability estimated from n samples has standard deviation
sqrt(p (1 - p) / n); checks allow 4 of them (a false alarm about once in 16,000 runs),
and percentiles are compared through the empirical CDF (distribution-free).
"""

import json
import math

import numpy as np
import pandas as pd
import pytest

from helpers import problem, problem_path
from recopt import design
from recopt.cli import main
from recopt.core import staging
from recopt.errors import ProblemError
from recopt.montecarlo import draw, nominal_design, nominal_from_design, run_montecarlo
from recopt.montecarlo.dispersions import read_dispersions
from recopt.montecarlo.flight import histories
from recopt.montecarlo.stats import Accumulator, wilson_interval
from recopt.simulator import simulate, simulate_batch

AFFDL = problem_path("rpv_class1_affdl")
GENERIC = problem_path("dispersions/generic")
ZERO = {"cutter_time": 0.0, "drag_area": 0.0, "shock_factor": 0.0, "dynamic_pressure": 0.0,
        "weight": 0.0, "altitude": 0.0, "density": 0.0}


@pytest.fixture(scope="module")
def affdl():
    return design(problem("rpv_class1_affdl"))


@pytest.fixture(scope="module")
def rpv_optimum():
    # the RPV q0 optimum: every opening load at DLL (stages 1, 2 load-limited, the canopy's
    # opening load active)
    p = problem("rpv_class1")
    d, _ = nominal_design(p, "optimal", "q0")
    return d


@pytest.mark.parametrize("model", ["closed-form", "trajectory"])
def test_zero_dispersions_give_the_nominal_flight_in_every_sample(affdl, model, tmp_path):
    out = tmp_path / "s.parquet"
    r = run_montecarlo(affdl, read_dispersions(ZERO), samples=300, seed=3, model=model,
                       chunk_size=100, workers=0, out=str(out))
    df = pd.read_parquet(out)
    nominal = r.nominal_flight
    for k in range(3):
        assert (df[f"load_{k + 1}"] == nominal["loads"][k]).all()
        assert r.stages[k]["load"]["p50"] == nominal["loads"][k]
    assert (df.total_time == nominal["total_time"]).all()
    assert (df.altitude_loss == nominal["altitude_loss"]).all()
    # the nominal flight is the design's table: exact per stage in the closed form (the
    # time equations against Eq. 51's alphas, ~1e-12); the RK4 batch simulator is
    # accurate to ~1e-8 relative
    rtol = 1e-10 if model == "closed-form" else 1e-7
    assert nominal["loads"] == pytest.approx(affdl.stages.load, rel=rtol)
    assert nominal["total_time"] == pytest.approx(affdl.total_time, rel=rtol)
    assert nominal["altitude_loss"] == pytest.approx(affdl.altitude_loss, rel=rtol)


def _independent_loads(d, cutter_times):
    """Opening loads of the design's hardware with other cutter delays, by Eq. (43) as
    printed (staging.velocity), stage by stage."""
    p = d.problem
    rho, g, w = p.density, p.gravity, p.weight
    xs = p.shock_factors(d.operating_stages)
    loads = []
    for cut in cutter_times:
        q, t, row = d.q0, 0.0, []
        for k, area in enumerate(d.stages.drag_area):
            row.append(xs[k] * q * area)
            if k < len(cut):
                end = max(cut[k], t)  # a cutter firing before its stage opens skips it
                u0, ut = math.sqrt(2 * q / rho), math.sqrt(2 * w / (area * rho))
                q = 0.5 * rho * staging.velocity(end - t, u0, ut, g) ** 2 if end > t else q
                t = end
        loads.append(row)
    return np.array(loads)


def test_cutter_time_dispersion_against_an_independent_closed_form(affdl, tmp_path):
    n = 4000
    disp = read_dispersions({"cutter_time": 0.08})
    out = tmp_path / "s.parquet"
    r = run_montecarlo(affdl, disp, samples=n, seed=11, workers=0, out=str(out))
    df = pd.read_parquet(out)
    # the same samples' delays through Eq. (43) as printed: the same loads to rounding
    cuts = df[["cutter_time_1", "cutter_time_2"]].to_numpy()
    ind = _independent_loads(affdl, cuts)
    np.testing.assert_allclose(df[["load_1", "load_2", "load_3"]].to_numpy(), ind, rtol=1e-9)
    # independent samples (numpy's normal, 3-sigma truncation by rejection): the run's
    # percentiles must sit at the right place of the independent empirical CDF
    rng = np.random.default_rng(12345)
    nominal = np.array(affdl.stages.t[:2])
    z = rng.standard_normal((n, 2))
    while (np.abs(z) > 3).any():
        bad = np.abs(z) > 3
        z[bad] = rng.standard_normal(bad.sum())
    other = _independent_loads(affdl, nominal * (1 + 0.08 * z))
    for k in (1, 2):  # stage 1 opens at q0: not affected by the cutters
        for key, q in (("p50", 0.5), ("p90", 0.9), ("p99", 0.99)):
            frac = np.mean(other[:, k] <= r.stages[k]["load"][key])
            sigma = math.sqrt(q * (1 - q) * 2 / n)
            assert abs(frac - q) <= 4 * sigma, (k, key, frac)
    assert r.stages[0]["load"]["p99865"] == pytest.approx(affdl.stages.load[0], rel=1e-12)


def test_active_load_of_the_optimum_exceeds_dll_in_half_the_flights(rpv_optimum):
    # stage 2 opens at the q where cutter 1 fires: an earlier cutter (half of a symmetric
    # dispersion) means a higher q and a load above DLL, a later one a lower load
    n = 4000
    assert rpv_optimum.stages.load[1] == pytest.approx(16800.0, rel=1e-6)
    r = run_montecarlo(rpv_optimum, read_dispersions({"cutter_time": 0.05}), samples=n,
                       seed=5, workers=0)
    p2 = r.stages[1]["p_exceed"]
    assert abs(p2 - 0.5) <= 4 * math.sqrt(0.25 / n), p2
    lo, hi = r.stages[1]["p_exceed_ci"]
    assert lo < p2 < hi
    assert r.stages[0]["p_exceed"] == 0.0  # stage 1's load does not depend on a cutter


def test_failure_cases_against_the_closed_form_without_the_stage(affdl):
    disp = read_dispersions({"stage_skipped": "enumerate", "cutter_never_fires": "enumerate"})
    r = run_montecarlo(affdl, disp, samples=50, seed=1, workers=0)
    cases = {f["case"]: f for f in r.failures}
    assert len(cases) == 4
    # stage 2 skipped: the 100 ft^2 canopy opens where stage 2 would have, at 5.6 s;
    # the closed form of the hardware [26.9, 100] with its cutter at 5.6 s
    p = problem("rpv_class1_affdl", ["design.drag_areas=[26.9, 100.0]",
                                     "design.cutter_times=[5.6]", "limits.max_operating_stages=2"])
    two = design(p)
    skipped = cases["stage 2 skipped (cutter 2 fires at once)"]
    assert skipped["max_load"][2] == pytest.approx(two.stages.load[1], rel=1e-10)
    assert skipped["altitude_loss"]["p50"] == pytest.approx(two.altitude_loss, rel=1e-9)
    # cutter 1 never fires: 26.9 ft^2 settles at q_T = 167 psf > q_F, the flight never
    # gets to q_F and stages 2, 3 never open
    stuck = cases["cutter 1 never fires"]
    assert stuck["not_reached"] == 50 and stuck["max_load"][1:] == [0.0, 0.0]


def test_drawn_failures_are_summarized_apart(affdl):
    disp = read_dispersions({"stage_skipped": 0.2})
    r = run_montecarlo(affdl, disp, samples=2000, seed=2, workers=0)
    # a sample has a failure with probability 1 - 0.8^2 = 0.36
    assert abs(r.failed_samples / 2000 - 0.36) <= 4 * math.sqrt(0.36 * 0.64 / 2000)
    assert r.failures[0]["samples"] == r.failed_samples
    assert sum(s["exceed"] for s in r.stages[:1]) == 2000 - r.failed_samples  # 17,350 > DLL


def test_same_seed_same_table_locally_and_on_processes(affdl, tmp_path):
    disp = read_dispersions({"cutter_time": 0.05, "drag_area": 0.03, "weight": 0.01})
    a, b = tmp_path / "a.parquet", tmp_path / "b.parquet"
    ra = run_montecarlo(affdl, disp, samples=1000, seed=9, chunk_size=250, workers=0, out=str(a))
    rb = run_montecarlo(affdl, disp, samples=1000, seed=9, chunk_size=250, workers=2, out=str(b))
    pd.testing.assert_frame_equal(pd.read_parquet(a), pd.read_parquet(b))
    assert ra.to_dict()["stages"] == rb.to_dict()["stages"]
    rc = run_montecarlo(affdl, disp, samples=1000, seed=10, chunk_size=250, workers=0)
    assert rc.stages[0]["load"] != ra.stages[0]["load"]


@pytest.mark.slow
def test_same_seed_same_table_on_a_dask_local_cluster(affdl, tmp_path):
    import dask.distributed as distributed
    disp = read_dispersions({"cutter_time": 0.05, "shock_factor": 0.05})
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    ra = run_montecarlo(affdl, disp, samples=1200, seed=4, chunk_size=300, workers=0, out=str(a))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        rb = run_montecarlo(affdl, disp, samples=1200, seed=4, chunk_size=300,
                            scheduler=cluster.scheduler_address, out=str(b))
    assert rb.workers == cluster.scheduler_address
    pd.testing.assert_frame_equal(pd.read_csv(a), pd.read_csv(b))
    assert ra.to_dict()["stages"] == rb.to_dict()["stages"]


def test_draws_follow_their_distributions(affdl):
    nominal = nominal_from_design(affdl)
    disp = read_dispersions({"drag_area": {"half_width": 0.1, "distribution": "uniform"},
                             "weight": {"sigma": 0.02, "truncate": 2.0},
                             "dynamic_pressure": "10 psf"})
    s = draw(nominal, disp, 1, 0, 20000)
    a = s["drag_area"] / np.array(affdl.stages.drag_area)
    assert a.min() >= 0.9 and a.max() <= 1.1
    # uniform on +-10 %: standard deviation 0.1/sqrt(3), mean 1
    assert a.std() == pytest.approx(0.1 / math.sqrt(3), rel=0.03)
    w = s["weight"] / 4500.0 - 1.0
    assert np.abs(w).max() <= 0.04 + 1e-15  # truncated at 2 sigma
    # a normal truncated at 2 sigma has standard deviation 0.8796 sigma
    assert w.std() == pytest.approx(0.02 * 0.8796, rel=0.03)
    assert s["dynamic_pressure"].std() == pytest.approx(10.0 * 0.9865, rel=0.03)
    # the streams are the chunk's own: chunk 1 differs, chunk 0 repeats
    assert not np.array_equal(draw(nominal, disp, 1, 1, 10)["weight"], s["weight"][:10])
    assert np.array_equal(draw(nominal, disp, 1, 0, 10)["weight"], s["weight"][:10])


def test_wilson_interval():
    # Wilson (1927) at p = 0: [0, z^2 / (n + z^2)]; symmetric at p = 1/2
    z = 1.959963984540054
    assert wilson_interval(0, 10) == pytest.approx((0.0, z * z / (10 + z * z)))
    lo, hi = wilson_interval(50, 100)
    assert 0.5 - lo == pytest.approx(hi - 0.5)
    assert (lo, hi) == pytest.approx((0.4038, 0.5962), abs=1e-4)  # tabulated value


def test_histogram_percentiles_beyond_the_exact_limit():
    rng = np.random.default_rng(0)
    data = rng.normal(100.0, 10.0, 50_000)
    exact, binned = Accumulator(), Accumulator(exact_limit=10_000, bins=4096)
    for part in np.array_split(data, 10):
        exact.add(part)
        binned.add(part)
    assert not binned.exact and exact.exact
    width = (binned.edges[1] - binned.edges[0])
    for q in (50.0, 90.0, 99.0, 99.865):
        assert binned.percentile(q) == pytest.approx(exact.percentile(q), abs=width)
    assert binned.summary()["mean"] == pytest.approx(data.mean(), rel=1e-12)


@pytest.mark.slow
def test_batch_simulator_with_a_dive_angle_against_lsoda(affdl):
    # 25 deg, standard atmosphere: the fixed-step RK4 batch against the LSODA simulator
    # (rtol 1e-10): RK4 with 200 steps per stage is accurate to ~1e-7 here
    r = simulate(affdl, dive_angle=25.0, atmosphere="standard", ground=None)
    b = simulate_batch([affdl.q0], [affdl.stages.drag_area], [[5.6, 12.0]], 4500.0, 32.2,
                       50.0, deployment_altitude=10000.0, atmosphere="standard",
                       dive_angle=25.0)
    for k, st in enumerate(r.stages):
        assert b.q_end[0, k] == pytest.approx(st.q_end, rel=1e-6)
        assert b.altitude_loss[0, k] == pytest.approx(st.altitude_loss, rel=1e-6)
    assert b.final_time[0] == pytest.approx(r.final_time, rel=1e-6)


@pytest.mark.slow
def test_trajectory_model_runs_with_dispersed_dive_angle_and_density(affdl):
    disp = read_dispersions({"dive_angle": "3 deg", "density": 0.03, "cutter_time": 0.05})
    r = run_montecarlo(affdl, disp, samples=100, seed=1, model="trajectory", dive_angle=25.0,
                       atmosphere="standard", workers=0)
    # at 25 deg the trajectory bleeds q faster: lower loads than the vertical closed form
    assert r.nominal_flight["loads"][1] < affdl.stages.load[1]
    assert r.stages[1]["load"]["p50"] == pytest.approx(r.nominal_flight["loads"][1], rel=0.05)
    assert r.not_reached == 0 and r.altitude_loss["p50"] < affdl.altitude_loss


@pytest.mark.parametrize("table, key, says", [
    ({"cutter_time": -0.1}, "cutter_time", "zero or positive"),
    ({"drag_area": "lots"}, "drag_area", ""),
    ({"weight": "3 s"}, "weight", "force"),
    ({"wind": 0.1}, "wind", "unknown key"),
    ({"cutter_time": 0.4}, "cutter_time", "below 1"),
    ({"dynamic_pressure": [0.1, 0.2]}, "dynamic_pressure", "one value"),
    ({"shock_factor": {"sigma": 0.1, "distribution": "lognormal"}}, "shock_factor",
     "distribution"),
    ({"stage_skipped": 2.0}, "stage_skipped", "probability"),
    ({"dive_angle": "2 m"}, "dive_angle", "angle"),
])
def test_bad_dispersions(table, key, says):
    with pytest.raises(ProblemError) as info:
        read_dispersions(table)
    assert info.value.key == f"[dispersions] {key}" and says in str(info.value)


def test_dispersions_that_do_not_fit_the_design(affdl):
    with pytest.raises(ProblemError, match="one per cutter"):
        run_montecarlo(affdl, read_dispersions({"cutter_time": [0.1, 0.1, 0.1]}), samples=10)
    with pytest.raises(ProblemError, match="positive"):
        run_montecarlo(affdl, read_dispersions({"dynamic_pressure": "200 psf"}), samples=10)
    with pytest.raises(ProblemError, match="trajectory"):
        run_montecarlo(affdl, read_dispersions({"dive_angle": 0.1}), samples=10)
    with pytest.raises(ProblemError, match="trajectory"):
        run_montecarlo(affdl, None, samples=10, dive_angle=25.0)


def test_cli_json_keys_and_bad_input(tmp_path, capsys):
    code = main(["montecarlo", str(AFFDL), "--dispersions", str(GENERIC), "--samples", "500",
                 "--seed", "3", "--json", "--workers", "0", "--no-progress"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    assert {"samples", "seed", "dispersions", "stages", "altitude_loss", "final_q",
            "total_time"} <= set(out)
    assert out["samples"] == 500 and out["seed"] == 3
    assert out["dispersions"]["cutter_time"]["sigma_abs"] == pytest.approx([0.28, 0.6])
    for st in out["stages"]:
        assert set(st["load"]) == {"mean", "p50", "p90", "p99", "p99865"}
        assert 0.0 <= st["p_exceed"] <= 1.0 and len(st["p_exceed_ci"]) == 2
    for key in ("altitude_loss", "final_q", "total_time"):
        assert set(out[key]) == {"mean", "p50", "p90", "p99", "p99865"}
    bad = tmp_path / "bad.toml"
    bad.write_text("[dispersions]\ncutter_time = 'x'\n")
    code = main(["montecarlo", str(AFFDL), "--dispersions", str(bad), "--no-progress"])
    captured = capsys.readouterr()
    assert code == 2 and captured.out == "" and captured.err.count("\n") == 1
    code = main(["montecarlo", str(AFFDL), "--set", "dispersions.weight=-1", "--no-progress"])
    captured = capsys.readouterr()
    assert code == 2 and captured.out == "" and "[dispersions] weight" in captured.err


@pytest.mark.slow
def test_cli_text_plot_and_csv(tmp_path, capsys):
    png, csv = tmp_path / "mc.png", tmp_path / "s.csv"
    code = main(["montecarlo", str(AFFDL), "--dispersions", str(GENERIC), "--samples", "400",
                 "--plot", str(png), "--out", str(csv), "--workers", "0", "--no-progress"])
    text = capsys.readouterr().out
    assert code == 0 and png.stat().st_size > 10_000
    assert "P(> DLL)" in text and "seed: 0" in text and "95 % CI (Wilson)" in text
    df = pd.read_csv(csv)
    assert len(df) == 400 and {"cutter_time_1", "load_3", "altitude_loss"} <= set(df.columns)


@pytest.mark.slow
def test_trajectory_optimum_flown_by_the_batch_simulator():
    # the trajectory optimizer's hardware (25 deg, standard atmosphere) flown again by the
    # RK4 batch simulator: every load at DLL to the two integrators' ~1e-7, and half the
    # flights above DLL at the active stages under a cutter-time dispersion
    p = problem("rpv_class1")
    d, note = nominal_design(p, "optimal", "q0", None, "trajectory", 25.0, "standard")
    assert "trajectory optimum" in note and d.method == "hardware"
    n = 2000
    r = run_montecarlo(d, read_dispersions({"cutter_time": 0.05}), samples=n, seed=1,
                       model="trajectory", dive_angle=25.0, atmosphere="standard", workers=0)
    assert r.nominal_flight["loads"] == pytest.approx([16800.0] * 3, rel=1e-6)
    for k in (1, 2):
        assert abs(r.stages[k]["p_exceed"] - 0.5) <= 4 * math.sqrt(0.25 / n)


@pytest.mark.slow
def test_band_collapses_on_the_nominal_flight_with_zero_dispersions(affdl):
    # every flight is the nominal one, so at every time point all values are equal and
    # the 5, 50 and 95 % band is the nominal flight exactly (the trajectory model at a
    # dive with the standard atmosphere: the batch simulator's recorded states)
    r = run_montecarlo(affdl, read_dispersions(ZERO), samples=120, seed=3, model="trajectory",
                       dive_angle=25.0, atmosphere="standard", chunk_size=60, workers=0,
                       keep_plot_data=True)
    band = r.band
    assert band["samples"] == 120 and band["time"].size == 201
    for key in ("q", "altitude_loss"):
        assert np.isfinite(band[key]).all()
        for row in band[key]:
            np.testing.assert_array_equal(row, band[f"{key}_nominal"])
        assert band["resolution"][key] == 0.0
    # the nominal flight holds its end values after its end
    after = band["time"] > r.nominal_flight["total_time"]
    assert after.any() and (band["altitude_loss_nominal"][after]
                            == r.nominal_flight["altitude_loss"]).all()


@pytest.mark.parametrize("model", ["closed-form",
                                   pytest.param("trajectory", marks=pytest.mark.slow)])
def test_streamed_band_against_every_history_kept(affdl, model):
    # the band is streamed (fixed histograms per time point, merged chunk by chunk); the
    # same flights' histories all kept, sorted per time point, give the two order
    # statistics numpy's linear interpolation uses: the streamed percentile has an exact
    # rank, so it lies between them within the resolution the band reports (a bin width)
    disp = read_dispersions({"cutter_time": 0.05, "drag_area": 0.03, "dynamic_pressure": 0.05})
    samples, chunk = 300, 100
    r = run_montecarlo(affdl, disp, samples=samples, seed=5, model=model, chunk_size=chunk,
                       workers=0, keep_plot_data=True)
    band, nominal = r.band, r.nominal
    kept = {"q": [], "altitude_loss": []}
    for c in range(samples // chunk):
        h = histories(nominal, draw(nominal, disp, 5, c, chunk), band["time"])
        for key in kept:
            kept[key].append(h[key])
    for key, parts in kept.items():
        values = np.sort(np.concatenate(parts), axis=0)
        width = band["resolution"][key] * (1 + 1e-9)
        assert 0.0 < width
        for row, q in zip(band[key], (5.0, 50.0, 95.0)):
            h = q / 100.0 * (samples - 1)
            below, above = values[math.floor(h)], values[math.floor(h) + 1]
            assert (row >= below - width).all() and (row <= above + width).all(), (key, q)
        assert (band[key][0] <= band[key][1]).all() and (band[key][1] <= band[key][2]).all()


def test_trajectory_histories_against_the_closed_form(affdl):
    # vertical, constant density: the RK4 batch simulator's recorded q(t) and altitude
    # loss(t) against the closed form inside each stage (Eqs. 43, 45); the recorder is
    # linear between integration steps, a few 1e-4 relative just after a disreef where
    # q falls fastest
    disp = read_dispersions({"cutter_time": 0.05, "drag_area": 0.03})
    closed = nominal_from_design(affdl)
    traj = nominal_from_design(affdl, model="trajectory")
    s = draw(closed, disp, 1, 0, 50)
    times = np.linspace(0.0, 1.2 * affdl.total_time, 201)
    a, b = histories(closed, s, times), histories(traj, s, times)
    for key in ("q", "altitude_loss"):
        assert np.isfinite(b[key]).all()
        np.testing.assert_allclose(b[key], a[key], rtol=1e-3, atol=1e-6)
