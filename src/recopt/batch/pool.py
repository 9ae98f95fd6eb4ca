"""Chunks of work on local worker processes or a Dask distributed cluster."""

from __future__ import annotations

import os
from contextlib import contextmanager
from importlib import import_module

from recopt.problem import ProblemError

__all__ = ["run_chunks", "connect_scheduler", "frozen_heap", "WorkerError",
           "DEFAULT_CONNECT_TIMEOUT"]

DEFAULT_CONNECT_TIMEOUT = 10.0  #: longest wait for a Dask scheduler to answer [s]
_WORKER_STATE: dict = {}


def _pool_init(task, shared, main_pid):
    from recopt.batch.procwatch import exit_when_gone

    exit_when_gone(main_pid)  # no worker computes on for a main process that is gone
    _WORKER_STATE["task"], _WORKER_STATE["shared"] = task, shared


def _pool_call(chunk):
    return _WORKER_STATE["task"](_WORKER_STATE["shared"], chunk)


#: most local worker processes: each is a fork of this one, at most one per chunk
MAX_WORKERS = 1024


def run_chunks(task, shared, chunks, finished, *, workers=None, scheduler=None, preload=(),
               connect_timeout=DEFAULT_CONNECT_TIMEOUT, last=None):
    """Run ``task(shared, chunk)`` for every chunk on local processes or a Dask cluster.

    Parameters
    ----------
    task : callable
        A module-level function (it is pickled by reference).
    shared : object
        Sent once to every worker (picklable).
    chunks : iterable
        The chunks, in order.
    finished : callable
        Called in this process with each chunk's result as it completes (completion
        order, not chunk order).
    workers : int, optional
        Local worker processes (default: the number of cores); 0 runs in this process.
    scheduler : str or dask.distributed.Client, optional
        Address of a Dask distributed scheduler, or a client connected to one (closed at
        the end): run there instead.
    preload : sequence of str
        Modules the local workers' fork server imports once.
    connect_timeout : float
        Longest wait for the scheduler at an address to answer [s] (ProblemError).
    last : callable, optional
        Called once in this process after the last ``finished``, while the local workers
        exit (before the Dask client closes): the caller's closing work overlaps theirs.

    Notes
    -----
    Local workers are forks of this process when it runs no other thread (one chunk in
    flight per worker, :func:`_chunks_forked`), else workers of a
    ``ProcessPoolExecutor`` forked from a clean fork-server process (no fork of this
    process's threads; at most 4 chunks per worker in flight); like spawn, a script that
    calls this needs the ``if __name__ == "__main__":`` guard in the second case. So
    memory stays bounded. On Ctrl-C, a worker's exception or a worker that dies, the
    workers are stopped at once; each worker also ends by itself when this process ends
    (even by SIGKILL).
    """
    if scheduler is not None:
        client = (connect_scheduler(scheduler, connect_timeout) if isinstance(scheduler, str)
                  else scheduler)
        _chunks_dask(client, task, shared, chunks, finished, last)
        return
    chunks = list(chunks)
    if workers is None:
        workers = os.cpu_count() or 1
    if workers == 0 or len(chunks) <= 1:  # one chunk: a pool would not help
        for chunk in chunks:
            finished(task(shared, chunk))
        if last is not None:
            last()
        return
    ctx = _context(preload)
    if ctx is None:
        _chunks_forked(task, shared, chunks, finished, workers, last)
        return
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    pending = set()
    queue = iter(chunks)
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_pool_init,
                               initargs=(task, shared, os.getpid()))
    try:
        for chunk in queue:  # at most 4 chunks per worker in flight: bounded memory
            pending.add(pool.submit(_pool_call, chunk))
            if len(pending) >= 4 * workers:
                break
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in done:
                finished(fut.result())
                nxt = next(queue, None)
                if nxt is not None:
                    pending.add(pool.submit(_pool_call, nxt))
        _close_during(pool.shutdown, last)  # the workers exit (and are joined) meanwhile
    except BaseException:  # Ctrl-C or a broken pool: stop now, finished parts are kept
        pool.shutdown(wait=False, cancel_futures=True)
        for proc in list((getattr(pool, "_processes", None) or {}).values()):
            proc.terminate()
        raise


