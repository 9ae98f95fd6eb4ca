"""`recopt --help` stays quick: no heavy library is imported by the CLI's parser."""

import subprocess
import sys

HEAVY = ["casadi", "scipy.integrate", "cvxpy", "matplotlib", "dask", "pandas", "pint"]


def test_cli_parser_imports_no_heavy_library():
    code = (
        "import sys, recopt.cli; recopt.cli.build_parser(); "
        f"print([m for m in {HEAVY!r} if m in sys.modules])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", f"imported at --help time: {out.stdout}"
