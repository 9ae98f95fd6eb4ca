"""Verdicts on extreme problems: no negative area called feasible, no NaN shown, no hang.

Each test is one class of failure of the hardening issue: a load-limited area that the
payload's drag makes negative, non-finite numbers in verdicts and tables, Eq. (20)
asking for 1e8 stages, payload drag that stalls the stages above q_F, ``last_alpha``
without ``alpha``, and ``--stages`` against the file's per-parachute assignment.
"""

import csv
import json
import math
import subprocess
import sys
import time

import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from helpers import cli, examples, problem, problem_path
from recopt import design, load_problem, run_batch
from recopt.core import staging
from recopt.errors import RecoptError
from recopt.output import render_design
from recopt.problem import ProblemError, problem_from_dict
from recopt.procedure import MAX_OPERATING_STAGES

NON_FINITE = ("nan", "inf ", "inf)", "infinity")


def strict_json(text):
    """JSON that refuses NaN and Infinity (which json.dumps would write)."""
    def refuse(name):
        raise AssertionError(f"non-finite {name} in JSON output")
    return json.loads(text, parse_constant=refuse)


def assert_no_non_finite(text):
    low = text.lower()
    for word in NON_FINITE:
        # the table over N labels its N -> infinity row "inf" (a label, not a value)
        assert word not in low.replace("n -> infinity", ""), f"{word!r} in:\n{text}"


def crew(**sets):
    return problem("crew_escape", [f"{k}={v}" for k, v in sets.items()])


def test_payload_drag_above_dll_at_q0_is_infeasible_with_the_reason():
    # q0 (C_D S)_M/S = 1200 x 12 = 14,400 lbf > DLL = 12,000 lbf: stage 1's load-limited
    # area (DLL/q0 - 12)/1.5 = -1.33 ft^2 (the example); no DAR limit to hide it
    p = crew(**{"parachute.payload_drag_area": 12, "design.drag_areas": "load",
                "design.operating_stages": 3, "limits.max_operating_stages": 5})
    p = p.with_values(min_drag_area_ratio=None)
    d = design(p)
    assert d.stages.drag_area[0] == pytest.approx((12000 / 1200 - 12) / 1.5, rel=1e-12)
    assert not d.feasible
    assert any(c.name == "drag_area" and c.stage == 1 and not c.met for c in d.constraints)
    assert any("payload's drag alone exceeds the DLL" in x for x in d.diagnosis)


def test_payload_drag_at_dll_with_dar_limited_areas_is_infeasible_with_the_reason():
    # found by test_verdict_property (hypothesis, CI on 7f2a890): q0 (C_D S)_M/S = 1 x 2 =
    # 2 lbf = DLL, so stage 1's load-limited area is (2/1 - 2)/2 = 0 and the DAR-limited
    # areas between it and 0/DAR divided 0 by 0 (an internal error)
    p = crew(**{"deployment.dynamic_pressure": 1.0, "deployment.weight": 1.0,
                "final.dynamic_pressure": 0.999, "limits.design_limit_load": 2.0,
                "limits.min_drag_area_ratio": 1.0, "parachute.shock_factor": 2.0,
                "parachute.payload_drag_area": 2.0, "design.stages_per_parachute": [1, 1]})
    d = design(p)
    assert list(d.stages.drag_area) == [0.0, 0.0]
    assert not d.feasible
    assert any(c.name == "drag_area" and c.stage == 1 and not c.met for c in d.constraints)
    assert any("payload's drag alone exceeds the DLL" in x for x in d.diagnosis)

def test_a_payload_drag_too_small_to_count_its_stages_is_refused_as_no_deceleration():
    # found by test_verdict_property (hypothesis): W_T X_S = DLL exactly, where only the
    # payload's drag decelerates, 1/q_n = 1/q_0 + n s, s = (C_D S)_M/S (X_S - 1) / (W_T X_S);
    # with 2.2e-311 ft^2 the count (1/q_F - 1/q_0) / s = 0.09 / 7.3e-315 overflows to inf,
    # which was taken for a stall at q = 0 below q_F: a design without stages, "feasible".
    # It is refused as a payload drag of 0 (or one whose s underflows to 0) is.
    data = {"deployment": {"dynamic_pressure": 100.0, "weight": 1000.0, "altitude": 10000.0},
            "final": {"dynamic_pressure": 10.0},
            "limits": {"design_limit_load": 1500.0},
            "atmosphere": {"density": 0.002, "gravity": 32.2}}
    for area in (0.0, 5e-324, 2.2e-311):
        data["parachute"] = {"shock_factor": 1.5, "payload_drag_area": area}
        with pytest.raises(ProblemError, match="W_T X_S = 1500 lbf is not below DLL"):
            design(problem_from_dict(data, source="test"))
    # 1e-300 ft^2 decelerates by a count a float holds, 0.09 / 3.3e-304 = 2.7e302 stages
    data["parachute"]["payload_drag_area"] = 1e-300
    d = design(problem_from_dict(data, source="test"))
    assert not d.feasible and d.operating_stages == 0
    assert d.minimum_stages == pytest.approx(0.09 / (1e-300 * 0.5 / 1500), rel=1e-12)


