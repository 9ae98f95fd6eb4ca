"""Strings with units inside a swept list are read as the key's quantities.

A swept "deployment.altitude" = ["3 km"] is read into feet when the sweep is loaded, so
its column holds numbers (converted by --units si with the others); a swept list of
"design.drag_areas" lists or of [inflation] nominal_diameter lists kept the user's text
("9.290304 m^2") in its column and case label.
"""

from __future__ import annotations

import csv
import json

import pytest

from helpers import cli, problem_path

# exact factors of recopt.units, by definition of the units: 1 ft = 0.3048 m
FT = 0.3048
FT2 = FT * FT


def _rows(tmp_path, sweep, units):
    path = tmp_path / "sweep.toml"
    path.write_text(f'[base]\nfile = "{problem_path("rpv_class1").as_posix()}"\n'
                    f"[sweep]\n{sweep}")
    out = tmp_path / f"{units}.csv"
    run = cli("batch", path, "--units", units, "--out", out, "--workers", "0",
              "--no-progress")
    assert run.returncode == 0, run.stderr
    return list(csv.DictReader(out.read_text().splitlines()))


# an SI table's column names carry their unit (recopt.batch.parts.si_table)
@pytest.mark.parametrize("units, scale, column", [
    ("report", 1.0, "design.drag_areas"), ("si", FT2, "design.drag_areas [m^2]")])
def test_a_swept_list_of_drag_areas_reads_its_units(tmp_path, units, scale, column):
    # the RPV's stage areas (problems/rpv_class1.toml), the last one given in m^2:
    # 9.290304 m^2 = 100 ft^2 exactly, so the numbers agree to rounding (1e-12)
    (row,) = _rows(tmp_path, '"design.drag_areas" = [[28.9444, 53.8, "9.290304 m^2"]]\n',
                   units)
    areas = json.loads(row[column])
    expected = [a * scale for a in (28.9444, 53.8, 100.0)]
    assert areas == pytest.approx(expected, rel=1e-12), \
        f"expected the swept areas {expected} ({units}), got {row[column]}"
    assert "m^2" not in row["case"], row["case"]


@pytest.mark.parametrize("units, scale, column", [
    ("report", 1.0, "inflation.nominal_diameter"), ("si", FT, "inflation.nominal_diameter [m]")])
def test_a_swept_list_of_nominal_diameters_reads_its_units(tmp_path, units, scale, column):
    # 4.6 m = 4.6 / 0.3048 ft, by the foot's definition
    (row,) = _rows(tmp_path, '"inflation.nominal_diameter" = [["4.6 m"]]\n', units)
    (diameter,) = json.loads(row[column])
    expected = 4.6 / FT * scale
    assert diameter == pytest.approx(expected, rel=1e-12), \
        f"expected D0 {expected} ({units}), got {row[column]}"
    assert " m" not in row["case"], row["case"]


def test_a_bad_string_in_a_swept_list_is_the_sweep_files_error(tmp_path):
    path = tmp_path / "sweep.toml"
    path.write_text(f'[base]\nfile = "{problem_path("rpv_class1").as_posix()}"\n'
                    '[sweep]\n"design.drag_areas" = [[28.9444, 53.8, "100 s"]]\n')
    run = cli("batch", path, "--out", tmp_path / "x.csv", "--workers", "0", "--no-progress")
    assert run.returncode == 2 and run.stdout == "", (run.returncode, run.stdout)
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and "[sweep] design.drag_areas" in lines[0] and "'100 s'" in \
        lines[0], lines
