"""The simulated flight's time history (--json, --csv) and its stop at the ground."""

import csv
import json
import warnings

import numpy as np
import pytest

from helpers import problem, problem_path
from recopt.cli import main
from recopt.procedure import design
from recopt.simulator import HISTORY_COLUMNS, simulate


@pytest.fixture(scope="module")
def low_g():
    # the report's low-g design (N = 6) loses 24,815 ft from ALT_0 = 20,000 ft
    return design(problem("low_g"))


def _quiet(*args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return simulate(*args, **kwargs)


def test_flight_stops_at_the_ground(low_g):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = simulate(low_g)
    assert any("reaches the ground" in str(w.message) for w in caught)
    free = _quiet(low_g, ground=None)
    assert free.success and free.final_altitude < 0  # the closed form's flight goes on
    last = r.stages[-1]
    assert not r.success and last.end_trigger == "ground"
    assert last.altitude_end == 0.0 and r.altitude[-1] == 0.0
    assert r.altitude.min() >= 0.0
    assert len(r.stages) < low_g.operating_stages
    assert any("reaches the ground" in w for w in r.warnings)
    # the event lies between the samples where the free flight crosses the ground, and
    # the two flights are the same up to it (same equations, same start)
    k = int(np.nonzero(free.altitude <= 0.0)[0][0])
    assert free.time[k - 1] <= last.t_end <= free.time[k]
    same = free.time <= last.t_end
    np.testing.assert_allclose(np.interp(free.time[same], r.time, r.altitude),
                               free.altitude[same], atol=1e-3)


def test_ground_above_sea_level(low_g):
    r = _quiet(low_g, ground=10000.0)
    assert r.stages[-1].end_trigger == "ground" and r.final_altitude == 10000.0
    # stage 1 ends 9,024 ft below ALT_0 = 20,000 ft (closed form z_1), above this ground
    assert [s.end_trigger for s in r.stages] == ["cutter", "ground"]


def test_history_columns_in_both_systems(low_g):
    r = _quiet(low_g)
    rep, si = r.history("report"), r.history("si")
    assert list(rep) == list(HISTORY_COLUMNS)
    assert len({len(v) for v in rep.values()}) == 1
    assert rep["t"] == si["t"] and rep["stage"] == si["stage"] and rep["Mach"] == si["Mach"]
    np.testing.assert_allclose(si["altitude"], np.array(rep["altitude"]) * 0.3048, rtol=1e-15)
    np.testing.assert_allclose(si["load"], np.array(rep["load"]) * 4.4482216152605, rtol=1e-15)
    assert rep["stage"][0] == 1 and rep["stage"][-1] == len(r.stages)
    # load = q (drag area): the history is one consistent set of samples
    np.testing.assert_allclose(rep["load"], np.array(rep["q"]) * np.array(rep["drag_area"]),
                               rtol=1e-12)


def test_cli_json_history_and_csv(tmp_path, capsys):
    path = tmp_path / "flight.csv"
    code = main(["simulate", str(problem_path("low_g")), "--json", "--units", "si",
                 "--csv", str(path)])
    out = json.loads(capsys.readouterr().out)
    assert code == 1  # q_F not reached before the ground
    assert out["stages"][-1]["end_trigger"] == "ground"
    assert any("reaches the ground (altitude 0 m)" in w for w in out["warnings"])
    h = out["history"]
    assert out["history_units"]["altitude"] == "m" and out["history_units"]["q"] == "Pa"
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["t [s]", "x [m]", "altitude [m]", "V [m/s]", "gamma [deg]", "q [Pa]",
                       "drag_area [m^2]", "load [N]", "Mach", "stage"]
    assert len(rows) - 1 == len(h["t"])
    assert float(rows[-1][2]) == 0.0
    assert float(rows[1][5]) == pytest.approx(h["q"][0], rel=1e-9)


def test_cli_ground_none_flies_on(tmp_path, capsys):
    code = main(["simulate", str(problem_path("low_g")), "--json", "--ground", "none"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["final"]["altitude"] < 0


@pytest.mark.parametrize("bad", [["--ground", "high"], ["--ground", "3 s"],
                                 ["--csv", "flight.txt"]])
def test_cli_bad_ground_or_csv(bad, capsys):
    code = main(["simulate", str(problem_path("rpv_class1")), *bad])
    cap = capsys.readouterr()
    assert code == 2 and cap.out == "" and bad[0] in cap.err