def test_a_zero_drag_area_is_not_a_stage():
    # q0 (C_D S)_M/S = DLL exactly: area 0, which the strict '>' refuses
    p = crew(**{"parachute.payload_drag_area": 10, "design.drag_areas": "load"})
    d = design(p.with_values(min_drag_area_ratio=None))
    assert d.stages.drag_area[0] == 0.0
    assert not d.feasible


@pytest.mark.parametrize("dll", [500, 2500])
def test_payload_stall_is_an_answer_without_non_finite_numbers(dll):
    # the examples: a ValueError traceback "stalled at 28.57 psf" (DLL = 500),
    # and NaN times in the verdicts (DLL = 2500)
    args = ["design", str(problem_path("crew_escape")),
            "--set", f"limits.design_limit_load={dll}"]
    if dll == 500:
        args += ["--set", "final.dynamic_pressure=20", "--set", "final.altitude=0"]
    r = cli(*args)
    assert r.returncode == 1, r.stderr
    assert "Traceback" not in r.stderr and "INFEASIBLE" in r.stdout
    assert_no_non_finite(r.stdout)
    if dll == 500:
        # q* = (W_T X_S - DLL) / ((C_D S)_M/S (X_S - 1)) = (600 - 500) / 3.5
        assert "stall at q = 28.57 psf" in r.stdout
    js = cli(*args, "--json")
    data = strict_json(js.stdout)
    assert data["feasible"] is False and data["total_time"] is None


def test_stall_without_a_chosen_n_gives_a_design_without_stages():
    p = crew(**{"limits.design_limit_load": 500, "final.dynamic_pressure": 20,
                "final.altitude": 0})
    d = design(p.with_design(operating_stages=None, drag_areas="load"))
    assert d.operating_stages == 0 and not d.feasible
    assert_no_non_finite(render_design(d))
    strict_json(json.dumps(d.to_dict()))


# W_T X_S = DLL (1 lbf x 2 = 2 lbf): only the payload's drag lets load-limited stages
# decelerate, as 1/q_n = 1/q_0 + n (C_D S)_M/S (X_S - 1) / (W_T X_S) (staging.stall_q)
TINY_PAYLOAD = {"deployment": {"dynamic_pressure": 1.0, "weight": 1.0, "altitude": 10000.0},
                "final": {"dynamic_pressure": 0.99924, "altitude": 0.0},
                "limits": {"design_limit_load": 2.0},
                "parachute": {"shock_factor": 2.0},
                "atmosphere": {"density": 0.002, "gravity": 32.2}}


def test_a_payload_drag_below_float_resolution_is_no_payload_drag():
    # 5e-324 ft^2 (found by the verdict property test): the step 2.5e-324 underflows, the
    # stages make no progress, and design() had called a design without stages feasible
    data = {**TINY_PAYLOAD, "parachute": {"shock_factor": 2.0, "payload_drag_area": 5e-324}}
    assert staging.stall_q(1.0, 2.0, 2.0, 5e-324) == math.inf
    with pytest.raises(ProblemError, match="DLL must exceed W_T X_S"):
        design(problem_from_dict(data))


def test_a_tiny_payload_drag_needs_astronomically_many_stages_and_says_so_readably():
    # N = (1/q_F - 1/q_0) W_T X_S / ((C_D S)_M/S (X_S - 1)) = 7.61e-4 x 2 / 1e-300
    data = {**TINY_PAYLOAD, "parachute": {"shock_factor": 2.0, "payload_drag_area": 1e-300}}
    d = design(problem_from_dict(data))
    assert not d.feasible and d.operating_stages == 0
    assert d.required_stages == pytest.approx((1 / 0.99924 - 1) * 2 / 1e-300, rel=1e-12)
    text = render_design(d)
    assert_no_non_finite(text)
    # a mantissa and an exponent, not hundreds of digits
    assert max(map(len, text.splitlines())) < 200 and "1.5212e+297" in text


