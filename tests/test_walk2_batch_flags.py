"""``recopt batch`` options that were ignored without a word.

Found by walking through the batch command as a new user: each ran the whole batch
(exit 0) as if the option had not been given, its help saying "with --optimize" or
"with --scheduler". Each must be refused before any case runs: exit 2, nothing on
stdout, one line on stderr naming the option and its value, no file written.
"""

from __future__ import annotations

import pytest

from helpers import cli, problem_path, refused

SWEEP = problem_path("sweeps/rpv_lhs_small.toml")


@pytest.mark.parametrize("option, value", [
    (["--free", "drag_area"], "drag_area"), (["--certify"], "True"),
    (["--time-limit", "5"], "5"), (["--connect-timeout", "5"], "5")])
def test_an_option_of_what_the_batch_does_not_do(tmp_path, option, value):
    run = cli("batch", SWEEP, "--out", tmp_path / "o.csv", "--no-progress", "--workers", "0",
              *option)
    refused(run, option[0], value)
    assert list(tmp_path.iterdir()) == []


def test_a_sweep_run_free_without_an_objective(tmp_path):
    sweep = tmp_path / "s.toml"
    sweep.write_text(f'[base]\nfile = "{problem_path("rpv_class1.toml")}"\n'
                     '[sweep]\nmethod = "grid"\n'
                     '"deployment.weight" = { start = 4000.0, stop = 5000.0, num = 2 }\n'
                     '[run]\nfree = ["drag_area"]\n')
    refused(cli("batch", sweep, "--out", tmp_path / "o.csv", "--no-progress", "--workers",
                "0"), "[run] free", "drag_area")
