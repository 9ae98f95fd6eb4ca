"""CasADi Functions compiled to C by the system's compiler, served by CasADi's virtual
machine until the compiled code is in.

An SX Function called through CasADi's virtual machine runs its instruction list one
interpreted instruction at a time; the same Function generated as C
(``casadi.CodeGenerator``), compiled to a shared library and loaded with
``casadi.external`` computes the same numbers without the interpreter's cost per
instruction. Compiling costs far more than a call, so a :class:`Compiled` handle serves
the virtual machine's Function until it has been called :data:`NATIVE_AFTER` times in
this process, then writes the C source and starts the compiler in the background (a
subprocess, no thread), polls it at later calls and, once the library is built and
loaded, checks it: the first call after the load runs both Functions on that call's
inputs and keeps the compiled one only if every output agrees with the virtual
machine's (:data:`RTOL`).
Anything that fails (no compiler, a compiler error or time-out, a library that does not
load or disagrees) leaves the virtual machine's Function in place for good; nothing is
raised, and no call waits for the compiler unless asked (:meth:`Compiled.ready`,
:func:`prepare`).

The compiler is ``$CC`` if set (split like a shell word list), else ``cc`` or ``gcc`` on
the ``PATH``, run with :data:`FLAGS` for at most :data:`BUILD_TIMEOUT` seconds (then
killed with its process group), at most :data:`MAX_BUILDS` at once in one process.
``RECOPT_NATIVE=0`` turns compiled code off.

Where the build cache is on (:func:`recopt.util.buildcache.enabled`; the CLI turns it
on), the libraries are kept in its directory's ``native`` folder, named by a hash of the
C source, the compiler and its flags, so a later process that reaches the threshold
loads the library at once instead of compiling; they are written under a temporary name
and renamed into place, so no process loads half a library. Otherwise they are built in
a private temporary directory removed when the process exits: a library user's calls
store nothing (a forked child, which may end without exit handlers, compiles only into
the build cache). A forked child never polls its parent's compiler: a handle whose build
another process started counts its calls anew in the child.
"""

from __future__ import annotations

import atexit
import os
import threading
import time
import weakref

from recopt.util import buildcache

__all__ = ["BUILD_TIMEOUT", "FLAGS", "MAX_BUILDS", "MAX_BYTES", "NATIVE_AFTER", "RTOL", "Compiled",
           "compiler", "enabled", "prepare"]

#: calls served by the virtual machine before the compiler starts. Writing the C source
#: is the one cost a call pays, and both it and what the compiled code saves per call
#: grow with the Function's instructions, so the calls that repay the source are about
#: the same whatever the Function's size: compiling after as many calls as would have
#: repaid it (the rent-or-buy rule) never costs a caller more than twice the best choice
#: made knowing the number of calls in advance. The compiler's own time is spent by
#: another process (docs/theory.md, "When compiled code pays", has the figures)
NATIVE_AFTER = 512
#: longest a compiler may run [s] before it is killed (then the VM serves for good)
BUILD_TIMEOUT = 60.0
#: most compilers one process runs at once: a burst of handles reaching the threshold
#: together would otherwise start as many compilers as handles, which share the cores
#: with the caller and run past BUILD_TIMEOUT; a handle without a free slot keeps
#: counting and starts at one of its later calls
MAX_BUILDS = os.cpu_count() or 1
#: -O1: nearly all of -O2's speed of the call for far less of the compiler's time, where
#: -O0 leaves much of the speed behind (docs/theory.md, "When compiled code pays"); no
#: contraction of a * b + c into a fused multiply-add, so the compiled code rounds as
#: the VM does
FLAGS = ("-O1", "-fPIC", "-shared", "-ffp-contract=off")
#: relative agreement of every output with the VM's at the check of a loaded library:
#: the same operations in the same order with the same libm round alike; the bound
#: leaves room only for a libm that rounds a transcendental function differently
RTOL = 1e-9
#: most bytes of libraries kept in the cache's folder (least recently used removed first)
MAX_BYTES = 64 * 1024 * 1024
_SUFFIX = ".so"
#: the suffix of a library being written (renamed to its name when complete)
_PART = ".part"
_HANDLES: weakref.WeakSet = weakref.WeakSet()
_PRIVATE = {"pid": None, "dir": None, "forked": False}
_OFF, _COUNTING, _BUILDING, _LOADED, _NATIVE = "off", "counting", "building", "loaded", \
    "native"


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=lambda: _PRIVATE.update(forked=True))


