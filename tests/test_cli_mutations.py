"""Mutated problem files through every subcommand: an answer (exit 0/1) or one line (exit 2).

Each example takes a bundled problem file and mutates it byte-wise (bytes replaced,
inserted, deleted, lines duplicated or swapped, the file cut short) or key-wise (a key
removed, renamed, moved to another table, or set to a value from a pool of hostile ones:
non-finite and huge numbers, unit strings outside the grammar, wrong types, deep lists),
then runs it through ``main()`` in this process. Exit 2 must be exactly one stderr line
naming a key, with nothing on stdout; no call may raise, print a traceback or exit 3, and
none may hang (an alarm turns a hang into a failure). ``RECOPT_MUTATIONS=N`` raises the
number of examples per subcommand; ``RECOPT_MUTATION_REPORT=FILE`` appends the outcome
counts to FILE.
"""

from __future__ import annotations

import contextlib
import copy
import io
import math
import os
import re
import signal
import subprocess
import sys
import tomllib
from collections import Counter

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from helpers import bundled_problems, examples, problem_path
from recopt.cli import main
from recopt.problem import SCHEMA

BASES = {p.name: p.read_bytes() for p in bundled_problems()}
SCALE = int(os.environ.get("RECOPT_MUTATIONS", "0"))
HANG_SECONDS = 120  # a hang guard, not a speed target: answers need well under a second
#: what an exit-2 line must name: a problem-file key or table, the file, or an option
KEY = re.compile(r"\[[a-z_]+\]( [a-z_]+)?|\(file\)|--[a-z-]+")
COUNTS: dict[str, Counter] = {"batch rows": Counter()}

HOSTILE = [
    math.nan, math.inf, -math.inf, 0, -1, 0.0, -0.0, 1e308, 1e-308, 10**400, 2**63, True,
    "", " ", "(", ")", "10**10**10 lbf", "9**9**9 ft", "\u00b5", "\U0001d523t", "1 lbf", "3000 m",
    "35.8 kPa", "1 ft**100", "1 ((((ft))))", "nan psf", "1e400 psf", "mean", "final", "load",
    "dar", "given", "alpha", "x" * 5000, "\x00", [], [[]], [1, 2, 3], [0.5, math.nan],
    [1.0] * 60, [[[[1]]]], {"a": 1},
]
VALUES = st.one_of(
    # a copy: a mutation may set a key inside a drawn table value, which must not change
    # the list above (a table that holds itself is not a file)
    st.sampled_from(HOSTILE).map(copy.deepcopy),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(10**30), 10**30),
    st.text(max_size=12),
    st.lists(st.floats(-2.0, 50.0), min_size=1, max_size=6),
)


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if v != v else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return '"' + "".join(c if c.isprintable() and c not in '"\\' else f"\\u{ord(c):04x}"
                             for c in v) + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return "{" + ", ".join(f'"{k}" = {_toml_value(x)}' for k, x in v.items()) + "}"


def _toml(data: dict) -> bytes:
    lines = []
    for table, content in data.items():
        if isinstance(content, dict):
            lines.append(f'["{table}"]')
            lines += [f'"{k}" = {_toml_value(v)}' for k, v in content.items()]
        else:
            lines.insert(0, f'"{table}" = {_toml_value(content)}')
    return "\n".join(lines).encode("utf-8")


@st.composite
def key_mutation(draw, data: dict):
    data = {t: dict(c) if isinstance(c, dict) else c for t, c in data.items()}
    tables = sorted(data)
    for _ in range(draw(st.integers(1, 3))):
        table = draw(st.sampled_from(tables))
        keys = sorted(data[table]) if isinstance(data[table], dict) else []
        op = draw(st.sampled_from(["set", "set", "set", "delete", "rename", "move", "table"]))
        if op == "table" or not keys:
            data[draw(st.sampled_from(tables + ["extra"]))] = draw(VALUES)
            continue
        key = draw(st.sampled_from(keys))
        if op == "set":
            data[table][key] = draw(VALUES)
        elif op == "delete":
            del data[table][key]
        elif op == "rename":
            data[table][key + draw(st.sampled_from(["_x", "s", ""]))] = data[table].pop(key)
        else:
            other = draw(st.sampled_from(tables))
            if isinstance(data[other], dict):
                data[other][key] = data[table].pop(key)
    return _toml(data)