class WorkerError(RuntimeError):
    """A local worker process ended before it returned its chunk's result."""


class _WorkerTraceback(Exception):
    """The traceback of an exception raised in a worker (its ``__cause__`` here)."""

    def __str__(self):
        return "\n" + self.args[0]


class _Worker:
    """A forked worker seen from this process: its pid, the pipe that takes it chunks and
    the one that brings back their results (pickles, one per chunk)."""

    def __init__(self, pid, tasks, results):
        self.pid = pid
        self.tasks = os.fdopen(tasks, "wb")
        self.results = os.fdopen(results, "rb")
        self.exit_code = None  #: once reaped: its exit code (a signal's: minus its number)

    def send(self, chunk):
        import pickle

        pickle.dump(chunk, self.tasks, pickle.HIGHEST_PROTOCOL)
        self.tasks.flush()

    def stop(self):
        """No more chunks: the worker reads the end of its pipe and exits."""
        if not self.tasks.closed:
            self.tasks.close()

    def reap(self, patience):
        """Wait for the worker to end, and kill it if it has not within ``patience`` [s]."""
        import signal

        if self.exit_code is not None:
            return
        try:
            if not _ends_within(self.pid, patience):
                os.kill(self.pid, signal.SIGKILL)
            self.exit_code = os.waitstatus_to_exitcode(os.waitpid(self.pid, 0)[1])
        except (ChildProcessError, ProcessLookupError):  # reaped already: SIGCHLD ignored
            self.exit_code = 0

    def ended(self) -> str:
        """How the worker ended, once its results' pipe has: it is reaped for that."""
        import signal

        self.reap(patience=1.0)  # the pipe ends with the process: it is ending now
        if self.exit_code == 0:  # or reaped without its status
            return "ended"
        if self.exit_code < 0:
            name = signal.Signals(-self.exit_code).name
            return f"was killed by signal {-self.exit_code} ({name})"
        return f"exited with code {self.exit_code}"


def _ends_within(pid, seconds) -> bool:
    """True if the child process ``pid`` ends (or has ended) within ``seconds``; it is
    left to reap. Waits on a pidfd (Linux 5.3+), which wakes at the end at once."""
    import select
    import time

    try:
        fd = os.pidfd_open(pid)
    except (AttributeError, OSError):  # no pidfd here: look every few milliseconds
        deadline = time.monotonic() + seconds
        while os.waitid(os.P_PID, pid, os.WEXITED | os.WNOHANG | os.WNOWAIT) is None:
            if time.monotonic() >= deadline:
                return False
            time.sleep(0.005)
        return True
    try:
        return bool(select.select([fd], [], [], seconds)[0])
    finally:
        os.close(fd)


