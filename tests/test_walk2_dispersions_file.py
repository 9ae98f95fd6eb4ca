"""A ``--dispersions`` file is read as a problem file is: bounded, UTF-8 with an optional
byte-order mark, TOML; anything else is one line of bad input.

Bytes that were not UTF-8 were an internal error (exit 3, a UnicodeDecodeError), and a
file saved as "UTF-8 with BOM" (which problem files accept) was "not valid TOML".
"""

from __future__ import annotations

from helpers import cli, problem_path

RPV = problem_path("rpv_class1.toml")
GENERIC = problem_path("dispersions/generic.toml")


def test_bytes_that_are_not_utf8_are_bad_input(tmp_path):
    bad = tmp_path / "d.toml"
    bad.write_bytes(b"\xff\xfe[dispersions]\n")
    run = cli("optimize", RPV, "--robust", "0.9", "--dispersions", bad)
    lines = run.stderr.strip().splitlines()
    assert run.returncode == 2 and run.stdout == "" and len(lines) == 1, run.stderr
    assert "--dispersions" in lines[0] and str(bad) in lines[0] and "UTF-8" in lines[0]


def test_a_byte_order_mark_reads(tmp_path):
    from recopt.cli.montecarlo import load_dispersions_file

    marked = tmp_path / "d.toml"
    marked.write_bytes(b"\xef\xbb\xbf" + GENERIC.read_bytes())
    assert load_dispersions_file(marked) == load_dispersions_file(GENERIC)
