"""Every `recopt COMMAND --flag` that README.md and docs/*.md show is a flag of that command.

A command is shown in a backticked span that starts with ``recopt COMMAND`` or on a line of a
fenced block that does (a console block's ``$ recopt ...`` too). Each of its flags must be an
option of COMMAND's parser, and a list of choices written ``--flag a|b|c`` must be among the
choices the parser allows.
"""

import argparse
import re

import pytest

from helpers import ROOT
from recopt.cli import build_parser

PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
FENCE = re.compile(r"^```.*?^```", re.S | re.M)
IN_FENCE = re.compile(r"^ *(?:\$ )?recopt ([a-z]+)(.*)$", re.M)
IN_SPAN = re.compile(r"`recopt ([a-z]+)([^`]*)`")
FLAG = re.compile(r"(?<![\w-])(--?[a-z][a-z-]*)")
CHOICES = re.compile(r"(--[a-z-]+)[ =](\w[\w-]*(?:\|\w[\w-]*)+)")


def _parsers():
    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return action.choices


def _shown(page):
    """(command, the rest of its line) of every command the page shows."""
    text = page.read_text(encoding="utf-8")
    for block in FENCE.findall(text):
        yield from IN_FENCE.findall(block)
    yield from IN_SPAN.findall(FENCE.sub("", text))


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_shown_flags_exist(page):
    parsers = _parsers()
    wrong = []
    for command, rest in _shown(page):
        if command not in parsers:
            wrong.append(f"recopt {command}: no such command")
            continue
        actions = parsers[command]._actions
        options = {o for a in actions for o in a.option_strings}
        allowed = {o: set(map(str, a.choices)) for a in actions if a.choices
                   for o in a.option_strings}
        rest = rest.split(" # ")[0]  # a comment after the command is prose
        wrong += [f"recopt {command} {flag}" for flag in FLAG.findall(rest)
                  if flag not in options]
        for flag, listed in CHOICES.findall(rest):
            extra = set(listed.split("|")) - allowed.get(flag, set(listed.split("|")))
            if extra:
                wrong.append(f"recopt {command} {flag}: no choice {sorted(extra)}")
    assert not wrong, f"{page.relative_to(ROOT)} shows what recopt does not take: {wrong}"
