"""The ``recopt`` command line: one module per subcommand (parse, call, print).

:mod:`.main` holds the parser, the shared arguments and ``recopt design``; :mod:`.optimize`,
:mod:`.simulate` and :mod:`.batch` (``batch`` and ``envelope``) the others.
"""

import os

# Before numpy (and CasADi's own OpenBLAS) is loaded: an OpenBLAS worker thread busy-waits
# for a while after it is started and after every call that wakes it, a large share of
# a short command's CPU; recopt's arrays are far too small for a threaded BLAS to pay. A
# value the user set is kept.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from recopt.cli.main import (  # noqa: E402 - after the thread count is set
    EXIT_BAD_INPUT,
    EXIT_INFEASIBLE,
    EXIT_OK,
    add_problem_arguments,
    build_parser,
    comma_list,
    emit,
    load_from_args,
    main,
    write_atomic,
)

__all__ = ["main", "build_parser", "add_problem_arguments", "load_from_args", "emit",
           "comma_list", "write_atomic", "EXIT_OK", "EXIT_INFEASIBLE", "EXIT_BAD_INPUT"]
