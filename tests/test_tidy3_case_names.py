"""A case of a base problem without a [problem] name is named by its whole label.

Such a problem is named after its source (recopt.problem.source_name): a problem file's
stem, but a sweep's case label (``deployment.weight=4500``) is not a file name, and its
stem cut it at its last ".": the case was named ``deployment``, in report units and SI
alike, whether it was designed on its own or in a column of cases.
"""

from __future__ import annotations

import csv

import pytest

from helpers import cli, problem_path
from recopt.problem import source_name

# exact factor of recopt.units, by definition of the unit: 1 lbf = 4.4482216152605 N
LBF = 4.4482216152605


def _rows(tmp_path, args, units):
    out = tmp_path / f"{units}.csv"
    run = cli("batch", *args, "--units", units, "--out", out, "--workers", "0",
              "--no-progress")
    assert run.returncode == 0, run.stderr
    return list(csv.DictReader(out.read_text().splitlines()))


# rpv_class1 (the designer's alphas) designs each case on its own, low_g (the default
# procedure) its cases as a column (tests/test_tidy2_si_names.py)
@pytest.mark.parametrize("problem, weight", [("rpv_class1", 4500.0), ("low_g", 6000.0)])
@pytest.mark.parametrize("units", ["report", "si"])
def test_a_swept_case_is_named_by_its_whole_label(tmp_path, problem, weight, units):
    path = tmp_path / "sweep.toml"
    path.write_text(f'[base]\nfile = "{problem_path(problem).as_posix()}"\n'
                    f'drop = ["problem"]\n[sweep]\n"deployment.weight" = [{weight}]\n')
    (row,) = _rows(tmp_path, [path], units)
    shown = weight if units == "report" else weight * LBF
    label = f"deployment.weight={shown:g}"
    assert row["case"] == label, row["case"]
    assert row["name"] == label, f"expected the case named {label!r}, got {row['name']!r}"


def test_a_case_of_a_folder_is_named_by_its_file_stem(tmp_path):
    folder = tmp_path / "cases"
    folder.mkdir()
    text = problem_path("rpv_class1").read_text()
    # the file without its [problem] table (its name and description)
    head, _, rest = text.partition("[problem]")
    rest = rest[rest.index("\n["):]
    (folder / "rpv.v2.toml").write_text(head + rest)
    (row,) = _rows(tmp_path, [folder], "report")
    assert row["case"] == "rpv.v2.toml", row["case"]
    assert row["name"] == "rpv.v2", row["name"]


def test_source_name():
    assert source_name("problems/rpv_class1.toml") == "rpv_class1"
    assert source_name("deployment.weight=4500, limits.design_limit_load=1.68e+04") == \
        "deployment.weight=4500, limits.design_limit_load=1.68e+04"
    assert source_name(None) == source_name("") == "problem"
