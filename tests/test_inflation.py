"""Opening loads from the inflation: Pflanz's limits, the computed-load design, input."""

import json
import math
import warnings

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as hst

from helpers import cli, problem, problem_path
from recopt import ProblemError, problem_from_dict
from recopt.inflation import (
    MAX_ITERATIONS,
    PARAMETER_DEFAULTS,
    drag_area,
    fill_opening,
    opening_loads,
    pflanz_x1,
)
from recopt.inflation.loads import effective_shock_factors
from recopt.procedure import design
from recopt.simulator import simulate

# Documented accuracy of the integrated X1 against Pflanz's closed form under his own
# assumptions (docs/inflation.md, "Opening loads from the inflation"): the marched fill gives
# 1e-9 at worst over this grid (docs/theory.md); 1e-6 is the bound docs/inflation.md states.
PFLANZ_RTOL = 1e-6


def _x1_no_gravity(a, j, speed=300.0, density=0.002, area=10.0, mass=1.0):
    t_f = 2.0 * mass / (density * area * speed * a)
    _, canopy, _ = fill_opening(speed, 10000.0, 0.0, area, t_f, j, weight=mass * 32.2,
                                gravity=32.2, density=density, include_gravity=False)
    return canopy / (0.5 * density * speed**2 * area)


@pytest.mark.parametrize("j", [0.5, 1.0, 2.0])
def test_integrated_x1_agrees_with_pflanz(j):
    integrated = []
    for a in np.logspace(-2, 2, 9):
        x1 = _x1_no_gravity(a, j)
        ref = pflanz_x1(a, j)
        assert x1 == pytest.approx(ref, rel=PFLANZ_RTOL), (
            f"A = {a:.3g}, j = {j}: integrated X1 = {x1:.9f}, Pflanz {ref:.9f}")
        integrated.append(x1)
    # the integrated X1 itself falls as A falls (heavier deceleration during the fill)
    assert integrated == sorted(integrated) and integrated[0] < 0.5 * integrated[-1], integrated


def test_pflanz_closed_form_limits():
    # large A: the fill is over before the system slows, X1 -> 1 like 1 - 2/(A (j + 1))
    for j in (0.5, 1.0, 2.0):
        assert 1.0 - pflanz_x1(1e4, j) == pytest.approx(2.0 / (1e4 * (j + 1.0)), rel=1e-3)
        # small A: heavy deceleration during the fill, X1 falls
        assert pflanz_x1(0.01, j) < pflanz_x1(0.1, j) < pflanz_x1(1.0, j) < 1.0
    assert _x1_no_gravity(1e4, 1.0) == pytest.approx(1.0, abs=2e-4)


def test_step_limit_gives_step_load_and_x1_one():
    # n -> 0: the load tends to q (C_k S + (C_D S)_M/S) and X1 -> 1 (crew escape has payload drag)
    for n, tol in ((1e-7, 1e-5), (0.0, 1e-15)):
        p = problem("crew_escape", [f"inflation.fill_constant={n}",
                                    "inflation.overinflation=1.3"])
        d = design(p)
        for s in d.inflation.stages:
            step = s.q_open * (1.3 * s.drag_area + p.payload_drag_area)
            assert s.load == pytest.approx(step, rel=tol)
            assert s.x1 == pytest.approx(1.0, rel=tol)


def test_drag_area_branches():
    # fill, overinflation peak at t_f, linear ramp back to S_n over t_k
    args = dict(fill_time=0.4, previous=5.0, steady=20.0, exponent=2.0, overinflation=1.2,
                overinflation_time=0.2)
    assert drag_area(0.0, **args) == 5.0
    # by hand: the peak 1.2 x 20 = 24 ft^2 at t_f = 0.4 s, reached as (t/t_f)^2 = 0.25 at
    # 0.2 s; back to 20 ft^2 over 0.2 s, so 22 ft^2 at 0.5 s; a few roundings: rel 1e-12
    assert drag_area(0.2, **args) == pytest.approx(5.0 + (24.0 - 5.0) * 0.25, rel=1e-12)
    assert drag_area(0.4, **args) == pytest.approx(24.0, rel=1e-12)
    assert drag_area(0.5, **args) == pytest.approx(22.0, rel=1e-12)
    assert drag_area(0.6, **args) == pytest.approx(20.0, rel=1e-12)
    assert drag_area(5.0, **args) == 20.0


