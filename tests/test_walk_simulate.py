"""Walkthrough: the simulator's flight before line stretch meets the ground too.

Found by flying the RPV with ``--set inflation.deployment_time=20``: the payload falls
for 20 s before its canopy stretches its lines, and from 10,000 ft at 626 ft/s it reaches
the ground after about 12.2 s. The flight went on to t = 20 s and 8,953 ft below the ground,
then reported the ground at t = 20 s.
"""

import math
import warnings

import pytest

from helpers import problem
from recopt import design, simulate


@pytest.fixture(scope="module")
def falls_before_line_stretch():
    p = problem("rpv_class1", overrides=["inflation.deployment_time=20"])
    return p, design(p)


def test_the_ground_stops_the_fall_before_line_stretch(falls_before_line_stretch):
    p, d = falls_before_line_stretch
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = simulate(d, inflation=True)
    said = [str(w.message) for w in caught]
    assert any("before line stretch" in m for m in said), said
    assert any(m.startswith("Mach 0.911") for m in said), said  # at 12 s of free fall
    assert not r.success and "before line stretch" in str(r.message)
    # reference: without payload drag the fall is free, h(t) = h0 - V0 t - g t^2 / 2, so it
    # reaches h = 0 at t = (sqrt(V0^2 + 2 g h0) - V0) / g; the simulator's integration
    # (rtol 1e-10) and its ground event (1e-12 s) agree with it well within 1e-8
    g, h0 = p.gravity, p.deployment_altitude
    v0 = math.sqrt(2.0 * d.q0 / p.density)
    t_ground = (math.sqrt(v0 * v0 + 2.0 * g * h0) - v0) / g
    first = r.stages[0]
    assert first.end_trigger == "ground"
    assert first.t_end == pytest.approx(t_ground, rel=1e-8)
    assert first.t_start == first.t_end  # its canopy never opened
    assert first.altitude_end == 0.0
    assert min(r.history()["altitude"]) >= 0.0


def test_without_a_ground_the_fall_goes_on_to_line_stretch(falls_before_line_stretch):
    _, d = falls_before_line_stretch
    with pytest.warns(UserWarning, match="Mach 1.104"):  # a free fall of 20 s
        r = simulate(d, inflation=True, ground=None)
    assert r.success and r.stages[0].t_start == 20.0
