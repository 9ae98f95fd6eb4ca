"""Bad input gets a clear error naming the key, the value and what is allowed (exit 2)."""


import pytest

from helpers import cli, problem_path
from recopt import ProblemError, load_problem, problem_from_dict
from recopt.cli import main

BASE = {
    "deployment": {"dynamic_pressure": 748.0, "weight": 4500.0, "altitude": 10000.0},
    "final": {"dynamic_pressure": 50.0, "altitude": 3000.0},
    "limits": {"design_limit_load": 16800.0, "min_drag_area_ratio": 0.22},
    "parachute": {"shock_factor": 1.5},
    "atmosphere": {"density": 0.001967, "gravity": 32.2},
}


def with_(table, key, value):
    data = {t: dict(v) for t, v in BASE.items()}
    data.setdefault(table, {})[key] = value
    return data


def without(table, key):
    data = {t: dict(v) for t, v in BASE.items()}
    del data[table][key]
    return data


def test_base_is_valid():
    p = problem_from_dict(BASE)
    assert p.deployment_q == 748.0 and p.density == 0.001967


@pytest.mark.parametrize(
    "data, key, words",
    [
        (with_("limits", "colour", 3), "[limits] colour", "unknown key"),
        (with_("deploymnt", "weight", 3), "[deploymnt]", "unknown table"),
        (with_("deployment", "dynamic_pressure", "35 kg"), "[deployment] dynamic_pressure",
         "expected a pressure"),
        (with_("deployment", "altitude", "3 s"), "[deployment] altitude", "expected a length"),
        (with_("deployment", "dynamic_pressure", "lots"), "[deployment] dynamic_pressure",
         "cannot read"),
        (with_("deployment", "weight", -4500.0), "[deployment] weight", "positive weight"),
        (with_("deployment", "weight", 0.0), "[deployment] weight", "positive weight"),
        (with_("limits", "design_limit_load", 0.0), "[limits] design_limit_load", "positive load"),
        (with_("limits", "design_limit_load", "-3 kN"), "[limits] design_limit_load",
         "positive load"),
        (with_("final", "dynamic_pressure", 748.0), "[final] dynamic_pressure", "below"),
        (with_("final", "dynamic_pressure", 900.0), "[final] dynamic_pressure", "below"),
        (with_("limits", "min_drag_area_ratio", 0.0), "[limits] min_drag_area_ratio", "(0, 1]"),
        (with_("limits", "min_drag_area_ratio", 1.2), "[limits] min_drag_area_ratio", "(0, 1]"),
        (with_("design", "alpha", 1.0), "[design] alpha", "[0, 1)"),
        (with_("design", "alpha", -0.1), "[design] alpha", "[0, 1)"),
        (with_("design", "alpha", [0.5, 1.5]), "[design] alpha", "[0, 1)"),
        (with_("design", "last_alpha", "best"), "[design] last_alpha", '"final"'),
        (with_("design", "deployment_q", "max"), "[design] deployment_q", "one of"),
        (with_("limits", "max_operating_stages", 0), "[limits] max_operating_stages",
         "whole number"),
        (with_("limits", "max_operating_stages", 2.5), "[limits] max_operating_stages",
         "whole number"),
        (with_("parachute", "shock_factor", 0.5), "[parachute] shock_factor", ">= 1"),
        (with_("parachute", "payload_drag_area", -1.0), "[parachute] payload_drag_area",
         "zero or a positive"),
        (with_("atmosphere", "density", "mean of all"), "[atmosphere] density", '"mean"'),
        (with_("limits", "max_time", -2.0), "[limits] max_time", "positive"),
        (without("deployment", "weight"), "[deployment] weight", "required"),
        (without("limits", "design_limit_load"), "[limits] design_limit_load", "required"),
        (with_("design", "deployment_q", "final_drag_area"), "[design] deployment_q",
         "final_drag_area"),
    ],
)
def test_bad_input_names_key_value_and_rule(data, key, words):
    with pytest.raises(ProblemError) as info:
        problem_from_dict(data, source="x.toml")
    message = str(info.value)
    assert info.value.key == key, message
    assert key in message and words in message, message
    assert message.startswith("x.toml: ")