@pytest.mark.parametrize("name, sets", [
    ("rpv_class1.toml", []),
    pytest.param("low_g.toml", ["inflation.fill_constant=8", "inflation.overinflation=1.2",
                                "inflation.overinflation_time=0.1"], marks=pytest.mark.slow),
    ("crew_escape.toml", ["inflation.fill_exponent=0.5",
                          'inflation.fill_constant={reefed = 10, disreef = 4}']),
])
def test_computed_design_reflown_meets_dll(name, sets):
    p = problem(name, ['parachute.shock_factor="computed"', *sets])
    d = design(p)
    loads = d.inflation
    assert loads.converged and loads.iterations <= MAX_ITERATIONS
    dll = p.design_limit_load
    for s in loads.stages:  # every stage is load-limited: sized to the load it computes
        assert s.load == pytest.approx(dll, rel=1e-8)
    # flown by the simulator with the same inflation model, disreefing at the design's q
    # and, as the hardware does, at the design's cutter times from line stretch (on below
    # sea level like the closed form: the computed RPV design loses 11,737 ft)
    assert _assert_reflight_within_dll(d, "q").loads_within_limit
    _assert_reflight_within_dll(d, "time")


# each per-stage parameter in its other forms (one per operating stage, or reefed and
# disreef), and a given D0 (per parachute, or one): the low-g file fixes its assignment of
# stages, so every trial but the first and the last is the compiled one
@pytest.mark.parametrize("name, sets, per_stage", [
    ("low_g.toml", ["inflation.fill_exponent=[0.5, 1, 2, 0.5, 1, 2]"],
     {"fill_exponent": [0.5, 1.0, 2.0, 0.5, 1.0, 2.0]}),
    ("low_g.toml", ["inflation.fill_exponent={reefed = 2, disreef = 0.5}"],
     {"fill_exponent": [2.0, 0.5, 0.5, 2.0, 0.5, 0.5]}),
    pytest.param("low_g.toml", ["inflation.overinflation=[1.1, 1.2, 1.0, 1.3, 1.05, 1.0]",
                                "inflation.overinflation_time=[0.1, 0.05, 0.0, 0.2, 0.1, 0.0]"],
                 {"overinflation": [1.1, 1.2, 1.0, 1.3, 1.05, 1.0],
                  "overinflation_time": [0.1, 0.05, 0.0, 0.2, 0.1, 0.0]},
                 marks=pytest.mark.slow),
    ("low_g.toml", ["inflation.fill_constant={reefed = 10, disreef = 6}",
                    "inflation.nominal_diameter=[12.0, 24.0]"],
     {"fill_constant": [10.0, 6.0, 6.0, 10.0, 6.0, 6.0],
      "nominal_diameter": [12.0, 12.0, 12.0, 24.0, 24.0, 24.0]}),
    ("crew_escape.toml", ["inflation.overinflation={reefed = 1.4, disreef = 1.1}",
                          "inflation.overinflation_time={reefed = 0.1, disreef = 0.05}",
                          "inflation.nominal_diameter=6.0"],
     {"overinflation": [1.4, 1.1], "overinflation_time": [0.1, 0.05],
      "nominal_diameter": [6.0, 6.0]}),
])
def test_every_parameter_form_sizes_a_computed_design_that_reflies_within_dll(
        name, sets, per_stage):
    p = problem(name, ['parachute.shock_factor="computed"', *sets])
    d = design(p)
    assert d.inflation.converged
    for key, values in per_stage.items():
        assert [getattr(s, key) for s in d.inflation.stages] == values, key
    for s in d.inflation.stages:
        assert s.load == pytest.approx(p.design_limit_load, rel=1e-8), (s.stage, s.load)
    # and recopt simulate's own verdict agrees: every peak within its load check
    assert _assert_reflight_within_dll(d, "time").loads_within_limit


def _assert_reflight_within_dll(d, trigger="time"):
    # the loads are met in flight: every simulated peak load <= DLL within 1e-6
    dll = d.problem.design_limit_load
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Mach > 0.8 in the report's examples
        r = simulate(d, trigger=trigger, inflation=True, ground=None)
    assert r.success, r.message
    assert len(r.stages) == d.operating_stages
    for st in r.stages:
        assert st.peak_load <= dll * (1.0 + 1e-6), (
            f"{trigger}: stage {st.stage}: simulated peak {st.peak_load:.6f} lbf > DLL {dll} "
            f"lbf by {st.peak_load / dll - 1:.2e}")
    return r


@pytest.mark.parametrize("name", ["rpv_class1.toml", "low_g.toml"])
def test_cutter_times_from_the_fill_open_each_stage_at_its_design_q(name):
    # the closed form's cutter times (step openings at deployment) fire before q has fallen
    # to the disreef q the loads were computed at; the design's own times come from its fills
    p = problem(name, ['parachute.shock_factor="computed"', "inflation.deployment_time=0.2"])
    d = design(p)
    r = _assert_reflight_within_dll(d, "time")
    for st, s in zip(r.stages, d.inflation.stages):
        assert st.q_start == pytest.approx(s.q_open, rel=1e-7), f"stage {st.stage}"
        # each stage lasts longer than its step-opened closed form: less drag while it fills
        assert s.duration > 0.0
    # t counts from line stretch (the cutters' clock), the simulator's stages with it
    assert r.stages[0].t_start == pytest.approx(0.2)
    for n in range(d.operating_stages - 1):
        assert r.stages[n].t_end == pytest.approx(0.2 + d.stages.t[n], rel=1e-12)


