"""The one way tests reach the bundled problem files.

``problem("rpv_class1")`` loads ``problems/rpv_class1.toml`` (optionally with ``--set``-style
overrides) and ``problem_path("sweeps/rpv_lhs_small.toml")`` names a file in ``problems/``.
They are plain functions rather than fixtures because parametrize lists, hypothesis strategies
and module constants need problems when the module is imported; expensive shared results
(solver runs, flights) are session fixtures in ``conftest.py``.
"""

from __future__ import annotations

from pathlib import Path

from hypothesis import settings

from recopt.problem import Problem, load_problem

ROOT = Path(__file__).resolve().parent.parent
PROBLEMS = ROOT / "problems"

#: the hypothesis profile of the quick loop (``-m "not slow"``), registered in conftest.py
QUICK_PROFILE = "quick"
#: most examples a property test runs in the quick loop
QUICK_EXAMPLES = 5


def problem_path(name: str) -> Path:
    """Path of a bundled file in ``problems/``; ``.toml`` is added to a name without a suffix.

    Raises FileNotFoundError for a name that is not there, so a typo fails the test that made
    it instead of becoming a "cannot be read" error the test might expect.
    """
    path = PROBLEMS / name
    if not path.suffix:
        path = path.with_suffix(".toml")
    if not path.is_file():
        raise FileNotFoundError(f"no bundled problem file {path.relative_to(ROOT)}")
    return path


def problem(name: str, overrides=()) -> Problem:
    """The bundled problem ``name`` read by :func:`recopt.problem.load_problem`.

    ``overrides`` are ``"table.key=value"`` strings, as the CLI's ``--set`` takes them.
    """
    return load_problem(problem_path(name), list(overrides))


def bundled_problems() -> list[Path]:
    """Every problem file at the top of ``problems/``, sorted by name."""
    return sorted(PROBLEMS.glob("*.toml"))


def examples(full: int) -> int:
    """Example count of a property test: ``full`` in the full run, at most
    :data:`QUICK_EXAMPLES` in the quick loop (the full run, which CI runs, checks them all)."""
    if settings.get_current_profile_name() == QUICK_PROFILE:
        return min(full, QUICK_EXAMPLES)
    return full
