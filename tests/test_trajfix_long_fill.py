"""A fill constant too long for the trajectory optimizer's shooting is bad input
(docs/trajectory.md, "Long fills").

The optimizer starts from complete fills, each flown by the NLP's own 48 RK4 steps. A fill
long for the time scale 1 / sqrt(g kappa) of its drag area takes steps beyond RK4's
stability: on the bundled problems every start sampled flew with steps up to 2.0 of that
scale, and every one that overflowed had steps of 2.12 or more (crew escape from
n = 40,000, RPV from 13,133, low g from 16,369); the overflowing start stopped IPOPT at its
first iterate and the answer was ``not_converged`` with no reason. Such a fill constant is
now refused, with the largest one this problem's start allows.
"""

from __future__ import annotations

import pytest

from helpers import cli, problem_path


@pytest.mark.slow  # the closed-form start, the step model's solve, two NLPs built
def test_a_fill_constant_beyond_the_shootings_steps_is_refused_in_one_line():
    r = cli("optimize", problem_path("crew_escape"), "--model", "trajectory", "--objective",
            "q0", "--fill-constant", "1e5")
    code, out, err = r.returncode, r.stdout, r.stderr
    assert code == 2 and out == "", (code, out)
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(
        "recopt: error: --fill-constant = 100000.0: the fill constant n of t_f = n D / V, at "
        "most 37,700 for this problem: beyond it the 48 RK4 steps of a complete fill of the "
        "optimizer's start are each longer than 2 / sqrt(g kappa)"), err