def test_needing_1e8_stages_is_answered_at_once(tmp_path):
    # low_g.toml without [design] and ALT_F, DLL barely above W_T X_S = 9000 lbf: Eq. (20)
    # gives N = ln(67/748) / ln(9000/9000.0001) = 2.17e8 (the hang)
    text = problem_path("low_g").read_text().split("[design]")[0]
    text = text.replace("altitude = 3000.0", "")
    path = tmp_path / "low_g_no_design.toml"
    path.write_text(text)
    p = load_problem(path, ["limits.design_limit_load=9000.0001"])
    t0 = time.perf_counter()
    d = design(p)
    assert time.perf_counter() - t0 < 0.5
    assert d.operating_stages == 0 and not d.feasible
    expected = math.log(67 / 748) / math.log(9000 / 9000.0001)
    assert d.required_stages == pytest.approx(expected, rel=1e-6)
    assert any("needs N = 2.2e+08 operating stages" in x for x in d.diagnosis)
    r = cli("design", str(path), "--set", "limits.design_limit_load=9000.0001")
    assert r.returncode == 1 and "needs N = 2.2e+08" in r.stdout
    assert_no_non_finite(r.stdout)
    table = cli("design", str(path), "--set", "limits.design_limit_load=9000.0001", "--stages",
                "all")
    assert table.returncode == 0 and "no finite N in the table" in table.stdout
    with pytest.raises(ProblemError, match="at most 200"):
        design(p, stages=MAX_OPERATING_STAGES + 1)


def test_fewer_stages_than_needed_say_why_times_are_unbounded():
    # the RPV variant: three stages where seven are needed (equal alpha 1.74)
    p = problem("rpv_class1", ["deployment.dynamic_pressure=1202.0689655172414",
                               "deployment.weight=7000.0", "deployment.altitude=24222.22222222222",
                               "design.operating_stages=3"])
    p = p.with_design(alpha=None, last_alpha=None, deployment_q="given", drag_areas="load",
                      stages_per_parachute=None)
    d = design(p)
    assert not d.feasible and d.stages.alpha[0] > 1.0
    text = render_design(d)
    assert_no_non_finite(text)
    assert any("never reaches its disreef q" in v for v in d.violations)
    assert any("at least 7 are needed" in x or "needs at least 7" in x for x in d.diagnosis)
    strict_json(json.dumps(d.to_dict()))


def test_closed_form_stage_count_equals_the_appendix_iteration():
    # Appendix (Sec. IV.C): iterate q_DRn = q0 K1...Kn with alpha = 1 until q <= q_F
    cases = [(1200, 250, 400, 12000, 1.5, 7.0), (748, 67, 6000, 16800, 1.5, 0.0),
             (900, 150, 2000, 3950, 2.0, 0.5), (300, 20, 5000, 7000, 1.2, 15.0)]
    for q0, qf, w, dll, xs, pay in cases:
        n_real = staging.load_limited_stage_count(q0, qf, w, dll, xs, pay)
        n_iter, _ = staging.payload_operating_stages(q0, qf, 1.0, w, dll, xs, pay)
        assert math.ceil(n_real) == n_iter, (q0, qf, w, dll, xs, pay, n_real, n_iter)
    # stall: q* = (W X_S - DLL)/((C_D S)_M/S (X_S - 1)) = (600 - 500)/3.5
    assert staging.stall_q(400, 500, 1.5, 7.0) == pytest.approx(100 / 3.5, rel=1e-15)
    assert math.isinf(staging.load_limited_stage_count(1200, 20, 400, 500, 1.5, 7.0))
    assert staging.load_limited_stage_count(1200, 30, 400, 500, 1.5, 7.0) > 0


def test_last_alpha_without_alpha_solves_the_reefed_alpha():
    p = problem("low_g", ["design.last_alpha=0.95"])
    d = design(p)
    alphas = d.stages.alpha
    assert alphas[-1] == 0.95
    assert all(a == alphas[0] for a in alphas[:-1]) and 0 < alphas[0] < 1
    assert d.final_q == pytest.approx(p.final_q, rel=1e-9)
    r = cli("design", str(problem_path("low_g")), "--set", "design.last_alpha=0.95")
    assert r.returncode in (0, 1) and "Traceback" not in r.stderr


