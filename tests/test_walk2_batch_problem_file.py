"""``recopt batch`` given a problem file says so, instead of naming its tables as
unknown tables of a sweep file."""

from __future__ import annotations

from helpers import cli, problem_path


def test_a_problem_file_is_not_a_sweep(tmp_path):
    # was: "[problem] = '(table)': unknown table of a sweep file; allowed: [base], ..."
    path = problem_path("rpv_class1.toml")
    run = cli("batch", path, "--out", tmp_path / "o.csv", "--no-progress")
    lines = run.stderr.strip().splitlines()
    assert run.returncode == 2 and run.stdout == "" and len(lines) == 1, run.stderr
    assert str(path) in lines[0] and "is a problem file, not a sweep file" in lines[0]
    assert list(tmp_path.iterdir()) == []
