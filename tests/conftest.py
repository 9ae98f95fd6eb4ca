"""Shared test configuration: hypothesis profiles, the slow-marker report, session fixtures.

Problems are loaded the one way ``tests/helpers.py`` provides (``problem("rpv_class1")``,
``problem_path("sweeps/rpv_lhs_small.toml")``); test modules import those, never this file.

Two hypothesis profiles: ``full`` (the full run, every property test at its own example count)
and ``quick``, loaded by ``-m "not slow"`` (the everyday loop), in which
:func:`helpers.examples` caps the counts. CI (``CI`` set) derandomizes both, so a CI failure
reproduces.

``--slow-report`` lists, after the run, the tests whose marker disagrees with their CPU time
(setup, call and teardown, this process's and its children's): unmarked ones over
:data:`helpers.SLOW_SECONDS`, and, in a run that includes them, slow ones under it. The
libraries that recopt imports lazily are imported before the first test, so that no test is
charged with an import that any test could have paid; CPU time, not wall time, so that a
busy machine moves the figures little. It reports and never fails a test.

What the collection made (the imported libraries, the test modules) is frozen out of the
garbage collector's later collections (``gc.freeze``), so is what is alive at the start of
each test module once the garbage is collected, and all that is left at the end out of the
interpreter's last one at exit; a test of what recopt itself freezes unfreezes first.
"""

import gc
import importlib
import os
import resource
import sys
import time
from pathlib import Path

import pytest

from helpers import QUICK_PROFILE, SLOW_SECONDS, problem, problem_path

# compile each test module (pytest's assertion rewrite) and each recopt module once, into
# __pycache__, even where PYTHONDONTWRITEBYTECODE is set: recompiling them on every run is most
# of an xdist worker's start-up. Hypothesis too, which is imported only below this line: pytest
# rewrites the asserts of every module of a package that ships a pytest plugin, so an
# uncached hypothesis is compiled twice over in every process
sys.dont_write_bytecode = False

# the CLI keeps built solvers in a disk cache (recopt.util.buildcache): the tests' go to a
# directory of their own, removed at the end, never into the user's cache
if not os.environ.get("RECOPT_CACHE_DIR"):
    import atexit
    import shutil
    import tempfile

    os.environ["RECOPT_CACHE_DIR"] = tempfile.mkdtemp(prefix="recopt-test-cache-")
    atexit.register(shutil.rmtree, os.environ["RECOPT_CACHE_DIR"], ignore_errors=True)


def pytest_addoption(parser):
    parser.addoption("--slow-report", nargs="?", type=float, const=SLOW_SECONDS,
                     default=None, metavar="SECONDS",
                     help=f"after the run, list the tests not marked slow that took over "
                          f"SECONDS of CPU time (default {SLOW_SECONDS:g}), and the slow "
                          f"ones under it")


@pytest.hookimpl(tryfirst=True)
def pytest_configure(config):
    # before the test modules are imported (their @settings read the profile) and before
    # hypothesis's own plugin loads a --hypothesis-profile: the quick loop excludes the slow
    # tests, so it also takes the quick profile unless one is named. An xdist controller
    # runs no test: unless a profile is named (which hypothesis's plugin loads there too) it
    # is left without hypothesis, whose import would delay the start of its workers
    if (not hasattr(config, "workerinput") and config.getoption("numprocesses", None)
            and not config.getoption("hypothesis_profile", None)):
        return
    from hypothesis import settings

    settings.register_profile("full", derandomize=bool(os.environ.get("CI")))
    settings.register_profile(QUICK_PROFILE, parent=settings.get_profile("full"))
    settings.load_profile("full")
    markexpr = config.getoption("markexpr", "") or ""
    if "not slow" in markexpr and not config.getoption("hypothesis_profile", None):
        settings.load_profile(QUICK_PROFILE)


def pytest_collection_modifyitems(config, items):
    # xdist hands the tests out in collection order (worksteal, pyproject.toml: each worker
    # a contiguous share, and a worker that runs out takes half of what another has left):
    # a costly test near the end keeps one worker busy alone. Under xdist the modules with
    # the most slow tests go first, so that the run ends on quick tests that both workers
    # share; each module's tests stay together and in their order, so a module-scoped
    # fixture is made once per worker unless its module is split between them
    if not hasattr(config, "workerinput"):
        return
    slow = {}
    for item in items:
        slow[item.module] = slow.get(item.module, 0) + ("slow" in item.keywords)
    items.sort(key=lambda item: -slow[item.module])


