"""``recopt optimize --progress`` draws a bar over the N of ``--stages auto`` only; with
one N it was ignored without a word, and is now refused as bad input."""

from __future__ import annotations

from helpers import cli, problem_path

RPV = problem_path("rpv_class1.toml")


def test_progress_without_stages_auto():
    run = cli("optimize", RPV, "--progress")
    lines = run.stderr.strip().splitlines()
    assert run.returncode == 2 and run.stdout == "" and len(lines) == 1, run.stderr
    assert "--progress" in lines[0] and "only with --stages auto" in lines[0]


def test_no_progress_with_one_n_still_runs():
    run = cli("optimize", RPV, "--no-progress", "--no-check")
    assert run.returncode in (0, 1) and run.stdout and run.stderr == "", run.stderr
