"""Walkthrough: dispersion files the Monte Carlo must refuse before it flies a sample.

Found by mutating problems/dispersions/generic.toml for ``recopt montecarlo``; every
refusal is bad input: one line on stderr naming the key, exit 2, nothing on stdout.
"""

import math

import pytest

from helpers import cli, problem_path

PAYLOAD = problem_path("../docs/examples/payload_si.toml")  # density = "mean"
RPV = problem_path("rpv_class1.toml")  # a fixed density


def _dispersions(tmp_path, body):
    path = tmp_path / "d.toml"
    path.write_text("[dispersions]\n" + body + "\n")
    return path


def _montecarlo(problem, dispersions, *extra):
    return cli("montecarlo", problem, "--dispersions", dispersions, "--samples", "64",
               "--workers", "0", "--no-progress", *extra)


def _refused(done, *words):
    assert done.returncode == 2, (done.returncode, done.stderr)
    assert done.stdout == ""
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    for word in words:
        assert word in lines[0], lines[0]


@pytest.mark.parametrize("truncate", [1e-300, 0.05])
def test_a_truncation_too_narrow_for_the_sampler_is_bad_input(tmp_path, truncate):
    # was: accepted as within (0, 10], then the rejection sampler gave up: exit 3,
    # "internal error (RuntimeError: truncated normal: rejection did not finish)"
    d = _dispersions(tmp_path, f"cutter_time = {{sigma = 0.05, truncate = {truncate!r}}}")
    _refused(_montecarlo(RPV, d), "[dispersions] cutter_time", "truncate", "[0.1, 10]")


def test_the_narrowest_truncation_allowed_is_drawn_within_it(tmp_path):
    import numpy as np

    from recopt import design, load_problem
    from recopt.montecarlo.dispersions import TRUNCATION_RANGE, read_dispersions
    from recopt.montecarlo.flight import nominal_from_design
    from recopt.montecarlo.sampling import draw

    low = TRUNCATION_RANGE[0]
    d = read_dispersions({"weight": {"sigma": 0.01, "truncate": low}})
    nominal = nominal_from_design(design(load_problem(RPV)))
    w = draw(nominal, d, seed=0, chunk=0, count=20_000)["weight"]
    # every draw within its bound (the reference: the definition of the truncation)
    assert np.all(np.abs(w / nominal.weight - 1.0) <= 0.01 * low * (1 + 1e-12))
    assert not math.isclose(float(w.std()), 0.0)


@pytest.mark.parametrize("problem,extra", [
    (PAYLOAD, ()),  # closed form, density = "mean": the standard atmosphere at ALT_0
    (RPV, ("--model", "trajectory", "--atmosphere", "standard")),
])
@pytest.mark.parametrize("sigma", ['"5000 m"', '"1e90 ft"'])
def test_an_altitude_dispersion_beyond_the_standard_atmosphere_is_bad_input(
        tmp_path, problem, extra, sigma):
    # was: flown; the samples beyond the atmosphere's tables had NaN density, loads and
    # altitude loss, and counted as within every limit ("reached", no load over DLL)
    d = _dispersions(tmp_path, f"altitude = {sigma}")
    _refused(_montecarlo(problem, d, *extra), "[dispersions] altitude",
             "-16,000 to 282,000 ft")


def test_an_altitude_dispersion_with_a_fixed_density_is_flown(tmp_path):
    # the closed form with the file's density does not look the altitude up
    d = _dispersions(tmp_path, 'altitude = "5000 m"')
    done = _montecarlo(RPV, d, "--json")
    assert done.returncode == 0, done.stderr