@pytest.fixture(scope="session")
def chromium():
    """Debian's headless Chromium, installed here where missing (root with apt-get, as CI
    runs); the tests that need it skip, saying why, only where it cannot be had."""
    import shutil
    import subprocess

    from recopt.output.report import find_chromium

    exe = find_chromium()
    if exe is None and os.geteuid() == 0 and shutil.which("apt-get"):
        env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
        try:
            subprocess.run("apt-get update -q && apt-get install -y -q chromium", shell=True,
                           env=env, capture_output=True, timeout=1200, check=False)
        except subprocess.TimeoutExpired:
            pass
        exe = find_chromium()
    if exe is None:
        why = ("not root" if os.geteuid() != 0 else "no apt-get" if not shutil.which("apt-get")
               else "apt-get install chromium failed")
        pytest.skip(f"headless Chromium is not installed and cannot be installed here ({why})")
    return exe


@pytest.fixture(scope="session")
def load_limited_dp(request, tmp_path_factory):
    """``recopt.globalcheck.dp_optimum(problem, stages, objective, stages_per_parachute=spp,
    alpha_max=ALPHA_MAX)``, each distinct call made once per run: several slow tests in
    several modules check their solvers on low g for every N against the same DP optima,
    and a DP costs about ten times the solve it checks. Under xdist the workers share them
    through the run's temporary directory (:func:`shared_result`), so that tests of the
    same optima on two workers do not both make them. The results are only read."""
    from recopt.globalcheck import dp_optimum
    from recopt.optimizer import ALPHA_MAX

    remember = _once_per_run(request, tmp_path_factory, "load_limited_dp")

    def optimum(problem, stages, objective, spp):
        return remember((problem, stages, objective, tuple(spp)),
                        lambda: dp_optimum(problem, stages, objective,
                                           stages_per_parachute=spp, alpha_max=ALPHA_MAX))

    return optimum


@pytest.fixture(scope="session")
def trajectory_answer(request, tmp_path_factory):
    """``optimize_trajectory(problem(name, overrides), objective, **options)``, each distinct
    call made once per run and shared between the workers as :func:`load_limited_dp`'s
    optima are: modules that check different facts of the same trajectory answer (its
    structures in one, its message in another) need not each build and solve its NLPs
    with fills. The results are only read."""
    from recopt.trajopt import optimize_trajectory

    remember = _once_per_run(request, tmp_path_factory, "trajectory_answer")

    def answer(name, objective, overrides=(), **options):
        return remember((name, tuple(overrides), objective, tuple(sorted(options.items()))),
                        lambda: optimize_trajectory(problem(name, overrides), objective,
                                                    **options))

    return answer


@pytest.fixture(scope="session")
def report_html(request, tmp_path_factory):
    """The HTML of ``build_report(problem_path(name), envelope_over=None)``: the bundled
    problem's review report without its envelope, made once per run and shared between the
    workers as :func:`load_limited_dp`'s optima are, for modules that read different parts
    of the same page."""
    from recopt.output.report import build_report

    remember = _once_per_run(request, tmp_path_factory, "report_html")

    def html(name):
        return remember(name, lambda: build_report(problem_path(name), envelope_over=None).html)

    return html


def _once_per_run(request, tmp_path_factory, name):
    """``remember(key, make)``: ``make()`` the first time ``key`` is asked for in this run,
    then what it returned, kept in this process and shared with the run's other workers in
    a folder ``name`` of the run's temporary directory (:func:`shared_result`)."""
    base = tmp_path_factory.getbasetemp()
    # a worker's base is popen-gwN inside the run's directory, which all workers share
    folder = (base.parent if hasattr(request.config, "workerinput") else base) / name
    made = {}

    def remember(key, make):
        if key not in made:
            made[key] = shared_result(folder, key, make)
        return made[key]

    return remember