def test_hardware_design_keeps_its_cutter_times():
    # drag areas and cutter times given ([design] cutter_times, from deployment): the
    # hardware is what it is, the inflation model only computes its loads
    p = problem("crew_escape", ["design.drag_areas=[5.0, 12.0]", "design.cutter_times=[0.3]",
                                "inflation.fill_constant=14"])
    d = design(p)
    assert d.method == "hardware" and len(d.inflation.stages) == 2
    assert d.stages.t[0] == pytest.approx(0.3, rel=1e-12)


def test_stage_reaching_its_disreef_q_while_filling_ends_there():
    # crew escape with n = 40: stage 1's fill outlasts the stage (0.42 s against 0.34 s), so
    # its cutter fires mid-fill and stage 2 inflates from the drag area reached, as the
    # simulator flies it
    p = problem("crew_escape", ['parachute.shock_factor="computed"', "inflation.fill_constant=40"])
    d = design(p)
    first, second = d.inflation.stages
    assert d.inflation.converged
    assert first.duration < first.fill_time
    assert 0.0 < second.previous_drag_area == first.end_drag_area < first.drag_area
    assert d.stages.dt[0] == first.duration
    _assert_reflight_within_dll(d, "time")


@pytest.mark.slow
@settings(max_examples=8, deadline=None, derandomize=True)
@given(name=hst.sampled_from(["rpv_class1.toml", "low_g.toml"]),
       n=hst.floats(2.0, 20.0), j=hst.sampled_from([0.5, 1.0, 2.0]), c_k=hst.floats(1.0, 1.3),
       t_k=hst.one_of(hst.just(0.0), hst.floats(0.01, 0.3)),
       t_d=hst.one_of(hst.just(0.0), hst.floats(0.01, 0.3)))
def test_computed_designs_reflown_at_their_cutter_times_meet_dll(name, n, j, c_k, t_k, t_d):
    p = problem(name, ['parachute.shock_factor="computed"', f"inflation.fill_constant={n}",
                       f"inflation.fill_exponent={j}", f"inflation.overinflation={c_k}",
                       f"inflation.overinflation_time={t_k}", f"inflation.deployment_time={t_d}"])
    d = design(p)
    assume(d.inflation.converged and d.operating_stages > 0)
    _assert_reflight_within_dll(d, "time")


def test_given_shock_factor_reports_loads_without_changing_design():
    plain = design(problem("low_g"))
    with_model = design(problem("low_g", ["inflation.fill_constant=8"]))
    assert with_model.stages.drag_area == plain.stages.drag_area
    assert plain.inflation is None and len(with_model.inflation.stages) == 6
    assert with_model.inflation.stages[0].role == "reefed"
    assert [s.role for s in with_model.inflation.stages] == ["reefed", "disreef", "disreef"] * 2


@pytest.mark.slow
def test_json_stage_keys_and_load_model():
    out = cli("design", str(problem_path("rpv_class1")), "--json", "--set",
              'parachute.shock_factor="computed"')
    data = json.loads(out.stdout)
    for st in data["stages"]:
        for key in ("fill_time", "x1", "x1_pflanz", "ballistic_parameter", "mass_ratio",
                    "load_model"):
            assert key in st, key
        assert st["load_model"].startswith("computed")
        assert st["fill_time"] > 0 and 0 < st["x1"] <= 1.01
    assert data["inflation"]["converged"] is True
    plain = cli("design", str(problem_path("rpv_class1")), "--json")
    assert json.loads(plain.stdout)["stages"][0]["load_model"] == "given shock factor X_S = 1.5"


@pytest.mark.slow
def test_every_default_printed():
    out = cli("design", str(problem_path("low_g")), "--set", 'parachute.shock_factor="computed"')
    for key, (value, _, source) in PARAMETER_DEFAULTS.items():
        assert f"{key} = {value:g}" in out.stdout and source in out.stdout, key
    assert "deployment_time = 0 s" in out.stdout
    assert "C_D0 = 0.5439" in out.stdout


BASE = {
    "deployment": {"dynamic_pressure": 748.0, "weight": 4500.0, "altitude": 10000.0},
    "final": {"dynamic_pressure": 50.0, "altitude": 3000.0},
    "limits": {"design_limit_load": 16800.0},
    "parachute": {"shock_factor": "computed"},
    "atmosphere": {"density": 0.001967, "gravity": 32.2},
}


