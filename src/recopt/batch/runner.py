"""Batch runs: many problems (a folder of files or a sweep around a base problem).

A *case* is one problem (:mod:`recopt.batch.case`); chunks of cases run on local
processes or a Dask cluster (:mod:`recopt.batch.pool`), and every finished chunk is a
part file (:mod:`recopt.batch.parts`), merged at the end into one table.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

from recopt.batch.case import BatchOptions, columns
from recopt.batch.columns import fits_columns
from recopt.batch.parts import (
    PARTS_FORMAT,
    TableMerge,
    arrow_schema,
    chunk_ranges,
    csv_rows,
    done_ids,
    parquet_part,
    write_part,
)
from recopt.batch.pool import DEFAULT_CONNECT_TIMEOUT, MAX_WORKERS, connect_scheduler, run_chunks
from recopt.batch.sweep import FolderCases, Sweep, load_cases
from recopt.batch.vector import chunk_table
from recopt.output.files import check_output
from recopt.problem import ProblemError

__all__ = ["BatchSummary", "run_batch", "DEFAULT_CHUNK_SIZE", "COLUMN_CHUNK_SIZE"]

DEFAULT_CHUNK_SIZE = 500
COLUMN_CHUNK_SIZE = 5000  #: default chunk of a design-only sweep run as columns


@dataclass
class BatchSummary:
    """What a batch did."""

    total: int  #: cases in the batch
    skipped: int  #: cases already finished before (resume)
    ran: int  #: cases run now
    failed: int  #: rows with status bad_input / error / not_converged (this run)
    infeasible: int  #: rows with status infeasible (this run)
    seconds: float  #: wall time of this run [s]
    outputs: list  #: files written
    workers: int | str  #: worker processes, or the Dask scheduler's address
    units: str = "report"  #: units of the table written ("report" or "si")

    @property
    def rate(self) -> float:
        """Cases per second of this run [1/s]."""
        return self.ran / self.seconds if self.seconds > 0 else float("nan")

    def to_dict(self) -> dict:
        """JSON-ready dict."""
        return {"total": self.total, "skipped": self.skipped, "ran": self.ran,
                "failed": self.failed, "infeasible": self.infeasible,
                "seconds": self.seconds, "rate": self.rate, "outputs": self.outputs,
                "workers": self.workers, "units": self.units}


_FAILED = ("bad_input", "error", "not_converged")


def run_batch(path_or_cases, out=None, parquet=None, options: BatchOptions = BatchOptions(),
              workers=None, chunk_size=None, scheduler=None, resume=False,
              progress=True, connect_timeout=DEFAULT_CONNECT_TIMEOUT) -> BatchSummary:
    """Run a batch and write its table (CSV ``out`` and/or Parquet ``parquet``).

    Parameters
    ----------
    path_or_cases : str, Path, Sweep or FolderCases
        A sweep file, a folder of problem files, or a loaded case source.
    out, parquet : str, optional
        Output table files; at least one (default: ``<name>_results.csv``).
    options : BatchOptions
        optimize / free / simulate / stages.
    workers : int, optional
        Local worker processes (default: the number of cores); 0 runs in this process.
    chunk_size : int, optional
        Cases per chunk (one part file each); default :data:`DEFAULT_CHUNK_SIZE`, or
        :data:`COLUMN_CHUNK_SIZE` for a sweep that runs as columns.
    scheduler : str, optional
        Address of a Dask distributed scheduler (e.g. ``tcp://host:8786``): run there.
    connect_timeout : float
        Longest wait for the scheduler to answer [s]; one that does not, or that is no
        Dask scheduler, is a :class:`ProblemError` and leaves nothing behind.
    resume : bool
        Continue an interrupted batch with the same outputs: skip the finished case ids.
    progress : bool
        Show a tqdm progress bar on stderr.

    The folders of ``out`` and ``parquet`` must exist and be writable (ProblemError
    naming the folder otherwise; none is created). Local workers end when this process
    ends, however it ends.
    """
    # the scheduler is reached while this thread reads the batch (connecting mostly
    # waits on it), and answers before anything is written: one that does not leaves
    # nothing behind
    connecting = _connecting(scheduler, connect_timeout) if scheduler else None
    try:
        cases, chunk_size, out, parquet, store = _read(path_or_cases, options, workers,
                                                      chunk_size, out, parquet, resume)
    except BaseException:
        if connecting is not None:  # its client closes once it has connected
            connecting.add_done_callback(_close_connected)
        raise
    client = _connected(connecting, out, parquet) if connecting else None
    store.start()
    chunks = chunk_ranges(cases.size, store.done, chunk_size)
    # the outputs grow as the chunks finish, not in a serial step after the last one; the
    # merge is set up when the first chunk finishes, while the others compute
    tally = _Tally(store.parts_dir, lambda: TableMerge(
        store.parts_dir, out, parquet, arrow_schema(store.manifest["columns"]),
        [chunk[0] for chunk in chunks], options.units, options.optimize),
        _progress_bar(cases.size, len(store.done)) if progress else None, options.units)
    t0 = time.perf_counter()
    outputs = []

    def finish():  # the outputs complete, the parts removed (while the workers exit)
        outputs.extend(tally.opened_merge().close())
        shutil.rmtree(store.parts_dir)

    try:
        where = _run(_Shared(cases, options, store.parts_dir.absolute(), out is not None,
                             parquet is not None), chunks, tally, workers, client, finish)
    except BaseException:
        if tally.merge is not None:
            tally.merge.abort()
        if not store.done and not tally.ran:  # nothing finished: nothing to resume
            shutil.rmtree(store.parts_dir, ignore_errors=True)
        raise
    finally:
        tally.close()
    return BatchSummary(total=cases.size, skipped=len(store.done), ran=tally.ran,
                        failed=tally.failed, infeasible=tally.infeasible,
                        seconds=time.perf_counter() - t0, outputs=outputs,
                        workers=scheduler if client is not None else where,
                        units=options.units)


def _outputs(cases, out, parquet):
    """(out, parquet): the default CSV ``<name>_results.csv`` if neither is given; each
    one's folder and file type (.csv, .parquet) checked."""
    if out is None and parquet is None:
        stem = Path(getattr(cases, "source", None) or getattr(cases, "root", "batch")).stem
        out = f"{stem}_results.csv"
    for key, path, extensions in (("--out", out, (".csv",)), ("--parquet", parquet, (".parquet",))):
        if path is not None:
            check_output(key, path, extensions)
    return out, parquet


def _read(path_or_cases, options, workers, chunk_size, out, parquet, resume):
    """The batch's cases, its chunk size, its outputs and their store (all checked)."""
    if not isinstance(path_or_cases, (str, Path, Sweep, FolderCases)):
        raise ProblemError("path_or_cases", type(path_or_cases).__name__, "a sweep file, a "
                           "folder of problem files, or a Sweep or FolderCases")
    if not isinstance(options, BatchOptions):
        raise ProblemError("options", type(options).__name__, "a recopt.batch.BatchOptions")
    cases = load_cases(path_or_cases) if isinstance(path_or_cases, (str, Path)) \
        else path_or_cases
    chunk_size = _chunk_size(cases, options, chunk_size)
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or not 0 <= workers <= MAX_WORKERS):
        raise ProblemError("--workers", workers, f"a whole number from 0 to {MAX_WORKERS:,} "
                           "(0: in this process)")
    out, parquet = _outputs(cases, out, parquet)
    return cases, chunk_size, out, parquet, _Store.open(cases, options, out or parquet, resume)


