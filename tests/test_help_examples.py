"""Every example in ``recopt SUBCOMMAND --help`` runs: read off the help text, then run.

Examples are the backticked commands and option snippets of a description or epilog and
the ``e.g.`` of an option's help. A snippet without a problem file runs on the RPV example.
"""

import argparse
import re
import shlex

import pytest

from helpers import ROOT, problem_path
from recopt.cli import build_parser, main

RPV = str(problem_path("rpv_class1"))


def _subparsers():
    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return action.choices


def _option_examples(name, sub):
    """(name, words) of each option's ``e.g.`` example."""
    for action in sub._actions:
        for example in re.findall(r"e\.g\. ([^;)]*)", action.help or ""):
            for part in example.split(" or "):
                words = shlex.split(part.strip())
                if not words[0].startswith("-"):
                    if "://" in words[0]:  # a network address: tests use only local ports
                        continue
                    words = [action.option_strings[-1], *words]
                yield name, words


def _text_examples(name, sub):
    """(name, words) of each backticked example of the description and epilog."""
    for snippet in re.findall(r"`([^`]+)`", f"{sub.description or ''} {sub.epilog or ''}"):
        words = shlex.split(snippet)
        if words[0] == "recopt":
            if len(words) < 3:  # a reference to another command, not an example
                continue
            assert words[1] == name, f"the help of {name} shows an example of {words[1]}"
            yield name, words[2:]
        elif words[0].startswith("-"):
            yield name, words


def _examples():
    out = []
    for name, sub in _subparsers().items():
        out += list(_option_examples(name, sub)) + list(_text_examples(name, sub))
    return out


EXAMPLES = _examples()
# design answers in milliseconds; the other subcommands solve, fly or sweep
PARAMS = [pytest.param(name, words, id=f"{name} {' '.join(words)}",
                       marks=() if name == "design" else pytest.mark.slow)
          for name, words in EXAMPLES]


def _complete(name, words):
    """The example's argument list, with a problem file (the RPV) when it names none."""
    words = [str(ROOT / w) if w.startswith("problems/") else w for w in words]
    if words[0].startswith("-"):  # an option snippet: on the RPV example
        words = [RPV, *words]
    if name == "envelope" and "--over" not in words:
        words += ["--over", "altitude=5000:15000:2", "--no-optimal"]
    return [name, *words]


def test_the_help_texts_have_examples():
    names = {name for name, _ in EXAMPLES}
    assert {"design", "simulate"} <= names, EXAMPLES
    assert len(EXAMPLES) >= 5, EXAMPLES


@pytest.mark.parametrize("name, words", PARAMS)
def test_help_example_runs(name, words, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    argv = _complete(name, words)
    code = main(argv)
    out, err = capsys.readouterr()
    assert code in (0, 1), f"recopt {' '.join(argv)} exited {code}: {err}"
    assert out and "error" not in err, err
