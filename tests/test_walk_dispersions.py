"""Walkthrough: dispersion files the Monte Carlo must refuse before it flies a sample.

Found by mutating problems/dispersions/generic.toml for ``recopt montecarlo``; every
refusal is bad input: one line on stderr naming the key, exit 2, nothing on stdout.
"""

import math

import pytest

from helpers import cli, problem_path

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
