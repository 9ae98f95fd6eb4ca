"""A swept [inflation] quantity given as a string with units is read when the sweep is.

The [inflation] quantities take strings with units in a problem file (nominal_diameter = "4.6
m"), and a sweep read them for the other tables' keys only: a swept "4.6 m" stayed text in
the table's column, under "inflation.nominal_diameter [m]" in SI as a "15 ft" would, and a
random sweep's bound "4 m" was refused as not "a finite number or a quantity with units".
"""

from __future__ import annotations

import csv

import pytest

from helpers import cli, problem_path
from recopt.batch import load_sweep

FT = 0.3048  # m per ft, by definition (recopt.units)


def _sweep(tmp_path, text):
    path = tmp_path / "sweep.toml"
    path.write_text(f'[base]\nfile = "{problem_path("rpv_class1").as_posix()}"\n[sweep]\n{text}')
    return path


@pytest.mark.parametrize("units", ["report", "si"])
def test_a_swept_diameter_with_units_is_a_number(tmp_path, units):
    sweep = _sweep(tmp_path, '"inflation.nominal_diameter" = ["4.6 m"]\n')
    out = tmp_path / "table.csv"
    run = cli("batch", sweep, "--units", units, "--out", out, "--workers", "0", "--no-progress")
    assert run.returncode == 0, run.stderr
    rows = list(csv.DictReader(out.read_text().splitlines()))
    column = "inflation.nominal_diameter" + (" [m]" if units == "si" else "")
    values = [float(r[column]) for r in rows]
    factor = FT if units == "si" else 1.0
    assert values == pytest.approx([4.6 / FT * factor], rel=1e-15), values
    shown = f"{4.6 / FT * factor:g}"
    assert rows[0]["case"] == f"inflation.nominal_diameter={shown}", rows[0]["case"]


def test_a_bound_with_units_of_an_inflation_quantity(tmp_path):
    sweep = load_sweep(_sweep(tmp_path, 'method = "random"\nsamples = 4\n'
                              '"inflation.deployment_time" = { low = "100 ms", high = "0.2 s" }\n'))
    assert 0.1 <= sweep.sample.min() and sweep.sample.max() <= 0.2, sweep.sample


def test_a_swept_inflation_string_of_the_wrong_kind_is_refused(tmp_path):
    run = cli("batch", _sweep(tmp_path, '"inflation.nominal_diameter" = ["3 kg"]\n'),
              "--out", tmp_path / "table.csv", "--workers", "0", "--no-progress")
    lines = run.stderr.strip().splitlines()
    assert run.returncode == 2 and run.stdout == "", (run.returncode, run.stdout)
    assert len(lines) == 1 and "[sweep] inflation.nominal_diameter = ['3 kg']" in lines[0], lines
    assert "expected a length" in lines[0], lines
    assert not (tmp_path / "table.csv").exists()
