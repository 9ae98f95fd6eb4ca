"""Batch runs: sweeps and folders of problems, run case by case or as arrays, on local worker
processes or a Dask cluster; deployment envelopes live in :mod:`recopt.batch.envelope`.

The sweep file format and the table's columns: docs/batch.md.
"""

from recopt.batch.case import CONSTRAINT_ORDER, TIMING_COLUMNS, BatchOptions, columns, run_case
from recopt.batch.pool import DEFAULT_CONNECT_TIMEOUT, connect_scheduler, run_chunks
from recopt.batch.runner import COLUMN_CHUNK_SIZE, DEFAULT_CHUNK_SIZE, BatchSummary, run_batch
from recopt.batch.sweep import FolderCases, Sweep, load_cases, load_sweep
from recopt.batch.vector import run_chunk, vector_designs

__all__ = [
    "Sweep",
    "FolderCases",
    "BatchOptions",
    "BatchSummary",
    "load_sweep",
    "load_cases",
    "run_case",
    "run_chunk",
    "run_chunks",
    "connect_scheduler",
    "DEFAULT_CONNECT_TIMEOUT",
    "run_batch",
    "columns",
    "DEFAULT_CHUNK_SIZE",
    "COLUMN_CHUNK_SIZE",
    "TIMING_COLUMNS",
    "CONSTRAINT_ORDER",
    "vector_designs",
]
