"""Walkthrough: "what would have to change" never proposes a q0 the problem refuses.

Found following docs/report-examples.md's first trial step of Sec. IV.A
(``--set design.alpha=0.99 --set design.deployment_q=given --set design.last_alpha=0.99``,
t_DR2 = 57.74 s against the 12 s cutter): the diagnosis proposed "with the same alphas,
q0 at most 32.3 psf meets it", below q_F = 50 psf, which the problem reader refuses.
"""

import re

import pytest

from helpers import problem
from recopt import design
from recopt.units import text

TRIAL = ["design.alpha=0.99", "design.deployment_q=given", "design.last_alpha=0.99"]


def _lines(d):
    return [text(m, "report") for m in d.diagnosis]


def test_a_cutter_time_no_q0_above_q_f_meets_is_said_so():
    d = design(problem("rpv_class1", overrides=TRIAL))
    line = next(s for s in _lines(d) if s.startswith("reefing cutter time"))
    assert "no q0 above q_F = 50 psf meets it" in line, line
    assert "q0 at most 32.3 psf" in line  # the scaled value, said as what it would take


def test_a_proposed_q0_meets_its_limit():
    # reference: at fixed alphas with load-limited drag areas and no payload drag the
    # altitude loss scales as q0 (Eqs. 13, 45), so the proposed q0 gives z_N = the limit,
    # to the closed form's float rounding (1e-9)
    d = design(problem("rpv_class1", overrides=TRIAL))
    line = next(s for s in _lines(d) if s.startswith("altitude loss z_N"))
    q0 = float(re.search(r"q0 at most ([\d.]+) psf meets it", line).group(1))
    assert q0 > 50.0
    again = design(problem("rpv_class1", overrides=TRIAL + [f"deployment.dynamic_pressure={q0}"]))
    # the printed q0 is rounded to 0.1 psf: z_N within that rounding of the 7,000 ft limit
    assert again.altitude_loss == pytest.approx(7000.0, rel=0.05 / q0)