def _chunks_forked(task, shared, chunks, finished, workers, last):
    """:func:`run_chunks` on forks of this process (which runs no other thread).

    Each worker gets its first chunk in the memory it inherits, then one chunk at a time
    through a pipe: the next one as soon as it has returned a result (sent before that
    result is handed to ``finished``, so it computes meanwhile), and once none is left,
    the end of the pipe, at which it exits. So at most one chunk per worker is in flight,
    a worker that runs out of chunks ends while the others compute, and the chunks are
    taken in order by whichever worker is free. A worker's exception is raised here (its
    traceback as the cause); a worker that ends without its result (killed, crashed) is a
    :class:`WorkerError`; on either, or Ctrl-C here, every worker is killed at once.
    """
    import pickle
    import selectors
    import signal
    import sys

    queue = iter(chunks)
    procs = []
    for stream in (sys.stdout, sys.stderr):  # else each worker would write it again
        stream.flush()
    try:
        with frozen_heap():  # the workers inherit the frozen objects and keep them frozen
            for chunk in queue:
                procs.append(_fork_worker(task, shared, chunk, procs))
                if len(procs) == workers:
                    break
        with selectors.DefaultSelector() as selector:
            for worker in procs:
                selector.register(worker.results, selectors.EVENT_READ, worker)
            busy = len(procs)
            while busy:  # each pass takes one result at least (or raises)
                for key, _ in selector.select():
                    worker = key.data
                    try:  # a worker's pipe holds one result at a time: the reader's
                        ok, result = pickle.load(worker.results)  # buffer hides none
                    except (EOFError, pickle.UnpicklingError):  # none, or cut short
                        raise WorkerError(f"a worker process (pid {worker.pid}) "
                                          f"{worker.ended()} before it returned its chunk's "
                                          "result") from None
                    if not ok:
                        exc, trace = result
                        raise exc from _WorkerTraceback(trace)
                    chunk = next(queue, _DONE)
                    if chunk is _DONE:
                        worker.stop()
                        selector.unregister(worker.results)
                        busy -= 1
                    else:
                        worker.send(chunk)
                    finished(result)
        if last is not None:
            last()  # while the workers exit
    except BaseException:
        for worker in procs:
            if worker.exit_code is None:  # not yet reaped: its pid is still its own
                try:
                    os.kill(worker.pid, signal.SIGKILL)
                except ProcessLookupError:  # reaped already: SIGCHLD ignored
                    pass
        raise
    finally:
        for worker in procs:  # each has ended, or ends at the end of its pipe
            worker.stop()
            worker.results.close()
            worker.reap(patience=60.0)


_DONE = object()


def _fork_worker(task, shared, chunk, others) -> _Worker:
    """Fork a worker that runs ``task(shared, chunk)``, then the chunks that come through
    its pipe, until the pipe ends."""
    tasks_r, tasks_w = os.pipe()
    results_r, results_w = os.pipe()
    main_pid = os.getpid()
    try:
        pid = os.fork()
    except OSError:
        for fd in (tasks_r, tasks_w, results_r, results_w):
            os.close(fd)
        raise
    if pid == 0:  # the worker: it never returns into the caller's code
        code = 1
        try:
            os.close(tasks_w)
            os.close(results_r)
            for other in others:  # only this process holds the other workers' ends
                os.close(other.tasks.fileno())
                os.close(other.results.fileno())
            code = _work(task, shared, chunk, tasks_r, results_w, main_pid)
        finally:
            os._exit(code)
    os.close(tasks_r)
    os.close(results_w)
    return _Worker(pid, tasks_w, results_r)


def _work(task, shared, chunk, tasks, results, main_pid) -> int:
    """A forked worker's loop; its exit code."""
    import pickle
    import signal
    import sys
    import traceback

    from recopt.batch.procwatch import exit_when_gone

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C: the main process stops it
    exit_when_gone(main_pid)  # no worker computes on for a main process that is gone
    _keep_freed_memory()
    source, sink = os.fdopen(tasks, "rb"), os.fdopen(results, "wb")
    try:
        while True:
            try:
                message = (True, task(shared, chunk))
            except Exception as exc:
                message = (False, (exc, traceback.format_exc()))
            try:
                data = pickle.dumps(message, pickle.HIGHEST_PROTOCOL)
                if not message[0]:  # an exception that pickles may still not unpickle
                    pickle.loads(data)
            except Exception as exc:
                what = "result" if message[0] else f"exception ({message[1][0]!r})"
                message = (False, (RuntimeError(f"a chunk's {what} cannot be sent back from "
                                                f"its worker: {exc!r}"), traceback.format_exc()))
                data = pickle.dumps(message, pickle.HIGHEST_PROTOCOL)
            sink.write(data)
            sink.flush()
            if not message[0]:
                return 1
            try:
                chunk = pickle.load(source)
            except EOFError:  # the end of the pipe: no more chunks
                return 0
    except BrokenPipeError:  # the main process has gone
        return 1
    finally:
        for stream in (sys.stdout, sys.stderr):  # what the chunks printed
            try:
                stream.flush()
            except (OSError, ValueError):
                pass


