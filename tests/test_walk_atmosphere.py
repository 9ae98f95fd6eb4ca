"""Walkthrough: a flight in the standard atmosphere must start inside its tables.

Found by flying the RPV from a deployment altitude the file's fixed density allows but
the 1976 tables (-16,000 to 282,000 ft) do not cover, with ``--atmosphere standard``:
the layer formulas, extrapolated, overflow to NaN at the first step.
"""

import pytest

from helpers import cli, problem_path

RPV = problem_path("rpv_class1.toml")  # a fixed density: any ALT_0 above ALT_F is read


def _refused(done):
    assert done.returncode == 2, (done.returncode, done.stderr)
    assert done.stdout == ""
    line, = done.stderr.strip().splitlines()
    assert "[deployment] altitude = 1000000" in line and "-16,000 to 282,000 ft" in line


@pytest.mark.parametrize("argv", [
    # was: CasADi's "NaN detected for output ode" warnings, then "no answer: cvodes
    # failed", exit 1
    ("simulate", "--atmosphere", "standard"),
    ("simulate", "--compare-atmospheres"),
    ("report", "--simulate", "atmosphere=standard", "--envelope", "none"),
    # was: 13 lines of CasADi warnings from the NLP's Jacobian, exit 1
    ("optimize", "--model", "trajectory", "--objective", "q0", "--atmosphere", "standard"),
    # was: flown on NaN densities: every flight "never reaches the end q", exit 0
    ("montecarlo", "--model", "trajectory", "--atmosphere", "standard", "--samples", "16",
     "--workers", "0", "--no-progress"),
])
def test_a_deployment_above_the_standard_atmosphere_is_bad_input(argv, tmp_path):
    command, *options = argv
    if command == "report":
        options += ["-o", tmp_path / "r.html"]
    _refused(cli(command, RPV, "--set", "deployment.altitude=1e6", *options))


def test_the_same_deployment_with_the_files_constant_density_is_flown():
    done = cli("simulate", RPV, "--set", "deployment.altitude=1e6", "--json")
    assert done.returncode == 0, done.stderr