@pytest.mark.parametrize("table, key, value, words", [
    ("inflation", "fill_constant", -1.0, ">= 0"),
    ("inflation", "fill_exponent", 0.0, "in [0.1, 10]"),
    # a tiny j overflowed the fill's time transform (found by the CLI mutation test)
    ("inflation", "fill_exponent", 4.1163135939169757e-212, "in [0.1, 10]"),
    ("inflation", "fill_exponent", 11.0, "in [0.1, 10]"),
    ("inflation", "overinflation", 0.9, ">= 1"),
    ("inflation", "overinflation_time", -0.1, "0 or at least 1e-06 s"),
    ("inflation", "overinflation_time", 2e-16, "0 or at least 1e-06 s"),
    ("inflation", "fill_constant", {"reefed": 8.0}, "reefed and disreef"),
    ("inflation", "fill_constant", [], "at least one"),
    ("inflation", "fill_exponent", "two", "number"),
    ("inflation", "fill_constant", 10**400, ">= 0"),
    ("inflation", "canopy_weight", float("nan"), "finite"),
    ("inflation", "nominal_diameter", -3.0, "positive"),
    ("inflation", "deployment_time", -1.0, "0 or at least 1e-06 s"),
    ("inflation", "deployment_time", 1e-167, "0 or at least 1e-06 s"),
    ("inflation", "deployment_time", "3 ft", "time"),
    ("inflation", "line_stiffness", 0.0, "positive"),
    ("inflation", "colour", 1.0, "unknown key"),
    ("parachute", "shock_factor", "computd", '"computed"'),
    ("limits", "max_snatch_load", 5000.0, "canopy_weight"),
])
def test_bad_inflation_input(table, key, value, words):
    data = {t: dict(v) for t, v in BASE.items()}
    data.setdefault(table, {})[key] = value
    with pytest.raises(ProblemError) as info:
        problem_from_dict(data)
    assert f"[{table}] {key}" in str(info.value) and words in str(info.value)


def test_both_diameter_sources_rejected():
    data = {**BASE, "inflation": {"nominal_diameter": 15.0, "drag_coefficient": 0.55}}
    with pytest.raises(ProblemError, match="not both"):
        problem_from_dict(data)


def test_per_stage_count_checked():
    p = problem("rpv_class1", ["inflation.fill_constant=[8, 4]"])
    with pytest.raises(ProblemError, match="one value per operating stage"):
        design(p)


def test_cli_bad_inflation_is_one_line_exit_2():
    out = cli("design", str(problem_path("rpv_class1")), "--set", "inflation.overinflation=0.5")
    assert out.returncode == 2 and out.stdout == ""
    assert out.stderr.count("\n") == 1 and "[inflation] overinflation" in out.stderr


def test_snatch_load_model_and_limit():
    # F_s = dV sqrt(k m_c m / (m_c + m)) for the given relative speed
    p = problem("rpv_class1", ["inflation.canopy_weight=40.0",
                               "inflation.line_stiffness=20000.0", "inflation.snatch_velocity=60.0",
                               "limits.max_snatch_load=4000.0"])
    d = design(p)
    m_c, m = 40.0 / 32.2, 4500.0 / 32.2
    expected = 60.0 * math.sqrt(20000.0 * m_c * m / (m_c + m))  # 9,736 lbf
    assert d.inflation.snatch["load"] == pytest.approx(expected, rel=1e-12)
    snatch = [c for c in d.constraints if c.name == "max_snatch_load"]
    assert len(snatch) == 1 and not snatch[0].met
    # from the deployment model: pack and pilot chute fall behind the vehicle
    q = problem("rpv_class1", ["inflation.canopy_weight=40.0",
                               "inflation.line_stiffness=20000.0", "inflation.pilot_drag_area=5.0",
                               "inflation.deployment_time=0.3"])
    s = design(q).inflation.snatch
    assert 0.0 < s["relative_speed"] < 300.0 and math.isfinite(s["load"])


def test_deployment_time_delays_line_stretch_and_cutters():
    p = problem("rpv_class1", ["inflation.deployment_time=0.5"])
    d = design(p)
    r = simulate(d, inflation=True)
    assert r.stages[0].t_start == pytest.approx(0.5)  # the deployment_time set above
    assert r.stages[0].t_end == pytest.approx(0.5 + d.stages.t[0], rel=1e-12)
    # the deploying system has only payload drag (none here): it speeds up before opening
    assert d.inflation.stages[0].q_open > d.q0


