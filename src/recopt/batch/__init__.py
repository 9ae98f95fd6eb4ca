"""Batch runs: sweeps and folders of problems, run case by case or as arrays, on local worker
processes or a Dask cluster; deployment envelopes live in :mod:`recopt.batch.envelope`.

The sweep file format and the table's columns: docs/batch.md.
"""

from importlib import import_module

#: public name -> the module that defines it (imported on first use, PEP 562: a module
#: of the package, such as procwatch for the optimizer's watchdog, loads nothing else)
_HOME = {
    "CONSTRAINT_ORDER": "case", "TIMING_COLUMNS": "case", "BatchOptions": "case",
    "columns": "case", "run_case": "case",
    "DEFAULT_CONNECT_TIMEOUT": "pool", "connect_scheduler": "pool", "run_chunks": "pool",
    "COLUMN_CHUNK_SIZE": "runner", "DEFAULT_CHUNK_SIZE": "runner", "BatchSummary": "runner",
    "run_batch": "runner",
    "FolderCases": "sweep", "Sweep": "sweep", "load_cases": "sweep", "load_sweep": "sweep",
    "run_chunk": "vector", "vector_designs": "arrays",
}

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


def __getattr__(name):
    if name not in _HOME:
        raise AttributeError(f"module 'recopt.batch' has no attribute {name!r}")
    value = getattr(import_module(f"recopt.batch.{_HOME[name]}"), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(list(globals()) + list(_HOME))
