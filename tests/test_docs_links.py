"""Every relative link of README.md and docs/*.md resolves: to a file of the repository and,
with ``#anchor``, to a heading of that file (the anchor GitHub makes of it). Every repository
path the pages name in backticks (``problems/...``, ``tests/...``) exists too, and every page
of docs/ is reached from README.md by its links."""

import re
from functools import cache

import pytest

from helpers import ROOT

PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")
HEADING = re.compile(r"^#{1,6} +(.+?) *#*$")
PATH = re.compile(r"`((?:problems|docs|tests|benchmarks|src/recopt|\.ci)/[^`\s:]+)")
FENCE = re.compile(r"^```.*?^```", re.S | re.M)


def _prose(text):
    """The text outside fenced code blocks, where a link is a link."""
    return FENCE.sub("", text)


def _slug(heading):
    # GitHub's anchors: inline markup dropped, lower case, punctuation other than - and _
    # removed, each space a hyphen
    text = re.sub(r"[`*]", "", heading).lower()
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


@cache
def _anchors(path):
    seen, anchors = {}, set()
    for line in _prose(path.read_text(encoding="utf-8")).splitlines():
        m = HEADING.match(line)
        if m:
            slug = _slug(m.group(1))
            n = seen.get(slug, 0)
            seen[slug] = n + 1
            anchors.add(slug if n == 0 else f"{slug}-{n}")
    return anchors


def _links(page):
    text = re.sub(r"`[^`\n]*`", "", _prose(page.read_text(encoding="utf-8")))
    return [t for t in LINK.findall(text) if not re.match(r"[a-z]+:", t)]


def _name(page):
    return str(page.relative_to(ROOT))


def test_every_page_is_reached_from_the_readme():
    # following links from README.md reaches every page of docs/ (the README's Documentation
    # table lists them; a page of one topic may be linked from its topic's page instead)
    seen, todo = set(), [(ROOT / "README.md").resolve()]
    while todo:
        page = todo.pop()
        if page in seen or page.suffix != ".md" or not page.exists():
            continue
        seen.add(page)
        todo += [(page.parent / t.split("#")[0]).resolve() for t in _links(page)
                 if t.split("#")[0]]
    unreached = sorted(_name(p) for p in PAGES if p.resolve() not in seen)
    assert not unreached, f"pages no link from README.md leads to: {unreached}"


@pytest.mark.parametrize("page", PAGES, ids=_name)
def test_relative_links_resolve(page):
    broken = []
    for target in _links(page):
        file, _, anchor = target.partition("#")
        path = (page.parent / file).resolve() if file else page
        if not path.is_relative_to(ROOT) or not path.exists():
            broken.append(f"{target}: no file {file}")
        elif anchor and path.suffix == ".md" and anchor not in _anchors(path):
            broken.append(f"{target}: no heading #{anchor} in {_name(path)}")
    assert not broken, f"{_name(page)} has broken links: {broken}"


@pytest.mark.parametrize("page", PAGES, ids=_name)
def test_named_paths_exist(page):
    named = set(PATH.findall(page.read_text(encoding="utf-8")))
    missing = sorted(p for p in named if not (ROOT / p.rstrip(".,")).exists())
    assert not missing, f"{_name(page)} names paths that do not exist: {missing}"


def test_slug_follows_github():
    # anchors GitHub gives these README headings (as linked from the pages above)
    assert _slug("The report's slips") == "the-reports-slips"
    assert (_slug("Optimal reefing on the trajectory: `recopt optimize --model trajectory`")
            == "optimal-reefing-on-the-trajectory-recopt-optimize---model-trajectory")
    assert (_slug("Opening loads from the inflation (Recommendation 2)")
            == "opening-loads-from-the-inflation-recommendation-2")
