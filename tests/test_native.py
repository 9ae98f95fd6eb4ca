"""CasADi Functions compiled to C (recopt.util.native): the compiled code answers as the
virtual machine does, and whatever fails (no compiler, RECOPT_NATIVE=0, a damaged or wrong
library, a compiler that hangs, a fork) leaves the virtual machine serving, never an error
or a wrong number."""

from __future__ import annotations

import os
import sys
import threading
import time

import numpy as np
import pytest

from helpers import problem
from recopt.optimizer import compiled, optimize
from recopt.optimizer.graph import BufferedCall
from recopt.optimizer.table import table_row
from recopt.util import buildcache, native

needs_cc = pytest.mark.skipif(native.compiler() is None, reason="no C compiler")
#: the same IEEE operations in the same order (no fused multiply-add: FLAGS) with the same
#: libm round alike, so the outputs agree to the last bit here; 1e-12 leaves room for a
#: few ulps where a transcendental function of the C library rounds otherwise than the
#: VM's, carried through the interior point's few well-conditioned Newton steps
RTOL = 1e-12


def _function(name="recopt_test_native"):
    """A small Function with the operations of the staging equations (2 in, 2 out)."""
    import casadi as ca

    x, d = ca.SX.sym("x", 3), ca.SX.sym("d", 2)
    y = ca.vertcat(ca.exp(x[0]) * ca.log(1 + x[1] ** 2) / d[0],
                   ca.sqrt(ca.fabs(x[2])) ** 1.5 - d[1] * x[0], ca.fmin(x[1], d[1]))
    return ca.Function(name, [x, d], [y, ca.dot(x, x)])


def _wrong_function():
    """Same name, inputs and outputs as :func:`_function`, other numbers."""
    import casadi as ca

    x, d = ca.SX.sym("x", 3), ca.SX.sym("d", 2)
    return ca.Function("recopt_test_native", [x, d], [2 * x, ca.sum1(x) + d[0]])


ARGS = ([0.3, -1.2, 2.5], [1.7, 0.4])


