"""envelope()'s grid from Python is checked before any point is computed, as the CLI's
--over is: an unknown key made every point a failed row (its error as the binding), a
key without a table raised IndexError, a string or a dict ValueError, one number
TypeError; a NaN value a failed point; deployment.dynamic_pressure (the envelope's own
answer) and a key given twice were taken silently; an unknown free variable made every
optimal q0 NaN."""

import pytest

import recopt
from helpers import problem

ALT = "deployment.altitude"


@pytest.fixture(scope="module")
def rpv():
    return problem("rpv_class1")


@pytest.mark.parametrize("over, match", [
    ([("deployment.bogus", [1.0])], r"^over = 'deployment\.bogus': a problem key that takes "
                                    r"one number"),
    ([("bogus", [1.0])], r"^over = 'bogus': a problem key that takes one number"),
    ([("design.alpha", [0.7])], r"^over = 'design\.alpha': a problem key that takes one "
                                r"number, outside \[design\]"),
    ([("deployment.dynamic_pressure", [300.0])], r"^over = 'deployment\.dynamic_pressure': "
                                                 r"a problem key other than"),
    ([(ALT, [5000.0]), (ALT, [6000.0])], r"^over = 'deployment\.altitude': each key once$"),
    ([(ALT, [float("nan")])], r"^over = nan: a finite number \(or a string with units\)"),
    ([(ALT, 5000.0)], r"^over = 5000\.0: a list of values of deployment\.altitude$"),
    ("altitude=5000:10000:2", r"^over = 'altitude=5000:10000:2': a list of \(\"table\.key\", "
                              r"values\) pairs"),
    ({ALT: [5000.0]}, r"^over = \{'deployment\.altitude': \[5000\.0\]\}: a list of"),
], ids=["unknown-key", "no-table", "design", "q0", "twice", "nan", "scalar", "str", "dict"])
def test_a_bad_grid_is_refused_before_any_point(rpv, over, match):
    with pytest.raises(recopt.ProblemError, match=match):
        recopt.envelope(rpv, over, optimal=False)


def test_an_unknown_free_variable_is_refused_once(rpv):
    with pytest.raises(recopt.ProblemError, match=r"^--free = \('bogus',\): a sequence of "
                                                  r"alpha, drag_area, q0$"):
        recopt.envelope(rpv, [(ALT, [5000.0])], free=("bogus",))


def test_a_grid_of_numbers_and_quantities_is_computed(rpv):
    res = recopt.envelope(rpv, [(ALT, [5000.0, "10000 ft"])], optimal=False)
    assert [r[ALT] for r in res.rows] == [5000.0, "10000 ft"]
    assert all(r["equal_alpha_q0"] > 0 for r in res.rows)
