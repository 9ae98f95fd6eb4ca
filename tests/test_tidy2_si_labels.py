"""``recopt batch --units si``: a text column's values are read once, for the column and the
labels alike.

si_table converts each text column of a swept key (JSON lists and tables of numbers, or
numbers and words) and labels the cases from the converted values; the labels no longer
parse the converted column's JSON a second time. A swept word with an apostrophe (shown
in its label in double quotes) went to that second parse as if it were JSON, an internal
error of the whole SI batch.
"""

from __future__ import annotations

import csv
import json

import pyarrow as pa

from helpers import cli, problem_path
from recopt.batch.parts import si_table

# exact factors of recopt.units, by definition of the units (1 lbf = 4.4482216152605 N,
# 1 ft = 0.3048 m, 1 slug = 14.593902937206364 kg): the SI numbers are the report's times these
LBF, FT = 4.4482216152605, 0.3048
SLUG_FT3 = 14.593902937206364 / FT**3


def test_a_text_column_is_parsed_once_per_value(monkeypatch):
    areas = ([26.9, 59.1, 100.0], [28.0, 60.0, 100.0])
    table = pa.table({
        "case": [f"deployment.weight={w:g}, design.drag_areas={a}"
                 for w, a in zip((4500.0, 5000.0), areas)],
        "deployment.weight": [4500.0, 5000.0],
        "design.drag_areas": [json.dumps(a) for a in areas],
    })
    parses = []
    loads = json.loads
    monkeypatch.setattr(json, "loads", lambda text, **kw: parses.append(text) or loads(text, **kw))
    out = si_table(table)
    assert parses == [json.dumps(a) for a in areas], parses  # once each, for the column
    for row, (w, a) in enumerate(zip((4500.0, 5000.0), areas)):
        shown = ", ".join(f"{x * FT**2:g}" for x in a)
        assert out.column("case")[row].as_py() == \
            f"deployment.weight={w * LBF:g}, design.drag_areas=[{shown}]"


def test_a_swept_word_with_an_apostrophe_keeps_the_si_batch_going(tmp_path):
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(f'[base]\nfile = "{problem_path("rpv_class1_affdl.toml").as_posix()}"\n'
                     '[sweep]\n"atmosphere.density" = ["mean", 0.002, "it\'s"]\n')
    out = tmp_path / "table.csv"
    run = cli("batch", sweep, "--units", "si", "--out", out, "--workers", "0", "--no-progress")
    assert run.returncode == 0, run.stderr
    rows = list(csv.DictReader(out.read_text().splitlines()))
    assert [r["case"] for r in rows] == [
        "atmosphere.density='mean'", f"atmosphere.density={0.002 * SLUG_FT3:g}",
        "atmosphere.density=\"it's\""]
    # the word makes its own case bad input, as in report units; the other two run
    assert [r["status"] for r in rows][2] == "bad_input", rows[2]["status"]