def test_units_are_converted_once_at_reading():
    data = with_("deployment", "dynamic_pressure", "35.8 kPa")
    data["deployment"]["altitude"] = "3048 m"
    data["deployment"]["weight"] = "20 kN"
    data["atmosphere"]["density"] = "1.0137 kg/m^3"
    p = problem_from_dict(data)
    # 1 psf = 47.880259 Pa; 1 ft = 0.3048 m; 1 lbf = 4.4482216 N; 1 slug/ft^3 = 515.3788 kg/m^3
    assert p.deployment_q == pytest.approx(35800 / 47.880259, rel=1e-7)
    assert p.deployment_altitude == pytest.approx(10000.0, rel=1e-12)
    assert p.weight == pytest.approx(20000 / 4.4482216152605, rel=1e-12)
    assert p.density == pytest.approx(1.0137 / 515.378818, rel=1e-6)


def test_mean_density_is_the_reports_rule():
    # Sec. IV.A: rho = (rho_0 + rho_F)/2 = (.001756 + .002177)/2 = .001967 slug/ft^3; the 1976
    # standard atmosphere gives .0017555 at 10,000 ft and .0021752 at 3,000 ft (the report's
    # .002177 differs by 0.08 %, see test_atmosphere), so the mean is .0019653 (0.08 % low).
    data = with_("atmosphere", "density", "mean")
    p = problem_from_dict(data)
    assert p.density_model == "mean"
    assert p.density == pytest.approx(0.001967, rel=1.5e-3)


def test_per_stage_shock_factor_needs_one_per_stage():
    p = problem_from_dict(with_("parachute", "shock_factor", [1.5, 1.4]))
    assert p.shock_factors(2) == [1.5, 1.4]
    with pytest.raises(ProblemError, match="one value per operating stage"):
        p.shock_factors(3)


def test_cli_bad_input_exits_2_and_prints_nothing(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(problem_path("rpv_class1").read_text().replace(
        "weight = 4500.0", "weight = -4500.0"))
    r = cli("design", str(bad), "--json")
    assert r.returncode == 2
    assert r.stdout == ""
    assert "[deployment] weight" in r.stderr and "-4500" in r.stderr
    assert list(tmp_path.iterdir()) == [bad]


def test_cli_bad_override_and_missing_file():
    r = cli("design", str(problem_path("rpv_class1")), "--set", "design.alpha=1.2")
    assert r.returncode == 2 and "[design] alpha" in r.stderr and r.stdout == ""
    r = cli("design", "no/such/file.toml")
    assert r.returncode == 2 and "cannot be read" in r.stderr
    r = cli("design", str(problem_path("rpv_class1")), "--stages", "zero")
    assert r.returncode == 2 and "--stages" in r.stderr


def test_invalid_toml_is_a_clear_error(tmp_path):
    bad = tmp_path / "broken.toml"
    bad.write_text("[deployment\nweight = 3")
    with pytest.raises(ProblemError, match="not valid TOML"):
        load_problem(bad)
    assert main(["design", str(bad)]) == 2


@pytest.mark.parametrize("dll", [4500 * 1.5, 4000.0])
def test_weight_times_shock_factor_not_below_dll_is_a_clear_error(dll):
    # W_T X_S >= DLL: a load-limited stage would not decelerate (Eq. 6: K >= 1)
    from recopt import design

    p = problem_from_dict(with_("limits", "design_limit_load", dll))
    with pytest.raises(ProblemError, match="DLL must exceed W_T X_S"):
        design(p)


def test_too_heavy_with_per_stage_shock_factors_names_the_load_rule():
    # the W_T X_S >= DLL check uses the largest X_S given, whatever the number of stages
    from recopt import design

    data = with_("parachute", "shock_factor", [1.5, 1.4, 1.3])
    data["deployment"]["weight"] = 12000.0
    with pytest.raises(ProblemError, match="W_T X_S = 18000 lbf is not below DLL"):
        design(problem_from_dict(data))
