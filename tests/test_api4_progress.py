"""batch and montecarlo follow the rule of every long run (tests/test_progress.py): a bar
on stderr only on a terminal or with --progress, so a script's log gets none."""

import pytest

from helpers import problem_path
from recopt.cli import main

MONTECARLO = ["montecarlo", str(problem_path("crew_escape")), "--samples", "200",
              "--workers", "0"]


def _batch(tmp_path):
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(f'[base]\nfile = "{problem_path("crew_escape").as_posix()}"\n'
                     '[sweep]\n"deployment.weight" = [380, 400]\n')
    return ["batch", str(sweep), "--out", str(tmp_path / "out.csv"), "--workers", "0"]


@pytest.mark.parametrize("command", ["montecarlo", "batch"])
def test_no_bar_unless_asked(command, tmp_path, capsys):
    argv = MONTECARLO if command == "montecarlo" else _batch(tmp_path)
    assert main(argv) in (0, 1)
    assert "%|" not in capsys.readouterr().err
    assert main([*argv, "--no-progress"]) in (0, 1)
    assert "%|" not in capsys.readouterr().err


@pytest.mark.parametrize("command", ["montecarlo", "batch"])
def test_bar_when_asked(command, tmp_path, capsys):
    argv = MONTECARLO if command == "montecarlo" else _batch(tmp_path)
    assert main([*argv, "--progress"]) in (0, 1)
    assert "%|" in capsys.readouterr().err
