"""Shared test configuration: hypothesis profiles and session fixtures.

Problems are loaded the one way ``tests/helpers.py`` provides (``problem("rpv_class1")``,
``problem_path("sweeps/rpv_lhs_small.toml")``); test modules import those, never this file.

Two hypothesis profiles: ``full`` (the full run, every property test at its own example count)
and ``quick``, loaded by ``-m "not slow"`` (the everyday loop), in which
:func:`helpers.examples` caps the counts. CI (``CI`` set) derandomizes both, so a CI failure
reproduces.
"""

import os
import sys

import pytest
from hypothesis import settings

from helpers import QUICK_PROFILE

# compile each test module (pytest's assertion rewrite) and each recopt module once, into
# __pycache__, even where PYTHONDONTWRITEBYTECODE is set: recompiling them on every run is most
# of an xdist worker's start-up
sys.dont_write_bytecode = False

# the CLI keeps built solvers in a disk cache (recopt.util.buildcache): the tests' go to a
# directory of their own, removed at the end, never into the user's cache
if not os.environ.get("RECOPT_CACHE_DIR"):
    import atexit
    import shutil
    import tempfile

    os.environ["RECOPT_CACHE_DIR"] = tempfile.mkdtemp(prefix="recopt-test-cache-")
    atexit.register(shutil.rmtree, os.environ["RECOPT_CACHE_DIR"], ignore_errors=True)

settings.register_profile("full", derandomize=bool(os.environ.get("CI")))
settings.register_profile(QUICK_PROFILE, parent=settings.get_profile("full"))
settings.load_profile("full")


def pytest_configure(config):
    # before the test modules are imported (their @settings read the profile): the quick loop
    # excludes the slow tests, so it also takes the quick profile unless one is named
    markexpr = config.getoption("markexpr", "") or ""
    if "not slow" in markexpr and not config.getoption("hypothesis_profile", None):
        settings.load_profile(QUICK_PROFILE)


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
