"""simulate_batch from Python checks what it integrates: NaN inputs flew as cases that
never end (NaN results), a weight, gravity or density of 0 divided by zero (a numpy
warning), a negative q0 took a square root of it, one q0 too many a broadcasting
ValueError, substeps = 10**9 ran until memory ran out, horizon = inf was a march without
a bound, and cutter times that decrease flew a stage of negative length."""

import numpy as np
import pytest

import recopt

# the RPV's equal-alpha hardware, close enough: 3 stages, cutters at 6.9 s and 12 s
BASE = dict(q0=np.array([400.0]), drag_areas=np.array([[30.0, 55.0, 100.0]]),
            cutter_times=np.array([[6.9, 12.0]]), weight=4500.0, gravity=32.2, final_q=50.0,
            density=0.001967)


def _run(**changes):
    return recopt.simulate_batch(**{**BASE, **changes})


@pytest.mark.parametrize("key, value, allowed", [
    ("q0", np.array([np.nan]), "finite and > 0"),
    ("q0", np.array([-400.0]), "finite and > 0"),
    ("q0", np.array([400.0, 300.0]), r"finite and > 0: a number or an array of shape \(1,\)"),
    ("weight", 0.0, "finite and > 0"),
    ("gravity", 0.0, "finite and > 0"),
    ("density", 0.0, "finite and > 0"),
    ("final_q", np.nan, "finite and > 0"),
    ("density_scale", np.nan, "finite and > 0"),
    ("payload_drag_area", -5.0, "finite and >= 0"),
    ("drag_areas", np.array([[np.nan, 55.0, 100.0]]), "finite and >= 0"),
    ("drag_areas", np.array([[30.0, 55.0, 0.0]]), r"the last stage's drag area"),
    ("drag_areas", np.zeros((0, 3)), r"an array of shape \(cases, stages\)"),
    ("cutter_times", np.array([[6.9]]), r"an array of shape \(1, 2\)"),
    ("cutter_times", np.array([[12.0, 6.9]]), "times from deployment that do not decrease"),
    ("cutter_times", np.array([[np.nan, 6.9]]), "finite and >= 0"),
    ("substeps", 10**9, "a whole number from 1 to 100,000"),
    ("substeps", 2.5, "a whole number from 1 to 100,000"),
    ("horizon", np.inf, r"a finite time > 0 s"),
    ("record_times", np.array([np.nan]), "a one-dimensional increasing array of finite"),
])
def test_a_bad_input_is_refused_by_name(key, value, allowed):
    with pytest.raises(recopt.ProblemError, match=rf"^{key} = .*: {allowed}"):
        _run(**{key: value})


def test_the_checked_inputs_still_fly():
    r = _run()
    assert r.reached.all() and r.final_q == pytest.approx([50.0], rel=1e-9)
