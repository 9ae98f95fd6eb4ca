"""What --units si prints, found by following docs/tutorial.md (an SI problem) as written.

The tutorial says "--units si makes every number SI, the sentences included". Each case
here printed a number in the report's units beside SI ones.
"""

from __future__ import annotations

import json
import re

import pytest

from helpers import PROBLEMS, cli
from recopt.units import convert

PAYLOAD = "docs/examples/payload_si.toml"
REPORT_UNITS = re.compile(r"\b(psf|lbf|ft)\b")


def test_duality_gap_sentence_is_in_the_output_units():
    # the tutorial's envelope question: the certificate's sentence gave the value and the
    # bound as bare numbers in psf ("value 2466.871957, bound 2466.872067") among Pa
    si = cli("optimize", PAYLOAD, "--objective", "q0", "--units", "si")
    report = cli("optimize", PAYLOAD, "--objective", "q0")
    assert si.returncode == report.returncode == 0
    line = next(x for x in si.stdout.splitlines() if "duality gap" in x)
    assert " Pa, bound " in line and not REPORT_UNITS.search(line), line
    line = next(x for x in report.stdout.splitlines() if "duality gap" in x)
    assert " psf, bound " in line, line


def test_check_bound_is_converted_with_the_value():
    # the JSON check had "value" in Pa and "bound" still in psf
    out = json.loads(cli("optimize", PAYLOAD, "--objective", "q0", "--units", "si",
                         "--json").stdout)
    report = json.loads(cli("optimize", PAYLOAD, "--objective", "q0", "--json").stdout)
    check, check_report = out["check"], report["check"]
    assert check["name"] == "kkt"
    for key in ("value", "bound"):
        # the same solve in two unit systems: only the conversion differs (1 ulp-level)
        expected = float(convert(check_report[key], "pressure", "si"))
        assert abs(check[key] - expected) <= 1e-12 * expected, (key, check[key], expected)
    # certified means the bound lies within the certificate's 1e-6 of the value
    assert abs(check["bound"] - check["value"]) <= 1e-6 * check["value"]


@pytest.mark.slow  # a trajectory optimization, its re-flight and the closed form's diagnosis
def test_trajectory_optimizer_sentences_follow_the_units():
    # low g on the trajectory: infeasible, with the re-flight's verdict and the closed
    # form's diagnosis; both were printed in ft and psf under --units si
    run = cli("optimize", "problems/low_g.toml", "--model", "trajectory", "--objective",
              "altitude", "--units", "si", "--json")
    out = json.loads(run.stdout)
    assert run.returncode == 1 and out["status"] == "infeasible"
    texts = [out["message"], *out["diagnosis"]]
    assert any(t.startswith("closed form: ") for t in texts), texts
    assert not [t for t in texts if REPORT_UNITS.search(t)], texts
    assert " m against " in out["message"], out["message"]


def test_tutorial_grid_in_si_with_its_listed_quantities(tmp_path):
    # docs/tutorial.md's grid lists "deployment.weight" = ["2.0 kN", "2.45 kN", "3.0 kN"]:
    # with --units si the batch stopped with an internal error (the column of strings was
    # read as JSON lists to convert); the listed strings are now read as quantities
    import csv

    run = cli("batch", "docs/examples/payload_grid.toml", "--units", "si", "--workers", "0",
              "--no-progress", "--out", tmp_path / "g.csv", "--parquet", tmp_path / "g.parquet")
    assert run.returncode == 0, run.stderr
    rows = list(csv.DictReader(open(tmp_path / "g.csv")))
    weights = sorted({float(r["deployment.weight [N]"]) for r in rows})
    # the file's 2.0, 2.45 and 3.0 kN, back from lbf: equal to rounding (1e-12 relative)
    for got, given in zip(weights, (2000.0, 2450.0, 3000.0), strict=True):
        assert abs(got - given) <= 1e-12 * given, (got, given)
    assert {r["status"] for r in rows} == {"feasible"}


def test_swept_words_and_numbers_in_si(tmp_path):
    # a swept key that lists a word and a number ("mean" and a density) is a column of
    # text; with --units si it was read as JSON lists to convert (an internal error). Its
    # numbers are now converted and its words kept.
    import csv

    sweep = tmp_path / "mixed.toml"
    sweep.write_text(f'[base]\nfile = "{PROBLEMS / "rpv_class1.toml"}"\n'
                     'drop = ["design", "parachute.final_drag_area"]\n'
                     '[sweep]\n"atmosphere.density" = ["mean", 0.002]\n')
    run = cli("batch", sweep, "--units", "si", "--workers", "0", "--no-progress",
              "--out", tmp_path / "m.csv")
    assert run.returncode == 0, run.stderr
    rows = list(csv.DictReader(open(tmp_path / "m.csv")))
    given = [r["atmosphere.density [kg/m^3]"] for r in rows]
    assert given[0] == "mean"
    # 0.002 slug/ft^3 in kg/m^3, by recopt.units.convert: equal to rounding
    expected = float(convert(0.002, "density", "si"))
    assert abs(float(given[1]) - expected) <= 1e-12 * expected, given
    # the density the case ran with, in the table's own column, agrees with it
    assert abs(float(rows[1]["density [kg/m^3]"]) - expected) <= 1e-12 * expected
