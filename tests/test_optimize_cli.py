"""Tests of ``recopt optimize``: exit codes, JSON keys, readable answers."""

from __future__ import annotations

import json

import pytest

from helpers import problem_path
from recopt.cli import main


def _run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_json_has_the_design_keys_plus_optimizer_keys(capsys):
    code, design_out, _ = _run(capsys, "design", str(problem_path("crew_escape")), "--json")
    design_keys = set(json.loads(design_out))
    code, out, _ = _run(capsys, "optimize", str(problem_path("crew_escape")), "--objective", "q0",
                        "--json")
    data = json.loads(out)
    assert code == 0
    assert design_keys <= set(data)
    for key in ("objective", "status", "baseline", "certified", "gain", "active",
                "multipliers", "ideal_ratio"):
        assert key in data
    assert {"total_time", "altitude_loss", "q0"} <= set(data["baseline"])
    assert data["objective"] == "q0" and data["status"] == "optimal"
    assert data["feasible"] is True


def test_si_units_convert_the_stage_table(capsys):
    _, rep, _ = _run(capsys, "optimize", str(problem_path("crew_escape")), "--json", "--no-check")
    _, si, _ = _run(capsys, "optimize", str(problem_path("crew_escape")), "--json", "--units", "si",
                    "--no-check")
    rep, si = json.loads(rep), json.loads(si)
    # 1 ft = 0.3048 m exactly (pint)
    assert si["altitude_loss"] == pytest.approx(rep["altitude_loss"] * 0.3048, rel=1e-12)
    assert si["baseline"]["altitude_loss"] == pytest.approx(
        rep["baseline"]["altitude_loss"] * 0.3048, rel=1e-12)


def test_rpv_envelope_question_answers_with_exit_0(capsys):
    # Sec. IV.A: the largest q0 meeting cutter time 12 s, z_N <= 7000 ft, q_F, DLL, DAR,
    # N <= 3 with the existing 100 ft^2 canopy; and the answer without it
    code, out, _ = _run(capsys, "optimize", str(problem_path("rpv_class1")), "--objective", "q0")
    assert code == 0
    assert "status: OPTIMAL" in out
    assert "without the existing final canopy" in out
    assert "certified global optimum: yes" in out
    assert "altitude loss z_N" in out  # the binding constraint, with its cost


def test_infeasible_problem_exit_1_with_diagnosis(capsys):
    # Sec. IV.A: both RPV classes need N = 4.33 > 3 stages
    code, out, _ = _run(capsys, "optimize", str(problem_path("rpv_both_classes")), "--no-check")
    assert code == 1
    assert "diagnosis and nearest feasible relaxations" in out
    assert "INFEASIBLE" in out


@pytest.mark.slow
def test_low_g_stages_auto_table(capsys):
    # Sec. IV.B: the table over N with the baseline and the N -> infinity row
    code, out, _ = _run(capsys, "optimize", str(problem_path("low_g")), "--stages", "auto",
                        "--set", "final.altitude=-10000")
    assert code == 0
    lines = out.splitlines()
    rows = [ln.split()[0] for ln in lines if ln.strip() and ln.split()[0].isdigit()]
    assert rows[:7] == [str(n) for n in range(4, 11)]
    assert any(ln.startswith("inf") for ln in lines)
    assert "optimal alphas" in out


def test_bad_input_exit_2(capsys):
    code, _, err = _run(capsys, "optimize", str(problem_path("low_g")), "--stages", "zero")
    assert code == 2 and "--stages" in err
    code, _, err = _run(capsys, "optimize", str(problem_path("low_g")), "--free", "alpha,mass")
    assert code == 2 and "--free" in err
    code, _, err = _run(capsys, "optimize", str(problem_path("low_g")), "--objective", "weighted",
                        "--weights", "1")
    assert code == 2 and "--weights" in err


@pytest.mark.slow
def test_check_modes(capsys):
    # --check auto (default): the duality gap certifies the convex low-g problem; --check
    # full adds the convex program and the DP as independent checks; --check none and
    # --no-check run none
    args = ("optimize", str(problem_path("low_g")), "--objective", "time", "--stages", "6",
            "--json", "--set", "final.altitude=-10000")
    data = {}
    for mode in ("auto", "full", "none"):
        code, out, _ = _run(capsys, *args, "--check", mode)
        assert code == 0, out
        data[mode] = json.loads(out)
    assert data["auto"]["certified"] is True and data["auto"]["certified_by"] == "kkt"
    assert "independent" not in data["auto"]["check"]
    independent = {x["name"]: x["certified"] for x in data["full"]["check"]["independent"]}
    assert independent == {"convex": True, "dp": True}, data["full"]["check"]
    assert data["none"]["certified"] is None and data["none"]["check"] == {}
    _, out, _ = _run(capsys, *args, "--no-check")
    assert json.loads(out)["certified"] is None
    with pytest.raises(SystemExit) as exc:  # argparse: a choice not allowed
        main([*args, "--check", "sometimes"])
    assert exc.value.code == 2 and capsys.readouterr().out == ""