@pytest.mark.slow
def test_simulate_load_check_flags_overload():
    # X_S = 1.0 given, the inflation with C_k = 1.4 then exceeds DLL: simulate says no (exit 1)
    out = cli("simulate", str(problem_path("low_g")), "--json", "--set",
              "parachute.shock_factor=1.0", "--set", "inflation.overinflation=1.4", "--set",
              "inflation.overinflation_time=0.2")
    assert out.returncode == 1, out.stderr
    check = json.loads(out.stdout)["load_check"]
    assert check["met"] is False and check["basis"].startswith("simulated peak")


def test_opening_loads_of_a_design_directly():
    d = design(problem("rpv_class1"))
    loads = opening_loads(d)  # the defaults, without an [inflation] table
    assert len(loads.stages) == 3 and loads.snatch is None
    assert all(0.5 < s.x1 < 1.01 for s in loads.stages)


def test_closed_form_optimizer_sizes_on_computed_loads():
    from recopt.optimizer import optimize

    p = problem("low_g", ['parachute.shock_factor="computed"', "inflation.fill_constant=8"])
    res = optimize(p, objective="altitude")
    assert res.success, res.message
    loads = res.design.inflation
    assert loads.converged
    # the optimum's own loads: every stage at DLL (load-limited), and the optimizer's X_S
    # per stage are those loads' effective X_S
    xs = res.design.problem.shock_factors(6)
    for s, x in zip(loads.stages, xs):
        assert s.load == pytest.approx(p.design_limit_load, rel=1e-8)
        assert s.shock_factor == pytest.approx(x, rel=1e-9)
    # sized on loads near X_S = 1 instead of the given 1.5: a shorter descent
    given = optimize(problem("low_g"), objective="altitude")
    assert res.design.altitude_loss < given.design.altitude_loss


@pytest.mark.slow
def test_optimizer_limits_hold_on_the_timeline_of_the_fills():
    # RPV, max q0 with computed loads: the altitude-loss limit (7,000 ft, rpv_class1.toml) is
    # active, and the fills make every stage longer and lower than its step opening; the
    # optimum judged on the fills' timeline meets it when flown with the same model
    from recopt.optimizer import optimize

    p = problem("rpv_class1", ['parachute.shock_factor="computed"'])
    res = optimize(p, objective="q0", check=False)
    assert res.success, res.message
    d = res.design
    assert d.feasible, d.violations
    assert d.altitude_loss == pytest.approx(p.max_altitude_loss, rel=1e-6)
    r = _assert_reflight_within_dll(d, "time")
    assert r.stages[-1].altitude_loss <= p.max_altitude_loss * (1.0 + 1e-6)


@pytest.mark.slow
def test_plot_loads_writes_a_png(tmp_path):
    out = tmp_path / "loads.png"
    r = cli("design", str(problem_path("crew_escape")), "--plot-loads", str(out))
    assert r.returncode == 0, r.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    bad = cli("design", str(problem_path("crew_escape")), "--plot-loads",
              str(tmp_path / "loads.txt"))
    assert bad.returncode == 2 and "--plot-loads" in bad.stderr and bad.stdout == ""


def test_opening_force_chart_meets_the_design_point():
    # at the design's own deployment speed each stage's line passes through the load the
    # simulator gives that design (the chart is flights of the same hardware)
    from recopt.inflation import opening_force_chart

    d = design(problem("crew_escape"))
    v0 = math.sqrt(2.0 * d.q0 / d.problem.density)
    chart = opening_force_chart(d, speeds=[0.5 * v0, v0])
    with pytest.warns(UserWarning):  # Mach 0.93 at deployment
        r = simulate(d, inflation=True, ground=None)
    for s, st in zip(chart["stages"], r.stages):
        assert s["force"][1] == pytest.approx(st.peak_load, rel=1e-12)
        assert s["force"][0] < s["force"][1]


@pytest.mark.slow
def test_fixed_point_settles_when_a_stage_could_change_parachute():
    # low g, N = 8: the optimizer's fewest-parachute assignment flips between [5, 3] and
    # [6, 2] with X_S (a stage inflating from zero drag area or from the previous one), and
    # the plain iteration cycles; damping with the assignment kept settles it
    from recopt.optimizer import optimize

    p = problem("low_g", ['parachute.shock_factor="computed"'])
    res = optimize(p, objective="altitude", stages=8, check=False)
    assert res.success, res.message
    assert res.design.inflation.converged
    for s in res.design.inflation.stages:
        assert s.load == pytest.approx(p.design_limit_load, rel=1e-8)


def test_deployment_time_the_closed_form_cannot_represent_is_an_error():
    # crew escape: 7 ft^2 of payload drag takes q from 1,200 to ~700 psf in 0.3 s, so the
    # opening load is below q0 (C_D S)_M/S and Eq. (1) at q0 has no positive X_S for it
    out = cli("design", str(problem_path("crew_escape")), "--set",
              'parachute.shock_factor="computed"', "--set", "inflation.deployment_time=0.3")
    assert out.returncode == 2 and out.stdout == "", out.stderr
    assert "[inflation] deployment_time" in out.stderr and out.stderr.count("\n") == 1