def enabled() -> bool:
    """Whether compiled code may be used (``RECOPT_NATIVE`` is not ``0``)."""
    return os.environ.get("RECOPT_NATIVE", "1").strip() not in ("0", "no", "off", "false")


def compiler():
    """The compiler's command (a list of words), or None when there is none."""
    import shlex
    import shutil

    own = os.environ.get("CC", "").strip()
    if own:
        try:
            words = shlex.split(own)
        except ValueError:
            return None
        return words or None
    for name in ("cc", "gcc"):
        path = shutil.which(name)
        if path:
            return [path]
    return None


class Compiled:
    """One Function, the virtual machine's until its compiled code is built and checked.

    Parameters
    ----------
    function : casadi.Function
        An SX or MX Function (anything ``casadi.CodeGenerator`` can write).
    after : int, optional
        Calls before the compiler starts (default :data:`NATIVE_AFTER`).

    Attributes
    ----------
    function : casadi.Function
        The Function to call now: the VM's, or the compiled one once checked.
    pending : bool
        Whether :meth:`tick` must still run before calls (counting, building, or a
        loaded library not yet checked); False once settled either way.
    """

    def __init__(self, function, after: int | None = None):
        self.vm = function
        self.function = function
        self.after = NATIVE_AFTER if after is None else int(after)
        self.state = _COUNTING
        self.pending = True
        self.calls = 0
        self.reason = ""  #: why the VM serves (after a failure), for diagnostics
        self._lock = threading.Lock()
        self._job = None  # the running build: _Build
        self._loaded = None  # a loaded library's Function, before its check
        self._path = None  # its file
        self._pid = os.getpid()
        _HANDLES.add(self)

    def tick(self, args=None) -> None:
        """Count one call and advance the build; ``args`` are the call's inputs (lists or
        arrays of nonzeros), on which a freshly loaded library is checked."""
        with self._lock:
            if os.getpid() != self._pid:  # a forked child: the build is the parent's
                self._forked()
            self.calls += 1
            if self.state == _COUNTING and self.calls >= self.after and _free_slot():
                self._start()
            if self.state == _BUILDING:
                self._poll(wait=False)
            if self.state == _LOADED and args is not None:
                self._check(args)

    def ready(self, wait: bool = False) -> bool:
        """Start the build now (if it has not started) and, with ``wait``, wait for it.

        Without ``wait`` the build starts only if fewer than :data:`MAX_BUILDS` compilers
        of this process run; with it, it waits for one of them to end first.
        Returns whether a compiled library is loaded (it replaces the VM's Function at the
        next call, once that call's outputs agree).
        """
        with self._lock:
            if os.getpid() != self._pid:
                self._forked()
            if self.state == _COUNTING and (_free_slot() or wait and _wait_for_slot()):
                self._start()
            if self.state == _BUILDING:
                self._poll(wait=wait)
            return self.state in (_LOADED, _NATIVE)

    def _forked(self):
        self._pid = os.getpid()
        self._job = None
        if self.state in (_BUILDING, _LOADED):
            self.state, self.calls = _COUNTING, 0

    def _fail(self, reason: str) -> None:
        self.state, self.pending, self.reason = _OFF, False, reason
        self.function, self._job, self._loaded = self.vm, None, None

    def _start(self) -> None:
        if not enabled():
            return self._fail("RECOPT_NATIVE=0")
        cc = compiler()
        if cc is None:
            return self._fail("no C compiler (set CC)")
        try:
            source = _source(self.vm)
            folder, cached = _folder()
            name = _digest(source, cc) + _SUFFIX
            target = os.path.join(folder, name)
            if cached and os.path.exists(target):
                if self._load(target, keep=False):
                    return None
                _remove(target)
            self._job = _Build(cc, source, target, folder)
            self.state = _BUILDING
        except Exception as err:  # noqa: BLE001 - any failure leaves the VM serving
            self._fail(f"{type(err).__name__}: {err}")
        return None

    def _poll(self, wait: bool) -> None:
        job = self._job
        try:
            done = job.finish(wait)
        except Exception as err:  # noqa: BLE001 - a failed build leaves the VM serving
            return self._fail(f"{type(err).__name__}: {err}")
        if done is None:
            return None
        if not done:
            return self._fail(job.error)
        self._job = None
        if not self._load(job.target, keep=True):
            _remove(job.target)
        return None

    def _load(self, path: str, keep: bool) -> bool:
        """Load a library; False (and the VM serving) when it does not load or does not
        match the VM's Function's inputs and outputs."""
        import casadi as ca

        vm = self.vm
        try:
            if os.stat(path).st_uid != os.getuid():
                raise OSError("not the current user's")
            own = ca.external(vm.name(), path)
            same = (own.n_in() == vm.n_in() and own.n_out() == vm.n_out()
                    and all(own.sparsity_in(i) == vm.sparsity_in(i) for i in range(vm.n_in()))
                    and all(own.sparsity_out(i) == vm.sparsity_out(i)
                            for i in range(vm.n_out())))
            if not same:
                raise ValueError("inputs or outputs differ from the VM's")
        except Exception as err:  # noqa: BLE001 - a library that does not load is a miss
            if keep:
                self._fail(f"{type(err).__name__}: {err}")
            return False
        _touch(path)
        self._loaded, self._path, self.state = own, path, _LOADED
        return True

    def _check(self, args) -> None:
        """Keep the loaded library if its outputs at ``args`` agree with the VM's."""
        import numpy as np

        vm, own = self.vm, self._loaded
        try:
            ins = [_dm(vm.sparsity_in(i), a) for i, a in enumerate(args)]
            ref, got = vm.call(ins), own.call(ins)
            agree = all(np.allclose(np.asarray(g.nonzeros()), np.asarray(r.nonzeros()),
                                    rtol=RTOL, atol=0.0, equal_nan=True)
                        for g, r in zip(got, ref))
        except Exception as err:  # noqa: BLE001 - a library that fails its check is dropped
            agree, why = False, f"{type(err).__name__}: {err}"
        else:
            why = "the compiled outputs differ from the VM's"
        if not agree:
            _remove(self._path)  # never loaded again, here or by a later process
            return self._fail(why)
        self.function, self._loaded = own, None
        self.state, self.pending = _NATIVE, False
        return None


