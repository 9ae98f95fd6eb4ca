"""The trajectory text shows every number finite and says when its table is no design.

Found at --fill-constant 1e5 on the crew escape: IPOPT stops at its first point, whose
table printed an alpha of -inf, a nan, a 52-digit load and a fill time of -0.00.
"""

import math

from recopt.cli.trajopt import _fmt, _table_title


def test_numbers_are_finite_fixed_point_or_powers_of_ten():
    assert [_fmt(v) for v in (None, math.inf, -math.inf, math.nan)] == ["-"] * 4
    assert _fmt(-1e-9) == "0.00" and _fmt(-0.004) == "0.00" and _fmt(-0.006) == "-0.01"
    assert _fmt(1.854190409196791e51, 0) == "1.8542e+51"
    assert _fmt(12000.0, 0) == "12,000" and _fmt(0.32441, 4) == "0.3244"


def test_a_table_that_is_no_optimum_says_so():
    assert _table_title("optimal") == ""
    for status in ("not_converged", "infeasible"):
        assert "not a design to fly" in _table_title(status)
