"""What the subcommands share besides their options (:mod:`~recopt.cli.options`): the exit
codes of an answer, the problem arguments and the problem they name, output in one write,
comma-separated lists. Each subcommand module imports these from here, and
:mod:`~recopt.cli.main` imports the subcommand modules to build its parser.
"""

from __future__ import annotations

import argparse
import math
import sys

from recopt.cli.options import add_overrides, add_units
from recopt.output.files import write_atomic

__all__ = ["EXIT_OK", "EXIT_INFEASIBLE", "add_problem_arguments", "load_from_args", "emit",
           "json_text", "comma_list", "write_atomic"]

EXIT_OK, EXIT_INFEASIBLE = 0, 1


def add_problem_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments every problem-based subcommand shares."""
    parser.add_argument("problem", metavar="PROBLEM.toml",
                        help="problem file (TOML): [deployment], [final], [limits], "
                             "[parachute], [atmosphere], [design]; see README")
    add_overrides(parser)
    parser.add_argument("--json", action="store_true",
                        help="print one JSON object (report units unless --units si)")
    add_units(parser)


def load_from_args(args):
    """The Problem named by ``args`` (ProblemError on bad input).

    Kept as ``args.loaded_problem``, so that :func:`main` can warn about its defaults
    after the answer (an error instead of an answer stays one line).
    """
    from recopt.problem import load_problem

    args.loaded_problem = load_problem(args.problem, args.overrides)
    return args.loaded_problem


def emit(text: str) -> None:
    """Print complete output in one write."""
    sys.stdout.write(text if text.endswith("\n") else text + "\n")
    sys.stdout.flush()


def json_text(value, **options) -> str:
    """``value`` as JSON text, every non-finite number null: JSON has no NaN or infinity,
    and a value without a number is null in every recopt JSON (``json.dumps`` options)."""
    import json

    return json.dumps(_finite(value), **options)


def _finite(value):
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def comma_list(values) -> tuple:
    """The words of a comma-separated option such as ``--free alpha,drag_area``.

    ``values`` is one string or a sequence of them (``nargs="+"``, a TOML list): each is
    split at commas and stripped; empty pieces are dropped. ``None`` gives ``()``.
    """
    if values is None:
        return ()
    if isinstance(values, str):
        values = [values]
    return tuple(v.strip() for item in values for v in str(item).split(",") if v.strip())
