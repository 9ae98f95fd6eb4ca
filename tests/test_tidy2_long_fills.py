"""A fill, ramp-down or deployment phase too long to be marched is bad input naming it.

The bound is recopt.inflation.marching's: at most STEPS 2^MAX_LEVEL = 1,536 Runge-Kutta
steps, each at most STEP_RATE = 1/32 of the rate sqrt(g kappa) of the drag area the piece
reaches, so at most 48 / sqrt(g kappa) s, with kappa = g rho S / (2 W_T): 48 V_t / g,
V_t = sqrt(2 W_T / (rho S)) the terminal speed at that drag area S. The message prints
both S and the longest time to 6 significant digits, so each is within 5e-6 of its value
and the longest time recomputed from the printed S within 1e-5 of the one printed.
"""

import math
import re

import pytest

from helpers import cli, problem_path

COMPUTED = 'parachute.shock_factor="computed"'


def _refusal(name, *overrides):
    args = ["design", str(problem_path(name))]
    for item in (COMPUTED, *overrides):
        args += ["--set", item]
    out = cli(*args)
    assert out.returncode == 2 and out.stdout == "", (out.returncode, out.stdout, out.stderr)
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, lines
    return lines[0]


def _check_bound(line, weight, density, gravity=32.2):
    found = re.search(r"at most ([0-9.e+]+) s of one that reaches ([0-9.e+]+) ft\^2", line)
    assert found, line
    longest, area = float(found[1]), float(found[2])
    expected = 48.0 * math.sqrt(2.0 * weight / (density * area)) / gravity
    assert longest == pytest.approx(expected, rel=1e-5), \
        f"expected the longest piece {expected:.6g} s within 1e-5, got {longest:.6g}: {line}"
    assert line.endswith("a shorter one is allowed"), line


def test_a_fill_too_long_names_its_stage():
    # the RPV (W_T = 4,500 lbf, rho = 0.001967): only stage 2 has n = 1e5, so only its fill
    # (t_f = n D0 / V, thousands of seconds) can be too long
    line = _refusal("rpv_class1", "inflation.fill_constant=[14, 100000, 14]")
    # after the problem file's name (tests/test_tidy3_long_fill_sources.py)
    assert "[inflation] fill_constant = 100000.0: the fill of stage 2 (parachute stage 1, its " \
           "disreef inflation) lasts " in line, line
    _check_bound(line, 4500.0, 0.001967)


def test_a_fill_too_long_names_its_parachute_stage():
    # low_g: stages 1-3 on parachute stage 1, 4-6 on parachute stage 2 (W_T = 6,000 lbf,
    # rho = 0.001722); stage 4 is the first inflation of the second parachute
    line = _refusal("low_g", "inflation.fill_constant=[14, 14, 14, 100000, 14, 14]")
    assert "fill_constant = 100000.0: the fill of stage 4 (parachute stage 2, its reefed " \
           "inflation) lasts " in line, line
    _check_bound(line, 6000.0, 0.001722)


def test_a_ramp_down_too_long_names_its_stage():
    line = _refusal("rpv_class1", "inflation.overinflation=1.3",
                    "inflation.overinflation_time=[0.2, 0.2, 5000]")
    assert "[inflation] overinflation_time = 5000.0: the ramp-down of stage 3 (parachute " \
           "stage 1, its disreef inflation) lasts 5000 s" in line, line
    _check_bound(line, 4500.0, 0.001967)


def test_a_deployment_time_too_long_is_refused():
    # crew escape: from deployment to line stretch the vehicle flies on its 7 ft^2 of
    # payload drag alone (W_T = 400 lbf, rho = 0.002276): 48 V_t / g = 334.04 s at most
    line = _refusal("crew_escape", "inflation.deployment_time=1000")
    assert "[inflation] deployment_time = 1000.0: the flight from deployment to line " \
           "stretch lasts 1000 s" in line, line
    assert "reaches 7 ft^2" in line, line
    _check_bound(line, 400.0, 0.002276)