def test_effective_shock_factors_are_the_reported_ones():
    # the fixed point iterates on effective_shock_factors and reports opening_loads: the
    # same fills, so the same numbers to the last bit
    # effective X_S below 1, as the fixed point tries them (a file asks for X_S >= 1)
    d = design(problem("low_g").with_values(shock_factor=(1.0, 0.98, 0.97, 0.96, 0.85, 0.76)))
    xs, loads, q_open, flown = effective_shock_factors(d)
    report = opening_loads(d)
    assert list(xs) == [s.shock_factor for s in report.stages]
    assert list(loads) == [s.load for s in report.stages]
    again = opening_loads(d, flown=flown)
    assert [s.to_dict() for s in again.stages] == [s.to_dict() for s in report.stages]


def test_alpha_root_with_shock_factor_per_stage_is_the_plain_bisection():
    # the procedure's alpha root skips trials it can decide by monotonicity; its answer
    # must be the plain bisection's bit for bit (the computed-load iteration's case: X_S
    # per stage has no closed-form alpha)
    from recopt.core.bisection import bisect
    from recopt.procedure import final_q_load_limited

    for xs in ((1.0, 0.98, 0.97, 0.96, 0.85, 0.76), (1.5, 1.4, 1.3, 1.2, 1.1, 1.0)):
        p = problem("low_g").with_values(shock_factor=xs)
        target = math.log(p.final_q)

        def fn(a):
            return math.log(final_q_load_limited(p, p.deployment_q, [a] * 6)) - target

        lo_positive = fn(0.0) > 0
        plain = bisect(lambda a: (fn(a) > 0) == lo_positive, 0.0, 1.0 - 1e-15, xtol=1e-13,
                       rtol=1e-13).middle
        assert design(p).stages.alpha[0] == plain


@pytest.mark.parametrize("n", [45, 55, pytest.param(80, marks=pytest.mark.slow)])
def test_low_g_long_fills_settle_on_their_own_loads(n):
    # low g with long fills (n = 45..80): the fixed point exists and is isolated (a
    # Newton solve with a finite-difference Jacobian finds it, its J - I nonsingular);
    # the iteration reaches it within its bound, every stage sized to DLL. A stage whose
    # load hardly depends on its own size (slope near 1) must not send a trial X_S out of
    # range, where the procedure refuses it as if it were the file's
    p = problem("low_g", ['parachute.shock_factor="computed"', f"inflation.fill_constant={n}"])
    d = design(p)
    assert d.inflation.converged and d.inflation.iterations <= MAX_ITERATIONS, (
        d.inflation.iterations, d.inflation.change)
    for s in d.inflation.stages:
        assert s.load == pytest.approx(p.design_limit_load, rel=1e-8), (s.stage, s.load)


@pytest.mark.slow
def test_low_g_stage_cut_mid_fill_is_an_answer_with_its_reason():
    # low g, n = 60, j = 1.5: stage 5 (the second parachute's first disreef) fills for 7.1 s
    # and is cut 5.2 s before it is full, so stage 6 opens near stage 5's load whatever its
    # own size: the fixed points found there are not isolated and the iteration does not
    # settle. Exit 1 with that sentence, within the bound
    out = cli("design", str(problem_path("low_g")), "--set", 'parachute.shock_factor="computed"',
              "--set", "inflation.fill_constant=60", "--set", "inflation.fill_exponent=1.5")
    assert out.returncode == 1, out.stderr
    assert f"did not settle in {MAX_ITERATIONS} iterations" in out.stdout
    assert "stage 5 is cut" in out.stdout and "before its canopy has filled" in out.stdout
    assert "a smaller fill_constant" in out.stdout


