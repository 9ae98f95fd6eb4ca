"""The report's inputs table: "read" is the value the design uses, also where the design
works it out instead of reading it (q0 of deployment_q = "final_drag_area", shock factors
"computed"), as recopt design prints them."""

import json

import pytest

import recopt
from helpers import cli, problem, problem_path
from recopt.output.report import _inputs, build_report

COMPUTED = "parachute.shock_factor=computed"


@pytest.mark.slow
def test_worked_out_values_are_the_designs():
    rep = build_report(problem_path("rpv_class1"), [COMPUTED], envelope_over=None)
    rows = {(r["table"], r["key"]): r["read"] for r in rep.context["inputs"]}
    d = json.loads(cli("design", problem_path("rpv_class1"), "--set", COMPUTED,
                       "--json").stdout)
    # the file's q0 (748 psf) is not the one its deployment_q = "final_drag_area" design flies
    assert rows[("deployment", "dynamic_pressure")] == (
        f"{d['q0']:,.2f} psf (deployment_q = final_drag_area)")
    xs = ", ".join(f"{s['load'] / (s['q_start'] * s['drag_area']):.4f}" for s in d["stages"])
    assert rows[("parachute", "shock_factor")] == f"computed: {xs}"


def test_read_values_stay_the_files_where_the_design_reads_them():
    p = problem("crew_escape")
    rows = {(r["table"], r["key"]): r["read"]
            for r in _inputs(p, p.raw, [], "report", recopt.design(p))}
    assert rows[("deployment", "dynamic_pressure")] == "1,200.00 psf"
    assert rows[("parachute", "shock_factor")] == "1.500000"
