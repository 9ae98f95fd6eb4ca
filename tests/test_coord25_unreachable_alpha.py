"""Load-limited stages with payload drag that no alpha of [0, 1) takes to q_F: alpha = 1,
an unbounded time and altitude loss, as without payload drag.

The walkthrough's air-launched store at N = 1 (205 psf, 0.22 ft^2 of payload drag): the
root of Eq. (19) with payload drag was bracketed in [0, 1 - 1e-15], so with no root the
bisection ended at its top, alpha = 1 - 3e-14, and the design showed t_N = 83.56 s and
z_N = 15,440 ft, the time it takes to come within rounding of q_T = 36.3 psf, for a stage
that never reaches q_F = 12 psf. Without payload drag Eq. (19) gives alpha = 1.145 and the
same design says "unbounded".
"""

import math
import tomllib

from test_walk8_montecarlo_inflation import STORE

from helpers import cli
from recopt import design
from recopt.problem import problem_from_dict


def test_no_alpha_reaches_q_f_with_payload_drag_is_unbounded():
    p = problem_from_dict(tomllib.loads(STORE))
    d = design(p, stages=1)
    assert d.stages.alpha[0] == 1.0
    assert not math.isfinite(d.total_time) and not math.isfinite(d.altitude_loss)
    assert not d.feasible
    plain = design(p.with_values(payload_drag_area=0.0), stages=1)
    assert not math.isfinite(plain.total_time)  # the same answer without payload drag


def test_the_design_text_says_unbounded(tmp_path):
    path = tmp_path / "store.toml"
    path.write_text(STORE)
    r = cli("design", path, "--stages", "1")
    assert r.returncode == 1, r.stderr
    assert "total time t_N = unbounded   altitude loss z_N = unbounded" in r.stdout, r.stdout
