"""Batch runs: many problems (a folder of files or a sweep around a base problem).

A *case* is one problem (:mod:`recopt.batch.case`); chunks of cases run on local
processes or a Dask cluster (:mod:`recopt.batch.pool`), and every finished chunk is a
part file (:mod:`recopt.batch.parts`), merged at the end into one table.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from recopt.batch.case import BatchOptions, columns
from recopt.batch.columns import fits_columns
from recopt.batch.parts import (
    PARTS_FORMAT,
    _arrow_schema,
    _atomic_write_parquet,
    _check_folder,
    _chunks,
    _done_ids,
    _merge_parts,
    part_path,
)
from recopt.batch.pool import DEFAULT_CONNECT_TIMEOUT, connect_scheduler, run_chunks
from recopt.batch.sweep import load_cases
from recopt.batch.vector import chunk_table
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
    cases = load_cases(path_or_cases) if isinstance(path_or_cases, (str, Path)) \
        else path_or_cases
    if chunk_size is None:  # the column path's cost per chunk is worth spreading wider
        chunk_size = COLUMN_CHUNK_SIZE if fits_columns(cases, options) else DEFAULT_CHUNK_SIZE
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
        raise ProblemError("--chunk-size", chunk_size, "a whole number >= 1")
    if workers is not None and (not isinstance(workers, int) or workers < 0):
        raise ProblemError("--workers", workers, "a whole number >= 0 (0: in this process)")
    if out is None and parquet is None:
        stem = Path(getattr(cases, "source", None) or getattr(cases, "root", "batch")).stem
        out = f"{stem}_results.csv"
    for key, path in (("--out", out), ("--parquet", parquet)):
        if path is not None:
            _check_folder(key, path)
    main_out = out or parquet
    parts_dir = Path(f"{main_out}.parts")
    cols = columns(cases, options)
    schema = _arrow_schema(cols)
    fingerprint = hashlib.sha256(  # PARTS_FORMAT: parts of another layout never resume
        (PARTS_FORMAT + cases.fingerprint() + options.fingerprint()
         + json.dumps(list(cols))).encode()
    ).hexdigest()
    manifest = {"fingerprint": fingerprint, "cases": cases.size, "columns": cols,
                "source": getattr(cases, "source", None) or getattr(cases, "root", None),
                "options": dict(zip(("optimize", "free", "simulate", "stages", "certify"),
                                    json.loads(options.fingerprint())))}
    manifest_path = parts_dir / "manifest.json"
    if parts_dir.exists():
        if not resume:
            raise ProblemError("--out", str(main_out),
                               f"{parts_dir} holds an unfinished batch: pass --resume to "
                               "continue it, or delete that directory to start again")
        try:
            old = json.loads(manifest_path.read_text())
        except (OSError, ValueError):
            old = {}
        if old.get("fingerprint") != fingerprint:
            raise ProblemError("--resume", str(parts_dir),
                               "the unfinished batch there was started with other cases or "
                               "options; delete that directory to start again")
        done = _done_ids(parts_dir)
    # connect before anything is written: a scheduler that does not answer leaves nothing
    client = connect_scheduler(scheduler, connect_timeout) if scheduler else None
    if not parts_dir.exists():
        parts_dir.mkdir()
        from recopt.output.files import write_atomic

        write_atomic(manifest_path,
                     lambda tmp: Path(tmp).write_text(json.dumps(manifest, indent=2)))
        done = set()
    todo = [i for i in range(cases.size) if i not in done]
    chunks = _chunks(todo, chunk_size)
    if workers is None:
        workers = os.cpu_count() or 1
    counts = {"failed": 0, "infeasible": 0, "ran": 0}
    bar = None
    if progress:
        from tqdm import tqdm

        class _Bar(tqdm):
            # no monitor thread: with no other thread running, the workers are forks of
            # this process (recopt.batch.pool), which start without importing anything
            monitor_interval = 0

        bar = _Bar(total=cases.size, initial=len(done), unit="case", file=sys.stderr,
                   dynamic_ncols=True, mininterval=0.5, desc="batch")
    t0 = time.perf_counter()

    def finished(result):
        if not isinstance(result, dict):  # a table from a Dask worker: written here
            result = _write_part(parts_dir, result)
        for key in counts:
            counts[key] += result[key]
        if bar is not None:
            bar.update(result["ran"])
            bar.set_postfix(failed=counts["failed"], infeasible=counts["infeasible"],
                            refresh=False)

    try:
        if client is not None:
            _run_dask(client, cases, options, chunks, finished)
            where = scheduler
        elif workers == 0 or len(chunks) <= 1:  # one chunk: a pool would not help
            for chunk in chunks:
                finished(_batch_task((cases, options, parts_dir), chunk))
            where = 0
        else:
            _run_local(workers, cases, options, chunks, finished, parts_dir)
            where = workers
    except BaseException:
        if not done and not counts["ran"]:  # nothing finished: nothing to resume, leave nothing
            import shutil

            shutil.rmtree(parts_dir, ignore_errors=True)
        raise
    finally:
        if bar is not None:
            bar.close()
    seconds = time.perf_counter() - t0
    outputs = _merge_parts(parts_dir, out, parquet, schema, options.units, options.optimize)
    import shutil

    shutil.rmtree(parts_dir)
    return BatchSummary(total=cases.size, skipped=len(done), ran=counts["ran"],
                        failed=counts["failed"], infeasible=counts["infeasible"],
                        seconds=seconds, outputs=outputs, workers=where, units=options.units)


def _batch_task(shared, case_ids):
    """One chunk's table, written to its part file by the worker (the counts return),
    or returned when the parts live elsewhere (a Dask cluster: ``parts_dir`` None)."""
    cases, options, parts_dir = shared
    table = chunk_table(cases, case_ids, options)
    return table if parts_dir is None else _write_part(parts_dir, table)


def _write_part(parts_dir, table) -> dict:
    """Write a finished chunk's part file; its counts of cases, failures, infeasibles."""
    status = table.column("status").to_pylist()
    _atomic_write_parquet(table, part_path(parts_dir, table.column("case_id")[0].as_py()))
    return {"ran": len(status), "failed": sum(s in _FAILED for s in status),
            "infeasible": status.count("infeasible")}


def _run_local(workers, cases, options, chunks, finished, parts_dir):
    preload = (["recopt.batch.vector", "recopt.batch.columns", "recopt.procedure", "numpy",
                "pyarrow.parquet"]
               + (["recopt.optimizer"] if options.optimize else [])
               + (["recopt.simulator"] if options.simulate else []))
    run_chunks(_batch_task, (cases, options, parts_dir), chunks, finished, workers=workers,
               preload=preload)


def _run_dask(client, cases, options, chunks, finished):
    run_chunks(_batch_task, (cases, options, None), chunks, finished, scheduler=client)