def prepare(handles=None, wait: bool = True) -> int:
    """Start the builds of ``handles`` (default: every handle of this process) at once,
    then with ``wait`` wait for each; returns how many have a compiled library loaded."""
    handles = list(_HANDLES) if handles is None else list(handles)
    for h in handles:
        h.ready(wait=False)
    return sum(bool(h.ready(wait=wait)) for h in handles)


class _Build:
    """The compiler running on one source, in its own process group, writing a
    temporary library that is renamed to ``target`` when complete."""

    def __init__(self, cc, source: str, target: str, folder: str):
        import subprocess

        self.pid = os.getpid()
        stem = f"{target}.{self.pid}.{os.urandom(4).hex()}"
        self.source, self.part, self.log = stem + ".c", stem + _PART, stem + ".log"
        self.target, self.error = target, ""
        with open(self.source, "w") as f:
            f.write(source)
        self.started = time.monotonic()
        with open(self.log, "wb") as log:  # a file: a pipe could fill and stall the compiler
            self.process = subprocess.Popen(
                [*cc, *FLAGS, self.source, "-o", self.part], stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL, stderr=log, cwd=folder, start_new_session=True)
        _JOBS.add(self)

    def running(self) -> bool:
        """Whether the compiler still runs (this process's, not yet ended)."""
        return self.pid == os.getpid() and self.process.poll() is None

    def end(self) -> None:
        """Wait for the compiler to exit, killing it at its time bound; the result is
        left for :meth:`finish` of the handle that started it."""
        import subprocess

        left = BUILD_TIMEOUT - (time.monotonic() - self.started)
        try:
            self.process.wait(timeout=max(left, 0.0))
        except subprocess.TimeoutExpired:
            self.kill()

    def finish(self, wait: bool):
        """True when the library is in place, False on failure, None while it runs."""
        if wait:
            self.end()
        code = self.process.poll()
        if code is None and time.monotonic() - self.started < BUILD_TIMEOUT:
            return None
        if code is None or code < 0 and time.monotonic() - self.started >= BUILD_TIMEOUT:
            self.kill()
            self.error = f"the compiler ran longer than {BUILD_TIMEOUT:g} s"
        elif code != 0:
            try:
                with open(self.log, errors="replace") as f:
                    message = f.read()[-500:].strip()
            except OSError:
                message = ""
            self.error = f"the compiler failed ({code}): {message}"
        else:
            os.replace(self.part, self.target)
            buildcache.prune(os.path.dirname(self.target), _SUFFIX, (_PART, ".c", ".log"),
                             MAX_BYTES)
        self.close()
        return code == 0

    def kill(self) -> None:
        import signal

        try:
            os.killpg(self.process.pid, signal.SIGKILL)
        except OSError:
            pass
        self.process.wait()

    def close(self) -> None:
        _JOBS.discard(self)
        for path in (self.source, self.part, self.log):
            _remove(path)


