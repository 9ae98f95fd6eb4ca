"""[inflation] overinflation_time, a time, takes units as every time of a problem file does,
in the file, in a per-stage list and in a sweep's lists (read to numbers in the table)."""

import csv

import pytest

import recopt
from helpers import cli, problem_path, refused


def _with_inflation(tmp_path, line, name="p.toml"):
    path = tmp_path / name
    path.write_text(problem_path("rpv_class1").read_text() + f"\n[inflation]\n{line}\n")
    return path


@pytest.mark.parametrize("given, seconds", [
    ('["100 ms", "0.1 s", 0.2]', (0.1, 0.1, 0.2)),
    ('"0.25 s"', 0.25),
    ('{reefed = "50 ms", disreef = 0.3}', {"reefed": 0.05, "disreef": 0.3}),
])
def test_times_with_units_read_as_seconds(tmp_path, given, seconds):
    p = recopt.load_problem(_with_inflation(tmp_path, f"overinflation_time = {given}"))
    assert p.inflation.overinflation_time == pytest.approx(seconds, rel=1e-15)


def test_a_length_is_refused_naming_the_key(tmp_path):
    run = cli("design", _with_inflation(tmp_path, 'overinflation_time = ["3 ft"]'))
    refused(run, "[inflation] overinflation_time", "expected a time")


def test_sweep_lists_of_times_are_numbers_in_the_table(tmp_path):
    sweep = tmp_path / "s.toml"
    sweep.write_text(f'[base]\nfile = "{problem_path("rpv_class1")}"\n[sweep]\n'
                     'method = "grid"\n'
                     '"inflation.overinflation_time" = [["100 ms", "0.1 s", "0.2 s"], "250 ms"]\n')
    out = tmp_path / "rows.csv"
    assert cli("batch", sweep, "--out", out).returncode == 0
    column = [r["inflation.overinflation_time"] for r in csv.DictReader(out.open())]
    assert column == ["[0.1, 0.1, 0.2]", "0.25"]
