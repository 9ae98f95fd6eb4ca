"""Progress bars: on stderr only when asked or on a terminal; stdout stays the answer."""

import json

from helpers import problem_path
from recopt.cli import main

ENVELOPE = ["envelope", str(problem_path("rpv_class1")), "--over",
            "altitude=9000:11000:2", "--no-optimal", "--json"]


def test_no_bar_when_stderr_is_not_a_terminal(capsys):
    assert main(ENVELOPE) == 0
    cap = capsys.readouterr()
    assert "envelope" not in cap.err and "%|" not in cap.err
    json.loads(cap.out)


def test_bar_when_asked(capsys):
    assert main([*ENVELOPE, "--progress"]) == 0
    cap = capsys.readouterr()
    assert "envelope" in cap.err and "/2 [" in cap.err  # a bar over the 2 grid points
    json.loads(cap.out)  # the bar never reaches stdout


def test_stages_auto_bar_when_asked(capsys):
    main(["optimize", str(problem_path("low_g")), "--stages", "auto", "--max-stages", "5",
          "--check", "none", "--json", "--progress"])
    cap = capsys.readouterr()
    assert "optimize N" in cap.err
    json.loads(cap.out)