@pytest.fixture
def private(monkeypatch):
    """The build cache off (libraries in the private directory), native code on."""
    monkeypatch.delenv("RECOPT_NATIVE", raising=False)
    monkeypatch.delenv("CC", raising=False)
    buildcache.disable()


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """The build cache on, in a directory of the test's own."""
    monkeypatch.setenv("RECOPT_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.delenv("RECOPT_NO_CACHE", raising=False)
    monkeypatch.delenv("RECOPT_NATIVE", raising=False)
    monkeypatch.delenv("CC", raising=False)
    buildcache.enable()
    yield tmp_path / "cache" / "native"
    buildcache.disable()


def _call(call, args=ARGS):
    return [o.copy() for o in call(*args)]


@pytest.mark.slow
@needs_cc
def test_compiled_program_agrees_with_the_vm(private):
    # the compiled interior point of low g N = 6 (its four Functions), called by the VM
    # and by its C code on the same data row
    p = problem("low_g").with_values(final_altitude=None)
    r = optimize(p, "time", stages=6, diagnose=False)
    assert r.solver == "interior"
    form = next(f for f in compiled.cached_forms() if f.stages == 6)
    prog = compiled.program(form)
    data = prog.start._buffers(prog.start.function)[3][0].copy()
    row = table_row(p, p.deployment_q, list(r.design.stages.alpha), None)
    for part in (prog.start, prog.chunk, prog.bound, prog.recheck):
        vm = BufferedCall(part.native.vm)
        vm.native.pending = False  # this one stays the VM's
        first = row if part is prog.recheck else np.linspace(0.2, 0.9, 6)
        args = (data,) if part is prog.start else (first,
                                                    np.full(part.function.nnz_in(1), 0.01),
                                                    data)
        want = _call(vm, args)
        assert part.native.ready(wait=True), part.native.reason
        _call(part, args)  # the call that checks the library and swaps it in
        assert part.native.state == "native", part.native.reason
        got = _call(part, args)
        for g, w in zip(got, want):
            np.testing.assert_allclose(g, w, rtol=RTOL, atol=0.0,
                                       err_msg=f"{part.function.name()}: C vs VM")
    again = optimize(p, "time", stages=6, diagnose=False)
    assert again.value == pytest.approx(r.value, rel=RTOL)
    assert list(again.design.stages.alpha) == pytest.approx(list(r.design.stages.alpha),
                                                            rel=1e-9)


@needs_cc
def test_served_by_the_vm_until_the_threshold_then_swapped_without_waiting(private):
    call = BufferedCall(_function())
    call.native.after = 3
    want = _call(call)
    _call(call)
    assert call.native.state == "counting"
    _call(call)  # the third call starts the compiler and returns at once
    assert call.native.state == "building"
    deadline = time.monotonic() + native.BUILD_TIMEOUT
    while call.native.pending and time.monotonic() < deadline:
        got = _call(call)
        for g, w in zip(got, want):
            np.testing.assert_allclose(g, w, rtol=RTOL, atol=0.0)
        time.sleep(0.01)
    assert call.native.state == "native", call.native.reason
    assert "External" in call.function.class_name() or call.function is not call.native.vm


def test_no_compiler_leaves_the_vm(private, monkeypatch):
    monkeypatch.setenv("CC", "/nonexistent/cc")
    call = BufferedCall(_function())
    want = _call(call)
    assert not call.native.ready(wait=True)
    assert call.native.state == "off" and not call.native.pending
    assert "FileNotFoundError" in call.native.reason
    assert call.function is call.native.vm
    for g, w in zip(_call(call), want):
        np.testing.assert_array_equal(g, w)


def test_native_off_by_environment(private, monkeypatch):
    monkeypatch.setenv("RECOPT_NATIVE", "0")
    call = BufferedCall(_function())
    call.native.after = 1
    _call(call)
    assert call.native.state == "off" and call.native.reason == "RECOPT_NATIVE=0"
    assert not native.enabled()
    assert native.prepare([call.native]) == 0


#: a process that builds (or loads) the test Function's library through the cache and
def test_a_buffered_call_answers_for_the_inputs_of_each_call():
    """The input buffers are filled from a read-only array that owns its memory only when
    the buffer last held another: whatever the mix of such arrays, writeable ones changed
    in place and read-only views of changing memory, every call answers for its inputs."""
    call = BufferedCall(_function("recopt_test_held_inputs"))
    vm = call.function

    def expected(x, d):
        return [np.asarray(v).ravel() for v in vm(x, d)]

    frozen = np.array([0.3, -1.2, 2.5])
    frozen.flags.writeable = False
    other = np.array([0.1, 0.9, 4.0])
    d = np.array([1.7, 0.4])
    base = np.array([0.2, 0.7, 1.5])
    view = base[:]
    view.flags.writeable = False  # read-only, but its memory is base's
    steps = [(frozen, d), (frozen, d), (other, d), (frozen, d), (view, d)]
    for k, (x, dd) in enumerate(steps):
        if k == 3:
            d[0] = 2.9  # a writeable input changed in place
        got = [out.copy() for out in call(x, dd)]
        for g, e in zip(got, expected(x, dd)):
            assert np.array_equal(g, e), f"call {k}: {g} for inputs {x}, {dd}, expected {e}"
    base[1] = -0.4  # the view's numbers change
    got = call(view, d)[0].copy()
    assert np.array_equal(got, expected(view, d)[0]), "a read-only view read anew"


#: prints its state after one checked call
_BUILD_IN_A_PROCESS = """
import sys
sys.path.insert(0, {tests!r})
from test_native import _function, ARGS
from recopt.optimizer.graph import BufferedCall
from recopt.util import buildcache
buildcache.enable()
call = BufferedCall(_function())
ok = call.native.ready(wait=True)
call(*ARGS)
print(ok, call.native.state, call.native.reason)
"""


def _build_in_a_process():
    """A fresh process (a library mapped by this one must not be rewritten under it)."""
    import subprocess

    code = _BUILD_IN_A_PROCESS.format(tests=os.path.dirname(os.path.abspath(__file__)))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=native.BUILD_TIMEOUT + 60, check=True)
    return out.stdout.strip()


@pytest.mark.slow
@needs_cc
def test_a_damaged_library_in_the_cache_is_rebuilt(cache):
    assert _build_in_a_process() == "True native"
    (lib,) = list(cache.glob("*.so"))
    size = lib.stat().st_size
    lib.write_bytes(b"\x7fELF not a library")
    assert _build_in_a_process() == "True native"
    (again,) = list(cache.glob("*.so"))
    assert again == lib and again.stat().st_size == size  # built again, in place


@needs_cc
def test_a_cached_library_is_loaded_without_compiling(cache, monkeypatch):
    assert native.Compiled(_function()).ready(wait=True)

    def refuse(*args):
        raise AssertionError("compiled although cached")

    monkeypatch.setattr(native, "_Build", refuse)
    again = native.Compiled(_function())
    again.ready(wait=False)
    assert again.state == "loaded", again.reason