def shared_result(folder, key, make):
    """``make()``, or what it returned for the same ``key`` (by its repr) in another process
    of this run: kept as a pickle in ``folder``, made under a lock on its file so that a
    process that needs a result being made waits for it instead of making it too."""
    import fcntl
    import pickle
    import zlib

    folder.mkdir(parents=True, exist_ok=True)
    text = repr(key)
    path = folder / f"{zlib.crc32(text.encode()):08x}.pickle"
    with open(path.with_suffix(".lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if path.exists():
            with open(path, "rb") as f:
                stored, value = pickle.load(f)
            if stored == text:
                return value
        value = make()
        part = path.with_suffix(".part")
        with open(part, "wb") as f:
            pickle.dump((text, value), f)
        part.replace(path)
        return value


#: what recopt imports inside its functions, loaded before the first test of a --slow-report
#: run (each worker's)
LAZY_LIBRARIES = ("casadi", "cvxpy", "scipy.integrate", "scipy.optimize", "scipy.stats",
                  "pandas", "pyarrow.parquet", "jinja2", "matplotlib.figure", "dask")
_START_KEY = pytest.StashKey[tuple]()


def _cpu_seconds() -> float:
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + children.ru_utime + children.ru_stime


@pytest.hookimpl(wrapper=True)
def pytest_collection(session):
    # importing the test modules (and through them numpy, pandas, hypothesis, ...) makes
    # objects that live as long as the process, and the garbage collector would walk them
    # all in each of the many full collections their growing number triggers: none while
    # they are made, one at the end, then they are frozen out of every later collection
    gc.disable()
    try:
        _import_last_first(session)
        return (yield)
    finally:
        gc.collect()
        gc.freeze()
        gc.enable()


def _import_last_first(session):
    # in a fresh checkout every xdist worker rewrites the asserts of every test module it
    # imports (pytest caches the rewritten code in __pycache__, but the workers collect at
    # the same time, in the same order): the odd workers import the modules last-first
    # before the collection, so that each of two workers rewrites about half of them and
    # reads the rest from the other's cache. The collection then finds them imported; a
    # module that fails to import is left to it, to be reported as it would be
    worker = getattr(session.config, "workerinput", None)
    if (worker is None or int(worker["workerid"].removeprefix("gw")) % 2 == 0
            or session.config.getoption("importmode") != "prepend"):
        return
    here = Path(__file__).resolve().parent
    start = session.config.invocation_params.dir
    if not any((start / arg.split("::")[0]).resolve() == here for arg in session.config.args):
        return
    for path in sorted(here.glob("test_*.py"), reverse=True):
        try:
            importlib.import_module(path.stem)
        except (Exception, pytest.skip.Exception):
            pass


@pytest.hookimpl(trylast=True)
def pytest_unconfigure(config):
    # and what the tests made is frozen at the end: the interpreter's last collection at
    # exit would walk all of it (loaded libraries, solver caches) only for the process to end
    gc.freeze()


def pytest_sessionstart(session):
    if session.config.getoption("slow_report") is not None:
        from recopt.units import registry

        for name in LAZY_LIBRARIES:
            importlib.import_module(name)
        registry()


_LAST_MODULE = [None]  # the module of the last test set up in this process


@pytest.hookimpl(wrapper=True)
def pytest_runtest_setup(item):
    module = getattr(item, "module", None)
    if module is not _LAST_MODULE[0]:
        # what the earlier modules left alive (the libraries they imported, the solvers
        # and results kept, the session's fixtures; their module fixtures are gone by now)
        # is frozen too: else each full collection of the garbage collector would walk all
        # of it again
        _LAST_MODULE[0] = module
        gc.collect()
        gc.freeze()
    item.stash[_START_KEY] = (_cpu_seconds(), time.perf_counter())
    return (yield)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item, call):
    report = yield
    if call.when == "teardown" and item.config.getoption("slow_report") is not None:
        cpu, wall = item.stash[_START_KEY]
        report.user_properties.append(("seconds", (_cpu_seconds() - cpu,
                                                   time.perf_counter() - wall)))
    return report


_TIMES: dict = {}  # node id -> (CPU s, wall s, marked slow), filled where the reports arrive


def pytest_runtest_logreport(report):
    seconds = dict(report.user_properties).get("seconds")
    if report.when == "teardown" and seconds is not None:
        _TIMES[report.nodeid] = (*seconds, "slow" in report.keywords)


def pytest_terminal_summary(terminalreporter, config):
    limit = config.getoption("slow_report")
    if limit is None:
        return
    write = terminalreporter.write_line
    rows = [(cpu, wall, node, slow) for node, (cpu, wall, slow) in _TIMES.items()]
    over = sorted(r for r in rows if not r[3] and r[0] > limit)[::-1]
    under = sorted(r for r in rows if r[3] and r[0] <= limit)
    terminalreporter.section(f"slow-marker report: {len(rows)} tests, {limit:g} CPU-s")
    for slow in (False, True):
        part = [r for r in rows if r[3] == slow]
        write(f"{'marked slow' if slow else 'not marked slow'}: {len(part)} tests, "
              f"{sum(r[0] for r in part):.1f} CPU-s, {sum(r[1] for r in part):.1f} s in tests")
    write(f"not marked slow, over {limit:g} CPU-s: {len(over)} (CPU-s, wall s)")
    for cpu, wall, node, _ in over:
        write(f"  {cpu:6.2f} {wall:6.2f}  {node}")
    write(f"marked slow, at most {limit:g} CPU-s: {len(under)} (CPU-s, wall s: a wall "
          f"time far above the CPU time is a test that waits)")
    for cpu, wall, node, _ in under:
        write(f"  {cpu:6.2f} {wall:6.2f}  {node}")
