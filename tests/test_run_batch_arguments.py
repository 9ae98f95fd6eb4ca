"""run_batch from Python refuses what it cannot run by name, before any output is made:
a Problem or None for the batch raised AttributeError, a dict for the options too, and the
worker count had no bound (the CLI's --workers stops at 1,024)."""

import pytest

from helpers import problem
from recopt.batch import run_batch
from recopt.batch.pool import MAX_WORKERS
from recopt.errors import ProblemError

SWEEP = "problems/sweeps/rpv_lhs_small.toml"


@pytest.mark.parametrize("kwargs, key", [
    ({"path_or_cases": None}, "path_or_cases"),
    ({"path_or_cases": problem("low_g")}, "path_or_cases"),
    ({"path_or_cases": SWEEP, "options": {"optimize": "altitude"}}, "options"),
    ({"path_or_cases": SWEEP, "workers": MAX_WORKERS + 1}, "--workers"),
    ({"path_or_cases": SWEEP, "workers": True}, "--workers"),
])
def test_refused_by_name_before_any_output(tmp_path, kwargs, key):
    out = tmp_path / "rows.csv"
    with pytest.raises(ProblemError, match=key):
        run_batch(out=str(out), progress=False, **kwargs)
    assert not any(tmp_path.iterdir())