@st.composite
def byte_mutation(draw, raw: bytes):
    raw = bytearray(raw)
    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(["replace", "insert", "delete", "duplicate", "swap", "cut"]))
        at = draw(st.integers(0, len(raw)))
        if op == "replace" and at < len(raw):
            raw[at] = draw(st.sampled_from(b'[]{}="\'.,#\n\\ 0-e\xff\xc3\x80'))
        elif op == "insert":
            raw[at:at] = draw(st.sampled_from([b"[", b"]", b'"', b"=", b"\n", b"\xff\xfe",
                                               b"nan", b"1" * 400, b"[" * 5000, b"\n[x]\n",
                                               b" ft**9", b"e999", b"\x00"]))
        elif op == "delete":
            del raw[at:at + draw(st.integers(1, 40))]
        elif op in ("duplicate", "swap"):
            lines = bytes(raw).split(b"\n")
            i, j = draw(st.integers(0, len(lines) - 1)), draw(st.integers(0, len(lines) - 1))
            if op == "duplicate":
                lines.insert(j, lines[i])
            else:
                lines[i], lines[j] = lines[j], lines[i]
            raw = bytearray(b"\n".join(lines))
        elif op == "cut":
            raw = raw[:at]
    return bytes(raw)


@st.composite
def mutated_file(draw):
    raw = BASES[draw(st.sampled_from(sorted(BASES)))]
    if draw(st.booleans()):
        return draw(byte_mutation(raw))
    return draw(key_mutation(tomllib.loads(raw.decode("utf-8"))))


class Hang(BaseException):
    """Raised by the alarm: a call did not return (main() catches only Exception)."""


def _alarm(signum, frame):
    raise Hang(f"no answer within {HANG_SECONDS} s")


def run_cli(argv):
    """(exit code, stdout, stderr) of ``main(argv)`` in this process, bounded by an alarm."""
    out, err = io.StringIO(), io.StringIO()
    previous = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(HANG_SECONDS)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main(argv)
            except SystemExit as exc:  # argparse
                code = exc.code
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    return code, out.getvalue(), err.getvalue()


def check(name, code, out, err):
    COUNTS.setdefault(name, Counter())[f"exit {code}"] += 1
    assert "Traceback" not in err and "Traceback" not in out
    assert code in (0, 1, 2), f"exit {code}: {err}"
    if code == 2:
        assert out == "", out[:200]
        assert err.count("\n") == 1 and err.endswith("\n"), err
        assert err.startswith("recopt: error:") and KEY.search(err), err


def _examples(n):
    return max(examples(n), SCALE)


SETTINGS = dict(deadline=None,  # derandomized in CI by the conftest profile
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                       HealthCheck.function_scoped_fixture])


@pytest.fixture(scope="module", autouse=True)
def report_counts():
    yield
    if os.environ.get("RECOPT_MUTATION_REPORT"):
        with open(os.environ["RECOPT_MUTATION_REPORT"], "a") as fh:
            for name, counter in sorted(COUNTS.items()):
                outcomes = ", ".join(f"{k}: {v}" for k, v in sorted(counter.items()))
                fh.write(f"{name}: {sum(counter.values())} runs ({outcomes})\n")


def _write(tmp_path_factory, raw):
    path = tmp_path_factory.mktemp("mut") / "case.toml"
    path.write_bytes(raw)
    return str(path)


