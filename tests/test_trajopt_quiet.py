"""A trajectory solve whose trial points overflow answers without CasADi's warnings.

Found by the walkthrough: ``recopt optimize problems/rpv_class1.toml --model trajectory
--objective q0 --fill-constant 1e4`` wrote 126 lines of CasADi warnings to stderr ("Inf
detected for output g", "Failed to calculate multipliers"), one per evaluation at a trial
point IPOPT backed off from, before its one-line answer. A fill of n = 1e5 on the crew
escape problem overflows the same way in a fraction of the time.
"""

import pytest
from test_midaudit_fixed_hardware import CREW_3000

from helpers import problem
from recopt.trajopt import optimize_trajectory


@pytest.mark.slow  # a trajectory NLP built and solved: about 0.7 CPU-s
@pytest.mark.filterwarnings("error::RuntimeWarning")  # numpy's overflow warnings are output too
def test_a_solve_through_overflowing_trial_points_writes_nothing(capfd):
    # from the closed-form start n = 1e5 is now refused as too long for the shooting's steps
    # (tests/test_trajfix_long_fill.py); a start given, as the multi-start gives its own, is
    # still flown: the crew escape's N = 3,000 optimum
    r = optimize_trajectory(problem("crew_escape"), "altitude", fill_constant=1e5,
                            start=CREW_3000)
    out, err = capfd.readouterr()
    assert "CasADi" not in out + err
    assert not r.success  # a fill this slow meets no limit: an answer, not an optimum
