"""A Latin-hypercube batch refuses a bad option or output before it draws its sample.

Drawing the sample imports scipy.stats (qmc), about a second of CPU; the command's checks of
its options and outputs come first, so a bad one is refused without that import. The
commands run in a fresh interpreter, the only place where sys.modules tells what they
imported.
"""

import json
import subprocess
import sys

from helpers import problem_path

LHS = problem_path("sweeps/rpv_lhs_small.toml")

_RUN = """
import contextlib, io, json, sys
from recopt.cli import main
runs = []
for argv in json.loads(sys.argv[1]):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    runs.append((code, out.getvalue(), err.getvalue()))
print(json.dumps({"runs": runs, "scipy.stats": "scipy.stats" in sys.modules}))
"""


def test_bad_outputs_and_options_of_an_lhs_sweep_are_refused_before_sampling(tmp_path):
    commands = [
        ["batch", str(LHS), "--out", str(tmp_path / "missing" / "cases.csv")],
        ["batch", str(LHS), "--parquet", str(tmp_path / "cases.csv")],
        ["batch", str(LHS), "--out", str(LHS)],  # the sweep file itself
        ["batch", str(LHS), "--stages", "0"],
    ]
    done = subprocess.run([sys.executable, "-c", _RUN, json.dumps(commands)],
                          capture_output=True, text=True, timeout=60, check=True)
    result = json.loads(done.stdout)
    flags = ["--out", "--parquet", "--out", "--stages"]
    for (code, out, err), flag in zip(result["runs"], flags, strict=True):
        lines = err.strip().splitlines()
        assert code == 2 and out == "", (code, out, err)
        assert len(lines) == 1 and lines[0].startswith(f"recopt: error: {flag} = "), lines
    assert not result["scipy.stats"], "scipy.stats was imported before the refusals"
    assert not any(tmp_path.iterdir()), list(tmp_path.iterdir())


def test_an_lhs_sweep_with_good_outputs_still_draws_its_sample(tmp_path):
    # the checks moved before the sampling, not in its place: the table holds the sample
    # that load_sweep draws for the same file (5 cases, so that the run is cheap)
    import csv

    from helpers import cli
    from recopt.batch import load_sweep

    sweep = tmp_path / "lhs.toml"
    sweep.write_text(f"[base]\nfile = {str(problem_path('rpv_class1'))!r}\n[sweep]\n"
                     'method = "lhs"\nsamples = 5\nseed = 3\n'
                     '"deployment.weight" = { low = 4000.0, high = 6000.0 }\n')
    out = tmp_path / "lhs.csv"
    done = cli("batch", sweep, "--out", out, "--no-progress", "--workers", "0")
    assert done.returncode == 0, done.stderr
    rows = list(csv.DictReader(out.open()))
    expected = load_sweep(sweep).sample[:, 0].tolist()
    assert [float(r["deployment.weight"]) for r in rows] == expected, (rows, expected)
