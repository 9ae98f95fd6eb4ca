"""``recopt batch --units si``: the name made of a case's label is made of its SI label.

A base problem without a [problem] name names each case after its source, the case's label
(recopt.problem.source_name: the whole label; a column of cases designed at once shortens
it as a label, recopt.util.labels.shorten). The SI
table converted the label but kept the name made of the report's numbers: a swept
"3 km" was deployment.altitude=3000 in the case column and deployment.altitude=9842 (from
9842.52 ft) in the name column.
"""

from __future__ import annotations

import csv

from helpers import cli, problem_path
from recopt.util.labels import shorten

# exact factors of recopt.units, by definition of the units: 1 ft = 0.3048 m,
# 1 lbf = 4.4482216152605 N
FT, LBF = 0.3048, 4.4482216152605


def _rows(tmp_path, problem, sweep, units):
    path = tmp_path / "sweep.toml"
    path.write_text(f'[base]\nfile = "{problem_path(problem).as_posix()}"\n'
                    f'drop = ["problem"]\n[sweep]\n{sweep}')
    out = tmp_path / f"{units}.csv"
    run = cli("batch", path, "--units", units, "--out", out, "--workers", "0", "--no-progress")
    assert run.returncode == 0, run.stderr
    return list(csv.DictReader(out.read_text().splitlines()))


def test_a_name_made_of_a_label_is_in_si(tmp_path):
    # the RPV's designer's choices: each case designed on its own (problem_from_dict's name)
    sweep = '"deployment.altitude" = ["3 km", 9000.0]\n'
    report = _rows(tmp_path, "rpv_class1", sweep, "report")
    si = _rows(tmp_path, "rpv_class1", sweep, "si")
    # 3 km = 9842.52 ft; 9000 ft = 2743.2 m
    assert [r["case"] for r in report] == ["deployment.altitude=9842.52",
                                           "deployment.altitude=9000"]
    assert [r["name"] for r in report] == [r["case"] for r in report]
    assert [r["case"] for r in si] == ["deployment.altitude=3000", "deployment.altitude=2743.2"]
    assert [r["name"] for r in si] == [r["case"] for r in si]


def test_a_shortened_name_of_a_column_of_cases_is_in_si(tmp_path):
    # low_g's default procedure: the cases are designed as columns, and a name longer than
    # a label's 80 characters is shortened
    sweep = ('"deployment.altitude" = [20000.5]\n"deployment.weight" = [6000.5]\n'
             '"limits.design_limit_load" = [16800.5]\n')
    report = _rows(tmp_path, "low_g", sweep, "report")
    si = _rows(tmp_path, "low_g", sweep, "si")
    assert report[0]["name"] == shorten(report[0]["case"]) != report[0]["case"]
    label = (f"deployment.altitude={20000.5 * FT:g}, deployment.weight={6000.5 * LBF:g}, "
             f"limits.design_limit_load={16800.5 * LBF:g}")
    assert si[0]["case"] == label
    assert si[0]["name"] == shorten(label)
    assert "20000.5" not in si[0]["name"] and "6000.5" not in si[0]["name"], si[0]["name"]


def test_a_name_from_the_problem_file_is_kept(tmp_path):
    path = tmp_path / "sweep.toml"
    path.write_text(f'[base]\nfile = "{problem_path("rpv_class1").as_posix()}"\n'
                    '[sweep]\n"deployment.altitude" = [9000.5]\n')
    out = tmp_path / "si.csv"
    run = cli("batch", path, "--units", "si", "--out", out, "--workers", "0", "--no-progress")
    assert run.returncode == 0, run.stderr
    rows = list(csv.DictReader(out.read_text().splitlines()))
    assert rows[0]["name"] == "RPV Class I (Sec. IV.A)"  # problems/rpv_class1.toml's name
