"""recopt design: table, JSON keys, --stages all, --units si, help, every bundled problem."""

import json

import pytest

from helpers import bundled_problems, cli, problem, problem_path
from recopt import design
from recopt.cli import main
from recopt.units import to_si

JSON_KEYS = {"q0", "density", "feasible", "violations", "total_time", "altitude_loss", "ideal",
             "stages"}
STAGE_KEYS = {"alpha", "drag_area", "q_start", "q_terminal", "q_disreef", "load", "dt", "t", "dz",
              "z"}


def test_design_prints_the_table_with_units():
    r = cli("design", str(problem_path("rpv_class1")))
    assert r.returncode == 1  # the report's design misses the altitude limit: an answer
    out = r.stdout
    for header in ("CDS [ft^2]", "q start [psf]", "load [lbf]", "dt [s]", "z [ft]"):
        assert header in out
    assert "29.09" in out and "53.94" in out and "100.00" in out
    assert "VIOLATED  altitude loss z_N" in out
    assert "ideal (N -> infinity" in out


def test_design_json_has_the_public_keys():
    r = cli("design", str(problem_path("crew_escape")), "--json")
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    assert JSON_KEYS <= set(data)
    assert set(data["ideal"]) >= {"time", "altitude_loss"}
    assert all(STAGE_KEYS <= set(s) for s in data["stages"])
    assert data["feasible"] is True and data["violations"] == []
    d = design(problem("crew_escape"))
    assert data["altitude_loss"] == pytest.approx(d.altitude_loss, rel=1e-12)
    assert data["stages"][1]["drag_area"] == pytest.approx(2 / 0.3, rel=1e-12)


@pytest.mark.slow
def test_units_si():
    rep = json.loads(cli("design", str(problem_path("crew_escape")), "--json").stdout)
    si = json.loads(cli("design", str(problem_path("crew_escape")), "--json", "--units",
                        "si").stdout)
    assert si["units"] == "si"
    # 1 psf = 47.880259 Pa, 1 ft = 0.3048 m (exact), 1 ft^2 = 0.09290304 m^2
    assert si["q0"] == pytest.approx(rep["q0"] * 47.880259, rel=1e-7)
    assert si["altitude_loss"] == pytest.approx(rep["altitude_loss"] * 0.3048, rel=1e-12)
    assert si["stages"][0]["drag_area"] == pytest.approx(rep["stages"][0]["drag_area"]
                                                         * 0.09290304, rel=1e-12)
    assert si["density"] == pytest.approx(to_si(rep["density"], "density"), rel=1e-12)
    text = cli("design", str(problem_path("crew_escape")), "--units", "si").stdout
    assert "CDS [m^2]" in text and "load [N]" in text


def test_stages_all_prints_the_low_g_table():
    r = cli("design", str(problem_path("low_g")), "--stages", "all")
    assert r.returncode == 0
    lines = r.stdout.splitlines()
    assert any(line.split()[:1] == ["inf"] for line in lines)
    assert "N_m (Eq. 30)" in r.stdout and "M (Eq. 33a)" in r.stdout
    data = json.loads(cli("design", str(problem_path("low_g")), "--stages", "all", "--json").stdout)
    assert [row["N"] for row in data["rows"]] == [4, 5, 6, 7, 8, 9, 10, None]


def test_stages_override():
    d = json.loads(cli("design", str(problem_path("low_g")), "--stages", "5", "--set",
                       "design.stages_per_parachute=[3, 2]", "--json").stdout)
    assert len(d["stages"]) == 5


def test_help_explains_options_with_units():
    r = cli("--help")
    assert r.returncode == 0 and "design" in r.stdout
    r = cli("design", "--help")
    assert r.returncode == 0
    for word in ("--stages", "--json", "--units", "--set", "psf", "[ft]"):
        assert word in r.stdout


@pytest.mark.parametrize("path", bundled_problems(), ids=lambda p: p.name)
def test_every_bundled_problem_designs(path, capsys):
    p = problem(path.name)
    d = design(p)
    assert d.operating_stages >= 1
    assert d.final_q <= p.final_q * (1 + 1e-9) or not d.feasible
    code = main(["design", str(path), "--json"])
    assert code == (0 if d.feasible else 1)
    assert json.loads(capsys.readouterr().out)["feasible"] == d.feasible


def test_python_api_dataframe():
    d = design(problem("rpv_class1"))
    df = d.table
    assert list(df.index) == [1, 2, 3]
    assert {"alpha", "drag_area", "q_start", "q_terminal", "q_disreef", "load", "dt", "t", "dz",
            "z"} <= set(df.columns)
    # the last stage is the file's existing canopy, final_drag_area = 100 ft^2 (Sec. IV.A)
    assert df.loc[3, "drag_area"] == pytest.approx(100.0, rel=1e-12)
    assert d.to_dict()["q0"] == pytest.approx(d.q0)