def _connecting(scheduler, timeout):
    """A future of :func:`connect_scheduler`, which connects in a thread of its own (a
    daemon: a batch that ends before it has connected does not wait for it)."""
    import threading
    from concurrent.futures import Future

    future = Future()

    def connect():
        try:
            future.set_result(connect_scheduler(scheduler, timeout))
        except BaseException as exc:  # raised where the client is asked for
            future.set_exception(exc)

    threading.Thread(target=connect, name="recopt-connect", daemon=True).start()
    return future


def _close_connected(future) -> None:
    """Close the client of a connection that is no longer wanted."""
    if future.exception() is None:
        future.result().close()


def _connected(connecting, out, parquet):
    """The client of ``connecting``, while a thread imports the modules that the merge of
    the outputs needs: what the import has left when the chunks start runs beside them
    (an import of the same module here waits for it)."""
    import threading
    from importlib import import_module

    modules = (["pyarrow", "recopt.output.files"] + (["pyarrow.csv"] if out else [])
               + (["pyarrow.parquet", "recopt.batch.pqjoin"] if parquet else []))
    threading.Thread(target=lambda: [import_module(name) for name in modules],
                     name="recopt-imports").start()
    return connecting.result()


def _run(shared, chunks, tally, workers, client, last):
    """Run the chunks (:func:`_batch_task` with ``shared``) on the Dask ``client``, else
    on ``workers`` local processes (None: one per core), then ``last()``; the number of
    local workers used (0: in this process)."""
    if client is not None:
        run_chunks(_batch_task, shared._replace(token=_run_token(shared.parts_dir)), chunks,
                   tally.finished, scheduler=client, last=last)
        return None
    if workers is None:
        workers = os.cpu_count() or 1
    if workers == 0 or len(chunks) <= 1:  # one chunk: a pool would not help
        for chunk in chunks:
            tally.finished(_batch_task(shared, chunk))
        last()
        return 0
    workers = min(workers, len(chunks))  # no worker without a chunk to run
    run_chunks(_batch_task, shared, chunks, tally.finished, workers=workers,
               preload=_preload(shared), last=last)
    return workers