def test_weighted_optimum_is_ranked_and_valued_on_the_fills_timeline():
    # low g, --objective weighted with computed loads: t_ref and z_ref are the baseline's
    # t_N and z_N flown with its fills (as the design's own t_N and z_N are), the solves
    # get the weights scaled by (closed-form reference / fills' reference) so that the
    # optimizer weighs time against altitude as they fly, and the value reported is the
    # design's on that timeline (definitions: optimizer.result.objective_value; the
    # arithmetic is the same up to its order, so 1e-12)
    from recopt.inflation import computed_optimum
    from recopt.optimizer import optimize
    from recopt.optimizer.result import baseline_refs

    p = problem("low_g", ['parachute.shock_factor="computed"'])
    weights = (1.0, 3.0)
    given = []

    def run(trial, final, w):
        given.append(w)
        return optimize(trial, "weighted", weights=w, check=False, diagnose=False)

    res = computed_optimum(p, run, weights=weights)
    assert res.success, res.message
    base = opening_loads(res.baseline, p.inflation)
    t_ref = sum(s.duration for s in base.stages)
    z_ref = base.deployment_altitude_loss + sum(s.altitude_loss for s in base.stages)
    d = res.design
    assert res.value == pytest.approx(
        weights[0] * d.total_time / t_ref + weights[1] * d.altitude_loss / z_ref, rel=1e-12)
    assert res.baseline_value == sum(weights)
    t_closed, z_closed = baseline_refs(res.baseline)
    assert given[0] == weights  # no fills flown yet
    assert given[-1] == pytest.approx((weights[0] * t_closed / t_ref,
                                       weights[1] * z_closed / z_ref), rel=1e-12)
    # the fills lengthen the baseline, so the references grow
    assert t_ref > t_closed and z_ref > z_closed
    # and through optimize(): the same answer
    again = optimize(p, objective="weighted", weights=weights, check=False, diagnose=False)
    assert again.value == pytest.approx(res.value, rel=1e-12)


def test_computed_optimum_says_what_its_certificate_is_of():
    # low g, min z_N with computed loads: the solves rank the closed form with the last
    # design's fill delays and computed X_S held, so the duality-gap certificate is of that
    # ranking (its value the closed form's z_N), while the value reported is on the fills'
    # timeline, lower by the fills' delay (the closed form opens every canopy at once)
    import re

    from recopt.optimizer import optimize

    p = problem("low_g", ['parachute.shock_factor="computed"'])
    res = optimize(p, objective="altitude", diagnose=False)
    assert res.success and res.certified, res.message
    assert res.check["scope"] == ("the closed form with this design's fill delays and "
                                  "computed X_S per stage held, not the timeline of the fills")
    text = str(res.message)
    assert "that no design with other delays and loads does better is not certified" in text
    # the ranking's value printed in the message is the certificate's (6 digits printed;
    # the certificate's own rtol is 1e-6), and the fills take the design lower than it
    ranked = float(re.search(r"where its value is ([0-9.]+)", text).group(1))
    assert ranked == pytest.approx(res.check["value"], rel=1e-5)
    assert res.value > res.check["value"]


def test_warm_started_designs_are_the_procedures():
    # the fixed point designs its trials with Eq. (19)'s alpha root warm-started from the
    # last trial (Newton's method) instead of the procedure's bisection from [0, 1): the
    # same equation, so the same design to the bisection's tolerance (1e-13 in alpha)
    from recopt.inflation.computed import _WarmDesigns

    p = problem("low_g")
    warm = _WarmDesigns(None)
    trials = [(1.0,) * 6, (0.995, 0.978, 0.967, 0.97, 0.865, 0.802),
              (0.99544, 0.97762, 0.96677, 0.96787, 0.85079, 0.75908)]
    for xs in trials:
        trial = p.with_values(shock_factor=xs)
        got, want = warm(trial), design(trial, checked=False)
        assert warm.alpha is not None  # the warm start applies to this problem
        for name in ("alpha", "drag_area", "q_start", "q_disreef"):
            assert getattr(got.stages, name) == pytest.approx(getattr(want.stages, name),
                                                              rel=1e-12), name
        assert got.parachute == want.parachute
    # a designer's alpha: no root to warm-start, the procedure's design itself
    fixed = p.with_design(alpha=0.7)
    warm = _WarmDesigns(None)
    for xs in trials:
        trial = fixed.with_values(shock_factor=xs)
        assert warm(trial).stages.alpha == design(trial, checked=False).stages.alpha
        assert warm.alpha is None


def test_an_inflation_quantity_beyond_the_magnitude_range_is_refused_by_name():
    # a line-stretch time of 4e152 s made the deployment phase's speed overflow when
    # squared (an internal error, found by test_design_with_a_set_override): the
    # [inflation] quantities obey the problem file's bound on every quantity, 1e100
    r = cli("design", problem_path("rpv_class1"), "--set",
            "inflation.deployment_time=4.255219700267959e+152")
    assert r.returncode == 2 and r.stdout == ""
    assert "[inflation] deployment_time" in r.stderr and "must not exceed 1e+100" in r.stderr, \
        r.stderr


