"""``recopt optimize`` options that were ignored or overridden without a word.

Found by walking through the closed-form optimizer as a new user: each ran a whole
optimization (exit 0 or 1) as if the option had not been given. Each must be refused up
front: exit 2, nothing on stdout, one line on stderr naming the option and its value.
"""

from __future__ import annotations

import pytest

from helpers import cli, problem_path, refused

RPV = problem_path("rpv_class1.toml")


@pytest.mark.parametrize("stages", [[], ["--stages", "3"]])
def test_max_stages_without_stages_auto(stages):
    # was: the one-N optimum, exit 1, --max-stages ignored (design refuses the same)
    refused(cli("optimize", RPV, *stages, "--max-stages", "4"), "--max-stages",
            "only with --stages auto")


def test_check_full_and_no_check_together():
    # was: --no-check won over --check full without a word
    refused(cli("optimize", RPV, "--check", "full", "--no-check"), "--check", "full")


def test_no_check_alone_and_with_check_none_still_run():
    run = cli("optimize", RPV, "--check", "none", "--no-check")
    assert run.returncode in (0, 1) and run.stdout and "error" not in run.stderr