def _chunk_size(cases, options, chunk_size) -> int:
    """The chunk size asked for, or the default of the batch's path (checked)."""
    if chunk_size is None:  # the column path's cost per chunk is worth spreading wider
        chunk_size = COLUMN_CHUNK_SIZE if fits_columns(cases, options) else DEFAULT_CHUNK_SIZE
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
        raise ProblemError("--chunk-size", chunk_size, "a whole number >= 1")
    return chunk_size


@dataclass
class _Store:
    """The parts directory of a batch (``OUT.parts``): its manifest and finished parts."""

    parts_dir: Path
    manifest: dict  #: fingerprint, cases, columns, source, options
    done: set  #: case ids already in part files (resume)
    main_out: str  #: the path of the main output (--out, else --parquet)

    @classmethod
    def open(cls, cases, options, main_out, resume) -> "_Store":
        """The store of the outputs ``main_out``; ProblemError if an unfinished batch is
        there and ``resume`` is off, or it was started with other cases or options."""
        cols = columns(cases, options)
        fingerprint = hashlib.sha256(  # PARTS_FORMAT: parts of another layout never resume
            (PARTS_FORMAT + cases.fingerprint() + options.fingerprint()
             + json.dumps(list(cols))).encode()
        ).hexdigest()
        manifest = {"fingerprint": fingerprint, "cases": cases.size, "columns": cols,
                    "source": getattr(cases, "source", None) or getattr(cases, "root", None),
                    "options": dict(zip(("optimize", "free", "simulate", "stages", "certify"),
                                        json.loads(options.fingerprint())))}
        store = cls(Path(f"{main_out}.parts"), manifest, set(), str(main_out))
        if store.parts_dir.exists():
            store.done = store._resumed(resume, options.units)
        return store

    def _resumed(self, resume, units) -> set:
        if not resume:
            raise ProblemError("--out", self.main_out,
                               f"{self.parts_dir} holds an unfinished batch: pass --resume to "
                               "continue it, or delete that directory to start again")
        try:
            old = json.loads((self.parts_dir / "manifest.json").read_text())
        except (OSError, ValueError):
            old = {}
        if old.get("fingerprint") != self.manifest["fingerprint"]:
            raise ProblemError("--resume", str(self.parts_dir),
                               "the unfinished batch there was started with other cases or "
                               "options; delete that directory to start again")
        # the Dask workers of the interrupted run may still be computing: without its
        # token they write nothing more here (_writes_parts)
        (self.parts_dir / _TOKEN_FILE).unlink(missing_ok=True)
        return done_ids(self.parts_dir, units)

    def start(self) -> None:
        """Create the parts directory and its manifest (unless resuming)."""
        if self.parts_dir.exists():
            return
        from recopt.output.files import write_atomic

        self.parts_dir.mkdir()
        write_atomic(self.parts_dir / "manifest.json",
                     lambda tmp: Path(tmp).write_text(json.dumps(self.manifest, indent=2)))


def _progress_bar(total, initial):
    from tqdm import tqdm

    class _Bar(tqdm):
        # no monitor thread: with no other thread running, the workers are forks of
        # this process (recopt.batch.pool), which start without importing anything
        monitor_interval = 0

    return _Bar(total=total, initial=initial, unit="case", file=sys.stderr,
                dynamic_ncols=True, mininterval=0.5, desc="batch")


