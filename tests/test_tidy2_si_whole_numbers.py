"""``recopt batch --units si``: a swept key with a unit, gridded over whole numbers, in SI.

A grid of whole numbers ("deployment.altitude" = [9000, 10000]) is an integer column; si_table
converted only columns of floats and text, so the column kept its feet under a header in
metres, and the case labels their report numbers.
"""

from __future__ import annotations

import csv

import pytest

from helpers import cli, problem_path

# exact factors of recopt.units, by definition of the units: 1 ft = 0.3048 m,
# 1 lbf = 4.4482216152605 N
FT, LBF = 0.3048, 4.4482216152605


@pytest.mark.parametrize("table", ["csv", "parquet"])
def test_a_grid_of_whole_numbers_is_converted(tmp_path, table):
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(f'[base]\nfile = "{problem_path("rpv_class1_affdl.toml").as_posix()}"\n'
                     '[sweep]\n"deployment.altitude" = [9000, 10000]\n'
                     '"deployment.weight" = [4500]\n')
    out = tmp_path / f"table.{table}"
    flag = "--out" if table == "csv" else "--parquet"
    run = cli("batch", sweep, "--units", "si", flag, out, "--workers", "0", "--no-progress")
    assert run.returncode == 0, run.stderr
    if table == "csv":
        rows = list(csv.DictReader(out.read_text().splitlines()))
    else:
        import pyarrow.parquet as pq

        rows = pq.read_table(out).to_pylist()
    altitudes = [float(r["deployment.altitude [m]"]) for r in rows]
    assert altitudes == pytest.approx([9000 * FT, 10000 * FT], rel=1e-15), altitudes
    assert float(rows[0]["deployment.weight [N]"]) == pytest.approx(4500 * LBF, rel=1e-15)
    assert [r["case"] for r in rows] == [
        f"deployment.altitude={a * FT:g}, deployment.weight={4500 * LBF:g}" for a in (9000, 10000)]
    # the problem columns beside them were in SI already: the swept one now agrees
    assert float(rows[0]["deployment_altitude [m]"]) == pytest.approx(altitudes[0], rel=1e-15)