COMMANDS = {
    "design": (["design"], 60, True),
    "design --json": (["design", "--json"], 20, False),
    "design --stages all": (["design", "--stages", "all"], 20, True),
    "optimize": (["optimize", "--no-check"], 30, True),
    "simulate": (["simulate"], 30, True),
    "envelope": (["envelope", "--over", "altitude=4000:12000:2", "--no-optimal"], 20, True),
}


def _command_test(name):
    argv, n, slow = COMMANDS[name]

    @settings(max_examples=_examples(n), **SETTINGS)
    @given(raw=mutated_file())
    def test(tmp_path_factory, raw):
        path = _write(tmp_path_factory, raw)
        check(name, *run_cli([argv[0], path, *argv[1:]]))

    return pytest.mark.slow(test) if slow else test


test_design = _command_test("design")
test_design_json = _command_test("design --json")
test_design_stages_all = _command_test("design --stages all")
test_optimize = _command_test("optimize")
test_simulate = _command_test("simulate")
test_envelope = _command_test("envelope")


@pytest.mark.slow
@settings(max_examples=_examples(15), **SETTINGS)
@given(files=st.lists(mutated_file(), min_size=1, max_size=3))
def test_batch_of_a_folder(tmp_path_factory, files):
    folder = tmp_path_factory.mktemp("batch")
    for i, raw in enumerate(files):
        (folder / f"case{i}.toml").write_bytes(raw)
    out = folder / "results.csv"
    check("batch", *run_cli(["batch", str(folder), "--workers", "0", "--no-progress",
                             "--out", str(out)]))
    import pandas as pd

    rows = pd.read_csv(out)
    for status in rows.status:
        COUNTS["batch rows"][status] += 1
    # bad input is a bad_input row; an 'error' row would be an exception recopt did not expect
    errors = rows[rows.status == "error"]
    assert errors.empty, errors.reason.tolist()


SCHEMA_KEYS = sorted((t, k) for t, keys in SCHEMA.items() for k in keys)


@pytest.mark.slow
@settings(max_examples=_examples(40), **SETTINGS)
@given(where=st.one_of(st.sampled_from(SCHEMA_KEYS),
                       st.tuples(st.sampled_from(["deployment", "extra"]),
                                 st.sampled_from(["weight", "x"]))),
       value=VALUES)
def test_design_with_a_set_override(where, value):
    override = f"{where[0]}.{where[1]}={_toml_value(value)}"
    check("design --set", *run_cli(["design", str(problem_path("rpv_class1")),
                                    "--set", override]))


@pytest.mark.slow
@pytest.mark.parametrize("raw", [
    b"\xff\xfe[deployment]\n",
    b"a = " + b"[" * 100_000,
    BASES["rpv_class1.toml"].replace(b"weight = 4500.0", b'weight = "10**10**10 lbf"'),
    BASES["rpv_class1.toml"][:200],
])
def test_the_console_script_prints_no_traceback(tmp_path, raw):
    path = tmp_path / "case.toml"
    path.write_bytes(raw)
    r = subprocess.run([sys.executable, "-m", "recopt", "design", str(path)],
                       capture_output=True, text=True, timeout=HANG_SECONDS)
    check("design (subprocess)", r.returncode, r.stdout, r.stderr)


@pytest.mark.slow
@pytest.mark.parametrize("override", ["deployment.weight=5e-324", "atmosphere.density=1e300",
                                      "atmosphere.gravity=5e-324"])
def test_extreme_values_print_no_numpy_warning(override):
    # numpy's overflow and invalid-value warnings of intermediate numbers would be lines on
    # stderr beside the one-line error (the in-process runs route warnings elsewhere)
    r = subprocess.run([sys.executable, "-m", "recopt", "design",
                        str(problem_path("rpv_class1")), "--set", override,
                        "--set", 'parachute.shock_factor="computed"'],
                       capture_output=True, text=True, timeout=HANG_SECONDS)
    assert "Warning" not in r.stderr, r.stderr
    check("design (subprocess)", r.returncode, r.stdout, r.stderr)