_JOBS: set = set()


def _free_slot() -> bool:
    """Whether fewer than :data:`MAX_BUILDS` of this process's compilers run."""
    return sum(job.running() for job in list(_JOBS)) < MAX_BUILDS


def _wait_for_slot() -> bool:
    """Wait until a compiler slot is free: each turn ends the oldest running compiler
    (by its exit or at its time bound), so this ends within the jobs' own bounds."""
    for _ in range(len(_JOBS) + 1):
        running = [job for job in list(_JOBS) if job.running()]
        if len(running) < MAX_BUILDS:
            return True
        min(running, key=lambda job: job.started).end()
    return _free_slot()


@atexit.register
def _at_exit() -> None:
    """Stop this process's compilers and remove its private directory."""
    for job in list(_JOBS):
        if job.pid == os.getpid():
            job.kill()
            job.close()
    if _PRIVATE["dir"] is not None and _PRIVATE["pid"] == os.getpid():
        import shutil

        shutil.rmtree(_PRIVATE["dir"], ignore_errors=True)


def _source(function) -> str:
    """The C source of ``function`` alone, with CasADi's external entry points."""
    import casadi as ca

    gen = ca.CodeGenerator(f"{function.name()}.c", {"with_header": False})
    gen.add(function)
    return gen.dump()


def _digest(source: str, cc) -> str:
    """A library's name: a hash of its source, the compiler (its words and the size and
    time of its program file), the flags, CasADi's version and the machine."""
    import hashlib
    import platform
    import shutil

    import casadi as ca

    h = hashlib.blake2b(digest_size=16)
    program = shutil.which(cc[0]) or cc[0]
    try:
        st = os.stat(program)
        stamp = f"{st.st_size} {st.st_mtime_ns}"
    except OSError:
        stamp = "-"
    h.update(f"{cc!r} {stamp} {FLAGS!r} {ca.__version__} {platform.machine()}\n".encode())
    h.update(source.encode())
    return h.hexdigest()


def _folder():
    """(directory for libraries, whether it is the shared cache's)."""
    if buildcache.enabled():
        folder = os.path.join(buildcache.cache_dir(), "native")
        try:
            os.makedirs(folder, mode=0o700, exist_ok=True)
            if os.access(folder, os.W_OK):
                return folder, True
        except OSError:
            pass
    if _PRIVATE["forked"]:
        # a forked worker ends by os._exit, without exit handlers: a private directory
        # would outlive it
        raise OSError("a forked child compiles only into the build cache")
    if _PRIVATE["pid"] != os.getpid():
        import tempfile

        _PRIVATE["dir"], _PRIVATE["pid"] = tempfile.mkdtemp(prefix="recopt-native-"), \
            os.getpid()
    return _PRIVATE["dir"], False


def _dm(sparsity, values):
    import casadi as ca

    return ca.DM(sparsity, [float(v) for v in values])


def _touch(path: str) -> None:
    try:
        os.utime(path)  # recently used: pruned last
    except OSError:
        pass


def _remove(path: str) -> None:
    try:
        os.unlink(path)
    except OSError:
        pass


