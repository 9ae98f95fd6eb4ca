"""The one way tests reach the bundled problem files.

``problem("rpv_class1")`` loads ``problems/rpv_class1.toml`` (optionally with ``--set``-style
overrides) and ``problem_path("sweeps/rpv_lhs_small.toml")`` names a file in ``problems/``.
They are plain functions rather than fixtures because parametrize lists, hypothesis strategies
and module constants need problems when the module is imported; expensive shared results
(solver runs, flights) are session fixtures in ``conftest.py``.
"""

from __future__ import annotations

import contextlib
import io
import signal
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from recopt.problem import Problem

ROOT = Path(__file__).resolve().parent.parent
PROBLEMS = ROOT / "problems"

#: the hypothesis profile of the quick loop (``-m "not slow"``), registered in conftest.py
QUICK_PROFILE = "quick"
#: most examples a property test runs in the quick loop
QUICK_EXAMPLES = 5
#: a test over this many CPU seconds on a quiet machine (setup, call and teardown) is marked
#: slow, out of the quick loop; ``--slow-report`` (conftest.py) lists the markers that disagree
SLOW_SECONDS = 0.25
#: round-off between an exact bound's and the DP's (or a sampling's) evaluations of the same
#: closed form, far below the bound's own CERTIFY_RTOL
BOUND_ROUND = 1e-12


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
    from recopt.problem import load_problem

    return load_problem(problem_path(name), list(overrides))


def bundled_problems() -> list[Path]:
    """Every problem file at the top of ``problems/``, sorted by name."""
    return sorted(PROBLEMS.glob("*.toml"))