@dataclass
class _Tally:
    """The counts of the chunks finished in this run (and the progress bar); each
    finished part goes on to the merge, which ``open_merge()`` sets up when first needed."""

    parts_dir: Path
    open_merge: object  #: () -> TableMerge
    bar: object = None
    units: str = "report"  #: of the batch's outputs
    merge: TableMerge | None = None
    ran: int = 0
    failed: int = 0
    infeasible: int = 0

    def finished(self, result) -> None:
        """Count a finished chunk (a table from a Dask worker is written here first)."""
        if not isinstance(result, dict):
            result = _write_part(self.parts_dir, *result, self.units == "report")
        self.opened_merge().finished(result["first"], result["layout"])
        self.ran += result["ran"]
        self.failed += result["failed"]
        self.infeasible += result["infeasible"]
        if self.bar is not None:
            self.bar.update(result["ran"])
            self.bar.set_postfix(failed=self.failed, infeasible=self.infeasible,
                                 refresh=False)

    def opened_merge(self) -> TableMerge:
        """The merge, set up now if it is not yet."""
        if self.merge is None:
            self.merge = self.open_merge()
        return self.merge

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


class _Shared(NamedTuple):
    """What every chunk of a batch shares (sent once to each worker)."""

    cases: object  #: the case source
    options: BatchOptions
    parts_dir: Path  #: the parts directory (absolute)
    csv: bool  #: the batch writes a CSV: the workers encode its rows
    parquet: bool  #: the batch writes Parquet: the workers encode each chunk's file
    token: str | None = None  #: a Dask run's :func:`_run_token` (None: local workers)


#: the file in the parts directory that names the Dask run writing there now
_TOKEN_FILE = "run-token"


def _run_token(parts_dir) -> str:
    """A new token of this run, written to the parts directory: a Dask worker that reads
    the same there shares this file system (and the run is still this one), so it writes
    its parts itself; any other returns them."""
    import secrets

    from recopt.output.files import write_atomic

    token = secrets.token_hex(16)
    write_atomic(Path(parts_dir) / _TOKEN_FILE, lambda tmp: Path(tmp).write_text(token))
    return token


def _writes_parts(shared: _Shared) -> bool:
    """True if this process writes its chunks' parts (a local worker, or a Dask worker
    that sees the run's token in the parts directory)."""
    if shared.token is None:
        return True
    try:
        return (Path(shared.parts_dir) / _TOKEN_FILE).read_text() == shared.token
    except (OSError, UnicodeDecodeError):
        return False


def _batch_task(shared: _Shared, case_ids):
    """One chunk's table (and its CSV rows and Parquet file for the outputs the batch
    writes), written to its part files by the worker (the counts return), or returned
    when the worker cannot write there (a Dask worker on another file system)."""
    options = shared.options
    table = chunk_table(shared.cases, case_ids, options)
    rows = csv_rows(table, options.units, options.optimize) if shared.csv else None
    data = parquet_part(table, options.units, options.optimize) if shared.parquet else None
    if _writes_parts(shared):
        try:
            return _write_part(shared.parts_dir, table, rows, data, options.units == "report")
        except OSError:  # a directory that takes no files from here: the caller writes
            if shared.token is None:
                raise
    return table, rows, data


def _write_part(parts_dir, table, rows=None, parquet=None, report_units=False) -> dict:
    """Write a finished chunk's part files (its Parquet file the table itself when in
    ``report_units``: :func:`recopt.batch.parts.write_part`); its first case id, its
    counts of cases, failures, infeasibles, and where its Parquet file's row groups are."""
    from collections import Counter

    from recopt.batch.pqjoin import row_groups

    status = Counter(table.column("status").to_pylist())
    write_part(parts_dir, table, rows, parquet, parquet_is_table=report_units)
    return {"first": table.column("case_id")[0].as_py(), "ran": table.num_rows,
            "failed": sum(status[s] for s in _FAILED), "infeasible": status["infeasible"],
            "layout": row_groups(parquet) if parquet is not None else None}


def _preload(shared: _Shared) -> list:
    """The modules a worker needs (imported once, before the workers start)."""
    options = shared.options
    return (["recopt.batch.vector", "recopt.batch.columns", "recopt.procedure", "numpy",
             "pyarrow", "recopt.output.files", "recopt.core.atmosphere",
             "recopt.util.labels"]
            + (["pyarrow.csv"] if shared.csv else [])
            + (["pyarrow.parquet", "recopt.batch.pqjoin"] if shared.parquet else [])
            + (["pyarrow.compute"] if options.units == "si" else [])
            + (["recopt.optimizer"] if options.optimize else [])
            + (["recopt.simulator"] if options.simulate else []))
