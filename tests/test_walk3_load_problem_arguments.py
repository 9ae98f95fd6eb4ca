"""load_problem's arguments from Python: a path that is not one raised TypeError; one
override string was read a character at a time ("--set = 'd': write TABLE.KEY=VALUE");
an override that is neither a string nor a (table, key, value) triple raised ValueError
or TypeError. Each is refused by name."""

import pytest

import recopt
from helpers import problem_path

ALLOWED = r'a list of "table\.key=value" strings or \(table, key, value\) triples'


@pytest.mark.parametrize("path", [None, 5, b"problems/rpv_class1.toml"], ids=repr)
def test_a_path_that_is_not_one_is_refused(path):
    with pytest.raises(recopt.ProblemError, match=r"^path = .*: a problem file's path"):
        recopt.load_problem(path)


@pytest.mark.parametrize("overrides, shown", [
    ("design.alpha=0.7", r"'design\.alpha=0\.7'"),
    (5, "5"),
    ([("design", "alpha")], r"\('design', 'alpha'\)"),
    ([5], "5"),
    ([(1, 2, 3)], r"\(1, 2, 3\)"),
], ids=["one-string", "int", "pair", "int-entry", "numbers-triple"])
def test_overrides_that_are_not_a_list_of_them_are_refused(overrides, shown):
    with pytest.raises(recopt.ProblemError, match=rf"^overrides = {shown}: {ALLOWED}"):
        recopt.load_problem(problem_path("rpv_class1"), overrides)


def test_strings_and_triples_still_override():
    path = problem_path("rpv_class1")
    by_string = recopt.load_problem(path, ["design.alpha=0.7"])
    by_triple = recopt.load_problem(path, [("design", "alpha", 0.7)])
    assert by_string.design.alpha == by_triple.design.alpha == 0.7