def running(pid: int) -> bool:
    """True while process ``pid`` runs (Linux /proc; a zombie has ended: only its exit
    status is left for its parent to collect)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def load_limited_problem(draw, q0_ratio=(1.5, 40.0), min_drag_area_ratios=(None,),
                         cutter_times=(None,)) -> Problem:
    """A random load-limited problem without payload drag (the convex class), for hypothesis.

    ``draw`` is a composite strategy's draw. W_T X_S / DLL lies in [0.2, 0.8], q_F in
    20..150 psf, q0 / q_F in ``q0_ratio``, the density in 0.0008..0.0024 slug/ft^3; the DAR
    limit and the cutter-time limit are drawn from the given choices.
    """
    from hypothesis import strategies as st

    from recopt.problem import Problem

    weight = draw(st.floats(500.0, 8000.0))
    xs = draw(st.floats(1.05, 2.0))
    beta = draw(st.floats(0.2, 0.8))
    q_final = draw(st.floats(20.0, 150.0))
    q0 = q_final * draw(st.floats(*q0_ratio))
    dar = draw(st.sampled_from(min_drag_area_ratios))
    cutter = draw(st.sampled_from(cutter_times))
    return Problem(deployment_q=q0, weight=weight, deployment_altitude=1e6, final_q=q_final,
                   design_limit_load=weight * xs / beta,
                   density=draw(st.floats(0.0008, 0.0024)), gravity=32.2, shock_factor=xs,
                   min_drag_area_ratio=dar, max_cutter_time=cutter, name="hypothesis")


def lowest_final_q(p, n) -> float:
    """The lowest q_DRN any design of ``p`` reaches in n load-limited stages with every
    alpha <= ALPHA_MAX: q_DRn = q_DR(n-1) (beta + (1 - alpha)(1 - beta)), beta = W X_S / DLL
    (Eqs. 2-4)."""
    from recopt.optimizer import ALPHA_MAX

    q = p.deployment_q
    for x in p.shock_factors(n):
        beta = p.weight * x / p.design_limit_load
        q *= beta + (1.0 - ALPHA_MAX) * (1.0 - beta)
    return q


def parachute_split(draw, most: int) -> tuple[int, ...]:
    """Operating stages per parachute for hypothesis: N in 1..``most``, on one or two parachutes."""
    from hypothesis import strategies as st

    n = draw(st.integers(1, most))
    split = draw(st.integers(0, n - 1))
    return (n,) if split == 0 else (split, n - split)


def examples(full: int) -> int:
    """Example count of a property test: ``full`` in the full run, at most
    :data:`QUICK_EXAMPLES` in the quick loop (the full run, which CI runs, checks them all)."""
    from hypothesis import settings

    if settings.get_current_profile_name() == QUICK_PROFILE:
        return min(full, QUICK_EXAMPLES)
    return full


#: a hang guard for :func:`cli`, not a speed target: the commands tests run answer in seconds
CLI_HANG_SECONDS = 300


@dataclass
class CliRun:
    """What one ``recopt`` command gave: the fields of ``subprocess.CompletedProcess``."""

    returncode: int
    stdout: str
    stderr: str


class CliHang(BaseException):
    """Raised by the alarm of :func:`cli` (``main`` turns any Exception into exit 3)."""


def _hang(signum, frame):
    raise CliHang(f"recopt gave no answer within {CLI_HANG_SECONDS} s")


def _print_warning(message, category, filename, lineno, file=None, line=None):
    sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))


def cli(*argv) -> CliRun:
    """``recopt ARGV`` run in this process, its output captured as the console script's.

    ``recopt.cli.main`` is the console script's whole body, so the exit code, stdout and stderr
    are the process's; an interpreter start and the imports are saved on every call. Python
    warnings are printed to the captured stderr under the interpreter's default filters (not
    recorded by pytest), as a user would see them. The console script itself runs as a process
    in ``test_cli_mutations``.
    """
    from recopt.cli import main

    out, err = io.StringIO(), io.StringIO()
    previous = signal.signal(signal.SIGALRM, _hang)
    signal.alarm(CLI_HANG_SECONDS)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), \
                warnings.catch_warnings():
            warnings.resetwarnings()
            for category in (DeprecationWarning, PendingDeprecationWarning, ImportWarning,
                             ResourceWarning):
                warnings.simplefilter("ignore", category)
            warnings.showwarning = _print_warning
            try:
                code = main([str(a) for a in argv])
            except SystemExit as exc:  # argparse's usage errors and --help
                code = 0 if exc.code is None else exc.code
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    return CliRun(code, out.getvalue(), err.getvalue())


def refused(run: CliRun, key: str, words: str = "") -> None:
    """Assert bad input: exit 2, nothing on stdout, one stderr line naming ``key`` and
    holding ``words`` (the value, or what is allowed)."""
    lines = run.stderr.strip().splitlines()
    assert run.returncode == 2, (run.returncode, run.stdout[-500:], run.stderr[-500:])
    assert run.stdout == "", run.stdout[:500]
    assert len(lines) == 1 and key in lines[0] and words in lines[0], run.stderr


def without_pair_bound(monkeypatch) -> None:
    """Leave the two-stage bound (recopt.globalcheck.pair) out of the checks for one test,
    so that the method behind it (the DP) answers N = 2 with payload drag: its plan
    function answers None, and the test sees setups of its own (a setup keeps the plan
    it made)."""
    from recopt.optimizer import certify
    from recopt.optimizer import solve as solve_module

    monkeypatch.setattr(certify, "pair_plan", lambda *args: None)
    monkeypatch.setattr(solve_module, "SETUPS", {})


def certified_by_bound(p, n, objective, stages_per_parachute):
    """The default optimum of ``p`` with ``n`` stages, which an exact bound must certify
    ("bound"), held against the numpy DP's optimum: the proven lower bound lies at or below
    the DP's feasible value (to :data:`BOUND_ROUND`), and the two optima agree within twice
    CERTIFY_RTOL (each lies within CERTIFY_RTOL of the same minimum). Returns the result."""
    import pytest

    from recopt.globalcheck import dp_optimum
    from recopt.optimizer import optimize
    from recopt.optimizer.constants import ALPHA_MAX, CERTIFY_RTOL

    r = optimize(p, objective, stages=n, diagnose=False)
    assert r.certified is True and r.certified_by == "bound", r.check["message"]
    ref = dp_optimum(p, n, objective, stages_per_parachute=stages_per_parachute,
                     alpha_max=ALPHA_MAX, compiled=False)
    assert ref.success, ref.message
    assert r.check["lower_bound"] <= ref.value * (1 + BOUND_ROUND), (
        f"proven lower bound {r.check['lower_bound']!r} above the DP's feasible "
        f"{ref.value!r}")
    assert r.value == pytest.approx(ref.value, rel=2 * CERTIFY_RTOL)
    return r
