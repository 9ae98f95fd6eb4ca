"""``recopt batch --units si``: the case labels and the swept lists in SI.

The label of a sweep case (``table.key=value, ...``) gave its numbers in the report's units
in an SI table, beside the swept column in SI, and a swept list of drag areas, or an
[inflation] quantity, stayed in ft^2 or ft under a header without a unit.
"""

from __future__ import annotations

import csv
import json

import pytest

from helpers import cli, problem_path
from recopt.batch.parts import _si_labels

# exact factors of recopt.units (1 lbf = 4.4482216152605 N, 1 ft = 0.3048 m, 1 slug =
# 14.593902937206364 kg): the SI numbers below are the report's times these
LBF, FT = 4.4482216152605, 0.3048
SLUG_FT3 = 14.593902937206364 / FT**3


def _rows(tmp_path, sweep_text, units="si"):
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(sweep_text)
    out = tmp_path / "table.csv"
    run = cli("batch", sweep, "--units", units, "--out", out, "--workers", "0",
              "--no-progress")
    assert run.returncode == 0, run.stderr  # a batch of rows, feasible or not
    return list(csv.DictReader(out.read_text().splitlines()))


def _base(name="rpv_class1_affdl.toml"):
    return f'[base]\nfile = "{problem_path(name).as_posix()}"\n'


def test_labels_give_the_swept_numbers_in_si(tmp_path):
    rows = _rows(tmp_path, _base() + '[sweep]\n"deployment.weight" = [4500, "20 kN"]\n'
                 '"atmosphere.density" = ["mean", 0.002]\n')
    labels = [r["case"] for r in rows]
    assert labels == [
        f"deployment.weight={4500 * LBF:g}, atmosphere.density='mean'",
        f"deployment.weight={4500 * LBF:g}, atmosphere.density={0.002 * SLUG_FT3:g}",
        "deployment.weight=20000, atmosphere.density='mean'",
        f"deployment.weight=20000, atmosphere.density={0.002 * SLUG_FT3:g}",
    ]
    assert float(rows[1]["deployment.weight [N]"]) == pytest.approx(4500 * LBF, rel=1e-12)


def test_report_unit_labels_are_as_before(tmp_path):
    rows = _rows(tmp_path, _base() + '[sweep]\n"deployment.weight" = [4500, "20 kN"]\n',
                 units="report")
    # 20 kN / 4.4482216152605 N/lbf = 4496.18 lbf (%g)
    assert [r["case"] for r in rows] == ["deployment.weight=4500", "deployment.weight=4496.18"]


def test_a_swept_list_of_drag_areas_is_converted_and_labelled(tmp_path):
    rows = _rows(tmp_path, _base() + '[sweep]\n'
                 '"design.drag_areas" = [[26.9, 59.1, 100.0], [28.0, 60.0, 100.0]]\n')
    areas = json.loads(rows[0]["design.drag_areas [m^2]"])
    assert areas == pytest.approx([26.9 * FT**2, 59.1 * FT**2, 100.0 * FT**2], rel=1e-12)
    shown = ", ".join(f"{a * FT**2:g}" for a in (26.9, 59.1, 100.0))
    assert rows[0]["case"] == f"design.drag_areas=[{shown}]"


def test_an_inflation_quantity_is_converted(tmp_path):
    rows = _rows(tmp_path, _base("rpv_class1.toml")
                 + '[base.inflation]\nfill_constant = 8.0\n'
                 '[sweep]\n"inflation.nominal_diameter" = [15.3, 16.0]\n'
                 '"inflation.fill_constant" = [8.0]\n')
    assert float(rows[0]["inflation.nominal_diameter [m]"]) == pytest.approx(15.3 * FT, 1e-12)
    # the fill constant n has no unit: its column and its label piece stay as they were
    assert float(rows[0]["inflation.fill_constant"]) == 8.0
    assert rows[0]["case"] == f"inflation.nominal_diameter={15.3 * FT:g}, inflation.fill_constant=8"


def test_a_label_not_made_of_the_swept_pieces_is_kept():
    import pyarrow as pa

    column = pa.array([2.0, 3.0])
    swept = [("deployment.weight", "force", column)]
    # a folder case's label is its file; a label whose pieces are not the swept keys in
    # order is left as it is rather than guessed at
    assert _si_labels(["a/b.toml", "deployment.altitude=1"], swept) == \
        ["a/b.toml", "deployment.altitude=1"]
    assert _si_labels(["deployment.weight=0.449", None], swept) == \
        ["deployment.weight=2", None]