def test_quick_trials_are_the_designed_ones():
    # a middle trial of the fixed point is one compiled call (Newton's method on Eq. (19),
    # the stage columns, the fills, the effective X_S); designed by the procedure's warm
    # start and flown by effective_shock_factors it gives the same numbers, up to rounding
    # (the two alpha roots agree to the last bits: rel 1e-12)
    from recopt.inflation.computed import _WarmDesigns
    from recopt.inflation.model import InflationModel

    p = problem("low_g")
    warm = _WarmDesigns(None, InflationModel())
    warm(p.with_values(shock_factor=(1.0,) * 6))
    for xs in ((0.995, 0.978, 0.967, 0.97, 0.865, 0.802),
               (0.99544, 0.97762, 0.96677, 0.96787, 0.85079, 0.75908)):
        trial = p.with_values(shock_factor=xs)
        quick = warm.quick(trial, trial.shock_factor)
        assert quick is not None
        want, loads, q_open, _ = effective_shock_factors(design(trial, checked=False))
        assert quick.shock_factors == pytest.approx(want, rel=1e-12)
        assert quick.loads == pytest.approx(loads, rel=1e-12)
        assert quick.q_open == pytest.approx(q_open, rel=1e-12)


def test_quick_trial_leaves_a_stage_cut_mid_fill_to_the_designed_one():
    # low g with n = 62: stage 4 reaches its disreef q while it fills, so stage 5 grows
    # from the drag area reached; the compiled trial does not fly that and says so, and
    # the designed trial flies it
    from recopt.inflation.computed import _WarmDesigns

    p = problem("low_g", ['parachute.shock_factor="computed"', "inflation.fill_constant=62"])
    d = design(p)
    cut = d.inflation.stages[3]
    assert cut.duration < cut.fill_time
    assert d.inflation.stages[4].previous_drag_area == cut.end_drag_area < cut.drag_area
    trial = p.with_values(shock_factor=tuple(s.shock_factor for s in d.inflation.stages),
                          computed_shock_factor=False, inflation=None)
    warm = _WarmDesigns(None, p.inflation)
    warm(trial)
    assert warm.alpha is not None
    assert warm.quick(trial, trial.shock_factor) is None


def test_a_limit_only_the_fills_break_is_said_to_be_theirs():
    # docs/inflation.md, "The report's examples with computed loads": the low g design sized on its
    # computed loads loses 8,835 ft with step openings and 9,446 ft flown with its fills; a
    # limit between the two is met by the closed form, broken on the fills' timeline, and
    # the diagnosis says the fills broke it (and says so of no other constraint)
    d = design(problem("low_g", ['parachute.shock_factor="computed"',
                                 "limits.max_altitude_loss=9000"]))
    assert [c.name for c in d.constraints if not c.met] == ["max_altitude_loss"]
    assert [str(m) for m in d.diagnosis if "the fills lengthen" in str(m)] == [
        "altitude loss z_N: the fills lengthen the stages past the limit (the closed form's "
        "step openings met it)"], d.diagnosis


def test_anderson_least_squares_agrees_with_lapack():
    # Anderson's small least squares in floats (normal equations by Cholesky) against
    # LAPACK's SVD solve (numpy.linalg.lstsq) of the problem with its columns scaled to
    # unit length, condition kappa <= 100 here: both err by about kappa^2 times the
    # rounding (2e-12), so rel 1e-10 leaves a margin of 50. The columns scaled apart by
    # 1e-4 and 1e-8, as the iteration's differences shrink, do not change that (Cholesky
    # does not see the scales; lstsq of the unscaled columns does, 2e-8 off here)
    from recopt.inflation.computed import least_squares

    rng = np.random.default_rng(12)
    checked = 0
    for m in (1, 2, 3):
        for scales in ((1.0, 1.0, 1.0), (1.0, 1e-4, 1e-8)):
            for _ in range(10):
                a = rng.normal(size=(6, m)) * np.array(scales[:m])
                b = rng.normal(size=6)
                norms = np.linalg.norm(a, axis=0)
                if np.linalg.cond(a / norms) > 100.0:
                    continue
                want = np.linalg.lstsq(a / norms, b, rcond=None)[0] / norms
                got = least_squares(a.T.tolist(), b.tolist())
                assert got == pytest.approx(want, rel=1e-10), (m, scales, got, want)
                checked += 1
    assert checked >= 40


def test_anderson_least_squares_of_dependent_columns_is_lstsq_minimum_norm():
    # a column that is a multiple of one before it: the normal equations are singular,
    # and the answer is numpy.linalg.lstsq's minimum-norm one, exactly
    from recopt.inflation.computed import least_squares

    first = [1.0, -2.0, 0.5, 3.0, 1.5, -1.0]
    b = [0.3, 0.1, -0.2, 0.4, 0.0, 0.7]
    for columns in ([first, [2.0 * v for v in first]], [first, [0.0] * 6],
                    [first, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0], first]):
        want = np.linalg.lstsq(np.array(columns).T, np.array(b), rcond=None)[0].tolist()
        assert least_squares(columns, b) == want