def test_stages_on_the_command_line_replace_the_per_parachute_assignment():
    # low_g.toml has stages_per_parachute = [3, 3]; --stages 4 assigns by the DAR, as
    # optimize does
    r = cli("design", str(problem_path("low_g")), "--stages", "4")
    assert r.returncode in (0, 1), r.stderr
    assert "N = 4 operating stages" in r.stdout and "replaced" in r.stdout
    d = design(problem("low_g"), stages=4)
    assert sum(d.stages_per_parachute) == 4
    # a file that contradicts itself is still bad input
    p = problem("low_g", ["design.operating_stages=4"])
    with pytest.raises(ProblemError, match="stages_per_parachute"):
        design(p)


RPV_SEVEN_NEEDED = """
[deployment]
dynamic_pressure = 1202.0689655172414
weight = 7000.0
altitude = 24222.22222222222
[final]
dynamic_pressure = 50.0
altitude = 3000.0
[limits]
design_limit_load = 16800.0
max_operating_stages = 3
max_parachute_stages = 1
min_drag_area_ratio = 0.22
max_cutter_time = 12.0
max_altitude_loss = 7000.0
[parachute]
shock_factor = 1.5
[atmosphere]
density = "mean"
gravity = 32.2
[design]
operating_stages = 3
"""


def test_simulating_an_infeasible_design_is_an_answer(tmp_path):
    # the RPV variant: equal alpha 1.74, which has no cutter times to fly
    path = tmp_path / "rpv_seven_needed.toml"
    path.write_text(RPV_SEVEN_NEEDED)
    r = cli("simulate", str(path))
    assert r.returncode == 1, r.stderr
    assert "Traceback" not in r.stderr and "cannot be flown" in r.stdout
    assert "INFEASIBLE" in r.stdout
    data = strict_json(cli("simulate", str(path), "--json").stdout)
    assert data["feasible"] is False and data["violations"]
    from recopt.simulator import simulate
    with pytest.raises(ProblemError, match="cannot be flown"):
        simulate(design(load_problem(path)))


def test_envelope_sweep_with_simulate_has_no_error_rows():
    # a spread of docs/batch-runs.md's 10k sweep (the full sweep: 0 error rows of 10,000, run
    # once outside the suite); one case in 25 covers the alpha >= 1 corner
    from recopt.batch import BatchOptions, load_sweep, run_case

    sweep = load_sweep(problem_path("sweeps/rpv_envelope_10k"))
    rows = [run_case(sweep, cid, BatchOptions(simulate=True)) for cid in range(0, 10000, 397)]
    statuses = [r["status"] for r in rows]
    assert "error" not in statuses, [r["reason"] for r in rows if r["status"] == "error"]
    assert any("not simulated" in (r.get("reason") or "") for r in rows)
    assert all(r.get("sim_time") is not None for r in rows if r["status"] == "feasible")


def test_optimize_of_the_seven_stage_rpv_answers_without_non_finite_numbers(tmp_path):
    # the hang (killed after 30 s): now an infeasible answer within the time limit
    path = tmp_path / "rpv_seven_needed.toml"
    path.write_text(RPV_SEVEN_NEEDED)
    t0 = time.perf_counter()
    r = cli("optimize", str(path), "--objective", "altitude")
    assert time.perf_counter() - t0 < 30
    assert r.returncode == 1, r.stderr
    assert "Traceback" not in r.stderr and "internal error" not in r.stderr
    assert_no_non_finite(r.stdout)
    strict_json(cli("optimize", str(path), "--objective", "altitude", "--json").stdout)


def test_a_solve_stopped_by_its_time_limit_is_not_converged_and_says_so():
    from recopt.optimizer import DEFAULT_TIME_LIMIT, optimize

    assert DEFAULT_TIME_LIMIT > 0
    p = problem("low_g")
    r = optimize(p, "altitude", solver="ipopt", time_limit=1e-6)
    assert r.status == "not_converged" and not r.success
    assert "Maximum_WallTime_Exceeded" in str(r.message)
    assert any("time limit" in str(x) for x in r.design.notes)
    # without the limit the same solve converges (low_g's answer: ALT_F out of reach)
    assert optimize(p, "altitude", solver="ipopt").status != "not_converged"
    with pytest.raises(ProblemError, match="time-limit"):
        optimize(p, "altitude", time_limit=0)
    run = cli("optimize", str(problem_path("low_g")), "--solver", "ipopt", "--time-limit", "1e-6")
    assert run.returncode == 1 and "not converged" in run.stdout.lower()