#: glibc's mallopt parameters, and the largest values its own dynamic rule sets them to
#: (M_MMAP_THRESHOLD: 32 MiB on 64-bit systems; M_TRIM_THRESHOLD: twice that)
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3
_MMAP_THRESHOLD_MAX = 32 << 20


def _keep_freed_memory() -> None:
    """Let this process's malloc keep for its next allocations the memory it frees, where
    the C library is glibc (elsewhere its allocator's own policy stays).

    By default glibc maps each large block (from 128 KiB) on its own and unmaps it when
    freed, and gives the free top of its heap back to the system: a chunk's arrays then
    fault fresh pages in again in every chunk, and within one. glibc raises both
    thresholds itself as large blocks are freed, up to the values set here at once; a
    worker computes chunks of one size one after another, so the memory kept is about
    what its largest chunk needs, which it would take again anyway.
    """
    import ctypes

    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):  # no such call: not glibc
        return
    mallopt(_M_MMAP_THRESHOLD, _MMAP_THRESHOLD_MAX)
    mallopt(_M_TRIM_THRESHOLD, 2 * _MMAP_THRESHOLD_MAX)


def _context(preload):
    """How the workers start: None when they are forks of this process (it runs no other
    thread; ``preload`` is imported here first), else the multiprocessing context of a
    fork server.

    A fork copies only the calling thread, so with another thread running it could
    inherit a lock that thread holds; alone, this process forks safely, and its workers
    start with everything it has imported (the fork server imports ``preload`` anew
    before the first chunk, a serial cost that two workers cannot share).
    The forks need nothing of multiprocessing, whose import is then not made.
    """
    import threading

    if hasattr(os, "fork") and threading.active_count() == 1:
        for name in preload:  # what a fork-server worker would have imported
            import_module(name)
        return None
    import multiprocessing as mp

    methods = mp.get_all_start_methods()
    if "forkserver" in methods:
        ctx = mp.get_context("forkserver")
        ctx.set_forkserver_preload(list(preload) + ["numpy"])
        return ctx
    return mp.get_context("spawn")  # pragma: no cover - Windows


@contextmanager
def frozen_heap():
    """While inside, the garbage collector of this process leaves the objects that it
    has now out of its collections (``gc.freeze``); they are collected again afterwards.

    A collection of the oldest generation walks every object that the collector tracks,
    those of the imported modules too (numpy and pyarrow, and in a Dask worker
    distributed and tornado; docs/batch.md has what it costs), and a chunk's many
    short-lived lists trigger such collections. Around the forks of a local
    pool: the workers inherit the frozen objects and keep them frozen, so they never walk
    them nor write to their headers (which would copy every page they lie on). Around a
    Dask task's chunks: the worker's collections walk only what the chunks and its event
    loop make meanwhile (the chunks' objects still count towards its next full
    collection, which then comes outside the task). Nothing is done when objects are
    frozen already (by the caller, or by another task of the same worker, which
    unfreezes them when it ends).
    """
    import gc

    if gc.get_freeze_count():
        yield
        return
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()


def connect_scheduler(address: str, timeout: float = DEFAULT_CONNECT_TIMEOUT):
    """A Dask ``Client`` connected to the scheduler at ``address`` within ``timeout`` [s].

    Raises :class:`ProblemError` (key ``--scheduler``) when no scheduler answers in time
    or something other than a Dask scheduler answers, and (key ``--connect-timeout``)
    for a timeout that is not a number of seconds in (0, 3600].
    """
    if isinstance(timeout, bool) or not isinstance(timeout, (int, float)) \
            or not 0 < timeout <= 3600:
        raise ProblemError("--connect-timeout", timeout, "seconds, more than 0 and at most "
                           "3600")
    try:
        from dask.distributed import Client
    except ImportError as exc:  # pragma: no cover - dask is an optional dependency
        raise ProblemError("--scheduler", address, "needs dask[distributed]: "
                           "pip install 'dask[distributed]'") from exc
    try:
        return Client(address, timeout=timeout)
    except (OSError, TimeoutError) as exc:
        raise ProblemError("--scheduler", address, f"no Dask scheduler answered within "
                           f"{timeout:g} s (--connect-timeout): {exc}") from None
    except Exception as exc:  # something answered, but not as a Dask scheduler
        raise ProblemError("--scheduler", address, f"is not a Dask scheduler "
                           f"({type(exc).__name__}: {exc})") from None


