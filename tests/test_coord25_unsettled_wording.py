"""The computed-load iteration's "does not settle" sentence reads as a sentence.

The walkthrough's Electron-like stage: "at iteration 5 its trial of X_S per stage 0.5799 is
for N = 3 stages again: ... and started again from the largest effective X_S it came back"
(a restart's trial is one X_S for every stage, and the last clause had lost its object).
"""

from helpers import problem
from recopt.inflation.computed import _cycle, _unsettled


def test_a_restarts_trial_is_one_shock_factor_for_every_stage():
    p = problem("rpv_class1", ("parachute.shock_factor=computed",))
    restart = str(_unsettled(p, 5, 0.5799, None, _cycle([3], 3)))
    assert "its trial of one X_S for every stage, 0.5799, is for N = 3 stages again" in restart
    assert restart.endswith("it came back to N = 3"), restart
    per_stage = str(_unsettled(p, 7, (0.5, 0.25), None, "is refused: more stages"))
    assert "its trial of X_S per stage 0.5, 0.25 is refused" in per_stage, per_stage
