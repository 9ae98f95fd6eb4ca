"""Rules of this test suite, checked on its own source (the developers' guide, Tests).

* problems are loaded the one way ``tests/helpers.py`` provides, and no test module imports
  ``conftest`` (pytest loads it; its fixtures are parameters);
* a skip always says why: ``pytest.skip`` with a message, ``skipif`` with ``reason=``; no
  ``pytest.importorskip``: every library the tests use is a declared dependency (the package's
  or the ``test`` extra's), so a missing one fails instead of skipping its checks;
* a property test discards an example with ``hypothesis.assume``, never an early ``return``
  in an ``if`` (which would count it as passed).
"""

import ast
import functools
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent
MODULES = sorted(p for p in TESTS.glob("*.py") if p.name != "conftest.py")


@functools.cache
def _tree(path):
    return ast.parse(path.read_text(encoding="utf-8"), str(path))


def _calls(tree, name):
    """Calls of ``name`` (a dotted name such as ``pytest.skip``) in ``tree``."""
    return [call for called, call in _called(tree) if called == name]


@functools.cache
def _called(tree):
    """(the called name, the call) of every call in ``tree``, written out once per tree."""
    return [(ast.unparse(n.func), n) for n in ast.walk(tree) if isinstance(n, ast.Call)]


def _imports_conftest(path, tree):
    for node in ast.walk(tree):
        names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                 [node.module] if isinstance(node, ast.ImportFrom) else [])
        if "conftest" in names:
            yield f"{path.name}:{node.lineno} imports conftest"


def _builds_problem_paths(path, tree):
    # a path built to problems/ by hand (ROOT / "problems" / ...) is a second way to load them
    if path.name == "helpers.py":
        return
    for node in ast.walk(tree):
        if (isinstance(node, ast.BinOp) and isinstance(node.op, ast.Div)
                and isinstance(node.right, ast.Constant) and node.right.value == "problems"):
            yield f"{path.name}:{node.lineno} builds a path to problems/"


def _silent_skips(path, tree):
    for call in _calls(tree, "pytest.skip"):
        if not (call.args or any(k.arg == "reason" for k in call.keywords)):
            yield f"{path.name}:{call.lineno} pytest.skip without a message"
    for call in _calls(tree, "pytest.mark.skipif") + _calls(tree, "pytest.mark.skip"):
        if not any(k.arg == "reason" for k in call.keywords):
            yield f"{path.name}:{call.lineno} a skip marker without reason="
    for call in _calls(tree, "pytest.importorskip"):
        yield f"{path.name}:{call.lineno} pytest.importorskip of a declared dependency"


def _is_given(function):
    return any(isinstance(d, ast.Call) and ast.unparse(d.func).endswith("given")
               for d in function.decorator_list)


def _early_returns(path, tree):
    for function in ast.walk(tree):
        if not (isinstance(function, ast.FunctionDef) and _is_given(function)):
            continue
        for node in ast.walk(function):
            # "if ...: return" gives the example up and counts it as passed
            if (isinstance(node, ast.If) and len(node.body) == 1
                    and isinstance(node.body[0], ast.Return) and node.body[0].value is None):
                yield f"{path.name}:{node.lineno} {function.name} returns early"


@pytest.mark.slow
@pytest.mark.parametrize("rule, advice", [
    (_imports_conftest, "take problems from helpers and shared setup as fixtures"),
    (_builds_problem_paths, "use helpers.problem(name) or helpers.problem_path(name)"),
    (_silent_skips, "say why the test cannot run here"),
    (_early_returns, "discard the example with hypothesis.assume"),
], ids=lambda x: x.__name__.strip("_") if callable(x) else "")
def test_the_suite_keeps_its_rules(rule, advice):
    broken = [line for path in MODULES for line in rule(path, _tree(path))]
    assert not broken, f"{advice}:\n" + "\n".join(broken)