@needs_cc
def test_a_library_that_disagrees_is_dropped(cache):
    wrong = native.Compiled(_wrong_function())
    assert wrong.ready(wait=True)
    (lib,) = list(cache.glob("*.so"))
    target = cache / (native._digest(native._source(_function()), native.compiler()) + ".so")
    lib.rename(target)  # the wrong numbers under the right Function's name
    call = BufferedCall(_function())
    assert call.native.ready(wait=True)
    want = _call(BufferedCall(call.native.vm))
    got = _call(call)  # checked: disagrees, so the VM's answer, and the VM from now on
    assert call.native.state == "off" and "differ" in call.native.reason
    assert not target.exists()
    for g, w in zip(got, want):
        np.testing.assert_array_equal(g, w)


@needs_cc
def test_the_compiler_is_killed_after_the_time_bound(private, tmp_path, monkeypatch):
    slow = tmp_path / "slowcc"
    slow.write_text("#!/bin/sh\nsleep 30\n")
    slow.chmod(0o755)
    monkeypatch.setenv("CC", str(slow))
    monkeypatch.setattr(native, "BUILD_TIMEOUT", 0.5)
    others = set(native._JOBS)  # compilers that earlier tests in this process started
    h = native.Compiled(_function())
    t0 = time.monotonic()
    assert not h.ready(wait=True)
    assert time.monotonic() - t0 < 10.0
    assert h.state == "off" and "longer than 0.5 s" in h.reason
    assert native._JOBS <= others  # its own compiler killed and its job gone


@needs_cc
@pytest.mark.skipif(not hasattr(os, "fork"), reason="no fork")
def test_a_forked_child_never_polls_its_parents_compiler(private):
    call = BufferedCall(_function())
    call.native.ready(wait=False)
    assert call.native.state == "building"
    want = _call(call)
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: its calls count anew and answer by the VM
        try:
            got = _call(call)
            ok = (call.native.state == "counting" and call.native._job is None
                  and all(np.array_equal(g, w) for g, w in zip(got, want)))
            # with the build cache off it never compiles (no private directory to leak)
            ok = ok and not call.native.ready(wait=True) and "forked" in call.native.reason
            os.write(write, b"1" if ok else b"0")
        finally:
            os._exit(0)
    os.close(write)
    with os.fdopen(read, "rb") as f:
        answer = f.read()
    os.waitpid(pid, 0)
    assert answer == b"1"
    assert call.native.ready(wait=True), call.native.reason  # the parent's build went on


@needs_cc
def test_threads_get_their_own_buffers_across_the_swap(private):
    call = BufferedCall(_function())
    assert call.native.ready(wait=True)
    inputs = [([0.1 * k, -0.5, 1.0 + k], [1.0 + k, 0.2]) for k in range(4)]
    reference = BufferedCall(call.native.vm)
    reference.native.pending = False
    want = [_call(reference, a) for a in inputs]
    errors = []

    def work(k):
        for _ in range(200):
            got = _call(call, inputs[k])
            if not all(np.allclose(g, w, rtol=RTOL, atol=0.0) for g, w in zip(got, want[k])):
                errors.append(k)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    assert call.native.state == "native"


def test_casadi_is_not_imported_by_the_module():
    code = "import sys, recopt.util.native; print('casadi' in sys.modules)"
    import subprocess

    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"


@needs_cc
def test_at_most_max_builds_compilers_run_at_once(private, monkeypatch):
    # one slot: of two handles past their threshold the second keeps counting while the
    # first compiles, and starts at a call after the first has ended
    monkeypatch.setattr(native, "MAX_BUILDS", 1)
    first, second = (BufferedCall(_function(f"recopt_test_slot_{i}")) for i in range(2))
    first.native.after = second.native.after = 1
    want = _call(first)
    assert first.native.state == "building"
    _call(second)
    assert second.native.state == "counting" and second.native.pending
    assert first.native.ready(wait=True), first.native.reason
    deadline = time.monotonic() + 2 * native.BUILD_TIMEOUT
    while second.native.pending and time.monotonic() < deadline:
        for g, w in zip(_call(second), want):
            np.testing.assert_allclose(g, w, rtol=RTOL, atol=0.0)
        time.sleep(0.01)
    assert second.native.state == "native", second.native.reason


@pytest.mark.slow
@needs_cc
def test_prepare_waits_for_a_slot_and_builds_every_handle(private, monkeypatch):
    monkeypatch.setattr(native, "MAX_BUILDS", 1)
    others = set(native._JOBS)  # compilers that earlier tests in this process started
    started = []
    build = native._Build.__init__

    def counted(self, *args, **kwargs):
        started.append(sum(job.running() for job in list(native._JOBS)))
        build(self, *args, **kwargs)

    monkeypatch.setattr(native._Build, "__init__", counted)
    handles = [native.Compiled(_function(f"recopt_test_prepare_{i}")) for i in range(3)]
    assert native.prepare(handles) == 3
    # each compiler started when none other of this process was running
    assert started == [0, 0, 0]
    assert native._JOBS <= others  # each of its own finished and gone
