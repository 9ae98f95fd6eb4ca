"""Every command and the Python block of docs/tutorial.md run as written."""

import shlex
import shutil

import pytest

from helpers import ROOT
from recopt.cli import main

TUTORIAL = ROOT / "docs" / "tutorial.md"


def _blocks(kind):
    text = TUTORIAL.read_text(encoding="utf-8")
    return [b.split("\n", 1)[1] for b in text.split("```")[1::2] if b.startswith(kind + "\n")]


COMMANDS = [line[2:] for block in _blocks("console") for line in block.splitlines()
            if line.startswith("$ ")]


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    shutil.copytree(ROOT / "docs" / "examples", tmp_path / "docs" / "examples")
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_the_tutorial_has_commands_and_python():
    assert len(COMMANDS) >= 10 and len(_blocks("python")) == 1
    assert {c.split()[1] for c in COMMANDS} >= {"design", "optimize", "simulate", "batch",
                                                "envelope", "report"}


@pytest.mark.slow
@pytest.mark.parametrize("command", COMMANDS)
def test_tutorial_command_runs(command, workdir, capsys):
    # a command the tutorial says answers "no" carries "# exit 1"; every other exits 0
    expected = int(command.split("# exit ")[1]) if "# exit " in command else 0
    argv = shlex.split(command, comments=True)
    assert argv[0] == "recopt"
    code = main(argv[1:])
    cap = capsys.readouterr()
    assert code == expected, f"`{command}` exited {code}: {cap.err[-500:]}"
    assert cap.out.strip()
    for word in argv:  # every file the command names is written
        if word.endswith((".csv", ".png", ".html")):
            assert (workdir / word).stat().st_size > 0, word


@pytest.mark.slow
def test_tutorial_python_runs(workdir, capsys):
    exec(compile(_blocks("python")[0], str(TUTORIAL), "exec"), {})
    out = capsys.readouterr().out
    assert "True 2" in out and "optimal" in out and "cases," in out