@pytest.mark.slow
def test_the_diagnosis_of_a_badly_scaled_problem_returns():
    """A relaxed solve of the diagnosis once stalled inside FATROP (which takes no time
    limit) for this canopy of 5.8e12 ft^2, found by the CLI mutation test; the diagnosis
    runs on IPOPT, whose max_wall_time bounds it. A subprocess with a timeout turns a
    regression into a failure instead of a hung suite."""
    cmd = [sys.executable, "-m", "recopt", "optimize", str(problem_path("rpv_class1_affdl")),
           "--no-check", "--set", "parachute.final_drag_area=5810201720568"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1, proc.stderr
    assert "Traceback" not in proc.stderr


@pytest.mark.slow
def test_a_fatrop_path_solve_of_badly_scaled_data_returns():
    """The main solve on the FATROP path: with N = 10 and this 5.8e12 ft^2 canopy FATROP
    reaches an infinite iterate and never returns (it takes no time limit). Its initial
    guess is 6e7 off a scaled bound, so the pre-check gives it to IPOPT (max_wall_time).
    A subprocess with a timeout turns a regression into a failure, not a hung suite."""
    cmd = [sys.executable, "-m", "recopt", "optimize", str(problem_path("rpv_class1_affdl.toml")),
           "--no-check", "--solver", "fatrop", "--stages", "10", "--json",
           "--set", "parachute.final_drag_area=5810201720568"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1, proc.stderr
    out = strict_json(proc.stdout)
    assert out["status"] in ("infeasible", "not_converged") and out["solver"] == "ipopt"
    assert any("FATROP skipped: badly scaled data" in n for n in out["notes"]), out["notes"]


@pytest.mark.slow
def test_a_fatrop_path_solve_of_an_absurd_density_returns():
    """An air density of 1e308 slug/ft^3 (the CLI mutation test's file) started within
    SCALE_LIMIT of the scaled bounds, and FATROP then never returned (the file is refused
    now: densities end at MAGNITUDE_RANGE); a datum outside DATA_RANGE gives the solve to
    IPOPT. A subprocess with a timeout, as above (``--solver fatrop``: the default call's
    in-process interior point, bounded by construction, would answer first)."""
    cmd = [sys.executable, "-m", "recopt", "optimize", str(problem_path("crew_escape")),
           "--no-check", "--json", "--solver", "fatrop", "--set", "atmosphere.density=1e50",
           "--set", "design.operating_stages=2", "--set", "design.drag_areas=dar"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert proc.returncode in (0, 1), proc.stderr
    out = strict_json(proc.stdout)
    assert out["solver"] == "ipopt"
    assert any("a datum outside" in n for n in out["notes"]), out["notes"]


def test_fatrop_is_given_well_scaled_data():
    """The pre-check passes the shipped problems to FATROP: their scaled rows start O(1)."""
    from recopt.optimizer import optimize

    for name in ("low_g", "crew_escape", "rpv_class1_affdl"):
        r = optimize(problem(name), "altitude", check=False, diagnose=False)
        assert not any("FATROP skipped" in str(n) for n in r.design.notes), \
            (name, r.design.notes)


def test_a_last_stage_that_cannot_change_q_is_infeasible_not_a_division_by_zero():
    """DLL equal to W_T X_S in floats with payload drag: the one stage's terminal q is its
    opening q, so Eq. (4) solved for the last alpha divides by zero (found among random
    well-formed problems). No alpha ends the stage at q_F: infeasible, saying so."""
    data = {"deployment": {"dynamic_pressure": 1.0, "weight": 5.011872336272722,
                           "altitude": 21404.0},
            "final": {"dynamic_pressure": 0.9991500883439195},
            "limits": {"design_limit_load": 5.011872336272723},
            "parachute": {"shock_factor": 1.0000000000000002,
                          "payload_drag_area": 3.508310635390905},
            "atmosphere": {"density": 0.000366156957237938, "gravity": 32.2},
            "design": {"operating_stages": 1, "last_alpha": "final"}}
    d = design(problem_from_dict(data, source="test"))
    assert not d.feasible
    text = " ".join(str(v) for v in d.violations)
    assert "final dynamic pressure q_DRN" in text and "alpha, stage 1 (must be below 1)" in text, \
        text


def test_a_slightly_negative_alpha_is_a_stage_no_flight_flies(tmp_path):
    """Crew escape with W_T = 1e13 lbf and g = 1 ft/s^2 (found by the magnitude property
    test below): q_T ~ 1e12 psf lies far above q_start, so stage 1's disreef q of 706 psf,
    below its q_start of 1,200 psf, gives alpha = (q_DR - q_s) / (q_T - q_s) = -4.4e-10
    (Eq. 4), within the relative slack of 1e-9, and the stages last negative times. Alpha is
    judged below 0 with no slack, on one design and on a batch's columns alike."""
    overrides = ["deployment.weight=1e13", "atmosphere.gravity=1.0"]
    d = design(problem("crew_escape", overrides))
    assert min(d.stages.alpha) < 0.0 and min(d.stages.dt) < 0.0  # the impossible stages
    assert not d.feasible
    assert [c.stage for c in d.constraints if c.name == "alpha_min" and not c.met] == [1, 2]
    r = cli("design", problem_path("crew_escape"), *(a for o in overrides for a in ("--set", o)))
    assert r.returncode == 1 and "INFEASIBLE" in r.stdout
    assert "every alpha lies in [0, 1)" not in r.stdout
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(f'[base]\nfile = "{problem_path("crew_escape").as_posix()}"\n'
                     '[base.atmosphere]\ngravity = 1.0\n'
                     '[sweep]\n"deployment.weight" = [1e13, 1e13]\n', encoding="utf-8")
    out = tmp_path / "rows.csv"
    run_batch(str(sweep), out=str(out), workers=0, progress=False)
    with open(out, newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    assert [(row["status"], row["design_violated"]) for row in rows] == \
        [("infeasible", "alpha_min")] * 2, rows


MAGNITUDE_KEYS = ("atmosphere.gravity", "atmosphere.density", "deployment.weight",
                  "deployment.dynamic_pressure", "final.dynamic_pressure",
                  "limits.design_limit_load", "deployment.altitude")


@pytest.mark.slow
@settings(max_examples=examples(300), deadline=None)
@given(st.sampled_from(["rpv_class1", "low_g", "crew_escape", "rpv_both_classes"]),
       st.dictionaries(st.sampled_from(MAGNITUDE_KEYS),
                       st.tuples(st.floats(0.5, 1.0), st.integers(-320, 308)),
                       min_size=1, max_size=3))
@example("rpv_class1", {"atmosphere.gravity": (1.0, 200), "limits.design_limit_load": (1.0, 308)})
@example("crew_escape", {"limits.design_limit_load": (1.0, -323)})
@example("crew_escape", {"deployment.weight": (1.0, 13), "atmosphere.gravity": (1.0, 0)})
def test_inputs_of_any_magnitude_are_refused_or_answered(name, scaled):
    """Products of extreme inputs overflowed to a math error or underflowed to a division
    by zero (gravity 1e200 with DLL 1.7e308, a DLL of 1e-323 with payload drag): an input
    is refused naming its key, or the design is answered, and a feasible one re-checks."""
    overrides = [f"{key}={mantissa * 10.0 ** exponent!r}"
                 for key, (mantissa, exponent) in scaled.items()]
    try:
        p = problem(name, overrides)
    except ProblemError as exc:
        assert "] " in str(exc), str(exc)  # names its key
        return
    try:
        d = design(p)
    except RecoptError as exc:  # input the procedure refuses (e.g. DLL below W_T X_S)
        assert "] " in str(exc), str(exc)
        return
    if d.feasible:
        assert all(math.isfinite(a) and a > 0.0 for a in d.stages.drag_area)
        assert all(0.0 <= a < 1.0 for a in d.stages.alpha)


def test_a_magnitude_beyond_the_range_is_refused_naming_the_key():
    r = cli("design", problem_path("rpv_class1"), "--set", "limits.design_limit_load=1.7e308")
    assert r.returncode == 2 and r.stdout == ""
    assert "[limits] design_limit_load = 1.7e+308: its magnitude must not exceed 1e+100" \
        in r.stderr, r.stderr
    r = cli("design", problem_path("rpv_class1"), "--set", "atmosphere.density=1e-200")
    assert r.returncode == 2 and r.stdout == ""
    assert "[atmosphere] density = 1e-200: must be a positive density from 1e-100 to 1e+100 " \
        "[slug/ft^3]" in r.stderr, r.stderr