def _chunks_dask(client, task, shared, chunks, finished, last=None):
    from dask.distributed import as_completed

    try:
        workers = client.scheduler_info().get("workers", {}).values()
        slots = max(1, sum(w.get("nthreads", 1) for w in workers))
        remote = _shared_for_tasks(client, shared)
        queue = iter(dask_groups(list(chunks), slots))
        futures = []
        for group in queue:
            futures.append(client.submit(_group_task, task, remote, group, pure=False))
            if len(futures) >= 4 * slots:
                break
        ac = as_completed(futures, with_results=True)  # gathered as they complete
        for fut, results in ac:
            if fut.status != "finished":  # cancelled: raise as result() does
                fut.result()
            fut.release()
            for result in results:
                finished(result)
            nxt = next(queue, None)
            if nxt is not None:
                ac.add(client.submit(_group_task, task, remote, nxt, pure=False))
    except BaseException:
        client.close()
        raise
    _close_during(client.close, last)  # its connections and its loop close meanwhile


#: a Dask task takes 1 / (DASK_SHARE x the cluster's worker threads) of the chunks not
#: yet given out (rounded up), so the runs shrink towards the end ...
DASK_SHARE = 2
#: ... and take at most this many chunks
DASK_MAX_GROUP = 8
#: the shared object, pickled, travels inside every task when it is at most this many
#: bytes; a larger one is scattered to every worker once
DASK_INLINE_BYTES = 64 * 1024


def dask_groups(chunks: list, slots: int) -> list:
    """``chunks`` cut into runs of consecutive chunks, one Dask task each.

    Dask spends CPU on every task, whatever it computes (the client's submit and gather,
    the scheduler's transitions, the worker's execution and reports), CPU the chunks share
    the cores with: fewer, larger tasks cost less. But the last tasks decide when the
    threads end: each run takes ``1 / (DASK_SHARE * slots)`` of the chunks still left
    (rounded up; ``slots``: the cluster's worker threads), so the first runs are long and
    the last ``DASK_SHARE * slots`` are single chunks, and a slower thread leaves the
    others at most about one chunk to wait for.
    """
    groups, start, n = [], 0, len(chunks)
    while start < n:
        size = min(DASK_MAX_GROUP, -(-(n - start) // (DASK_SHARE * slots)))
        groups.append(chunks[start:start + size])
        start += size
    return groups


def _shared_for_tasks(client, shared):
    """``shared`` pickled, as every task takes it: the bytes themselves when they are few
    (no scatter: a round trip to the scheduler and the workers before the first task),
    else a future of them scattered to every worker."""
    import cloudpickle

    data = cloudpickle.dumps(shared)
    if len(data) <= DASK_INLINE_BYTES:
        return data
    [remote] = client.scatter([data], broadcast=True)
    return remote


def _group_task(task, shared, chunks):
    """``task(shared, chunk)`` for each of ``chunks`` (one Dask task), their results
    (``shared`` pickled: bytes are opaque to Dask, which may rebuild the tuples and lists
    of a task's arguments)."""
    import pickle

    shared = pickle.loads(shared)
    with frozen_heap():  # the chunks' collections walk only what they make
        return [task(shared, chunk) for chunk in chunks]


def _close_during(close, last):
    """Run ``close`` in a thread while ``last`` (if any) runs here; return when both are done."""
    import threading

    closer = threading.Thread(target=close, name="recopt-close")
    closer.start()
    try:
        if last is not None:
            last()
    finally:
        closer.join()
