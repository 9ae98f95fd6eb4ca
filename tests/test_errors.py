"""One error type for the library; the CLI maps it to one line and exit 2, a bug to exit 3."""

import json
import re

import pytest

import recopt.problem
from helpers import problem_path
from recopt import ProblemError, RecoptError
from recopt.cli import main
from recopt.errors import UnitError
from recopt.util.labels import LABEL_MAX_CHARS, VALUE_MAX_CHARS, shorten

RPV = str(problem_path("rpv_class1"))


def test_every_error_is_a_recopt_error_and_a_value_error():
    from recopt.problem import ProblemError as from_problem
    from recopt.units import UnitError as from_units

    assert from_problem is ProblemError and from_units is UnitError
    assert issubclass(ProblemError, RecoptError) and issubclass(UnitError, RecoptError)
    assert issubclass(RecoptError, ValueError)
    exc = ProblemError("[deployment] weight", -1.0, "must be a positive weight [lbf]")
    assert str(exc) == "[deployment] weight = -1.0: must be a positive weight [lbf]"
    assert (exc.key, exc.value, exc.exit_code) == ("[deployment] weight", -1.0, 2)


def test_a_huge_value_is_quoted_short_on_one_line():
    exc = ProblemError("[problem] name", "x\n" * 10_000_000, "must be a string")
    assert len(str(exc)) < VALUE_MAX_CHARS + 60 and "\n" not in str(exc)
    assert "…" in str(exc)
    # str() of an integer past Python's digit limit raises: the message still forms
    assert "too long to show" in str(ProblemError("k", 10**5000, "a number"))


def test_shorten():
    assert shorten("RPV class 1") == "RPV class 1"
    long = shorten("a" * 1000)
    assert len(long) == LABEL_MAX_CHARS and long.endswith("…")
    assert shorten("two\nlines\x00") == "two lines "


def test_cli_bad_input_is_one_line_exit_2_nothing_on_stdout(capsys):
    assert main(["design", RPV, "--set", "deployment.weight=-5"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1
    assert err.startswith("recopt: error:") and "[deployment] weight" in err and "-5" in err


def test_cli_usage_error_is_one_line_exit_2(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["design", RPV, "--units", "furlongs"])
    assert exc.value.code == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and "--units" in err and "--help" in err


def _boom(*args, **kwargs):
    raise TypeError("forced by the test")


@pytest.mark.parametrize("debug", [False, True])
def test_an_unexpected_exception_is_an_internal_error_exit_3(monkeypatch, capsys, debug):
    monkeypatch.setattr(recopt.problem, "load_problem", _boom)
    monkeypatch.delenv("RECOPT_DEBUG", raising=False)
    argv = (["--debug"] if debug else []) + ["design", RPV]
    assert main(argv) == 3
    out, err = capsys.readouterr()
    assert out == ""
    assert "internal error" in err and "TypeError: forced by the test" in err
    assert "report" in err
    if debug:
        assert "Traceback" in err
    else:
        assert "Traceback" not in err and err.count("\n") == 1


def test_recopt_debug_variable_shows_the_traceback(monkeypatch, capsys):
    monkeypatch.setattr(recopt.problem, "load_problem", _boom)
    monkeypatch.setenv("RECOPT_DEBUG", "1")
    assert main(["design", RPV]) == 3
    assert "Traceback" in capsys.readouterr().err


def test_keyboard_interrupt_is_exit_130(monkeypatch, capsys):
    def interrupt(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(recopt.problem, "load_problem", interrupt)
    assert main(["design", RPV]) == 130
    assert capsys.readouterr().err == "recopt: interrupted\n"


@pytest.mark.parametrize("content, words", [
    (b"\xff\xfe[deployment]\n", "not UTF-8"),
    (b"a = " + b"[" * 100_000, "too deeply"),
    (b"a = 1" + b"0" * 5000, "not valid TOML"),
    (b"[deployment\n", "not valid TOML"),
])
def test_unreadable_files_are_one_line_naming_the_file(tmp_path, capsys, content, words):
    bad = tmp_path / "bad.toml"
    bad.write_bytes(content)
    assert main(["design", str(bad)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and words in err and "bad.toml" in err


@pytest.mark.parametrize("override, key", [
    ("deployment.altitude=nan", "[deployment] altitude"),
    ("deployment.weight=inf", "[deployment] weight"),
    ("limits.design_limit_load=-inf", "[limits] design_limit_load"),
    ("parachute.shock_factor=nan", "[parachute] shock_factor"),
    ("limits.min_drag_area_ratio=nan", "[limits] min_drag_area_ratio"),
    ("design.alpha=[0.5, nan]", "[design] alpha"),
    ("atmosphere.gravity=nan", "[atmosphere] gravity"),
    ("atmosphere.density=inf", "[atmosphere] density"),
    ("deployment.weight=1" + "0" * 400, "[deployment] weight"),
    ("parachute.shock_factor=1" + "0" * 400, "[parachute] shock_factor"),
    ("limits.max_operating_stages=1" + "0" * 400, "[limits] max_operating_stages"),
    ("deployment.weight=' '", "[deployment] weight"),
    ("deployment.weight='\u00b5'", "[deployment] weight"),
    ("deployment.dynamic_pressure='('", "[deployment] dynamic_pressure"),
    ("deployment.weight='10**10**10 lbf'", "[deployment] weight"),
    ("deployment.altitude='9**9**9 ft'", "[deployment] altitude"),
    ("deployment.altitude=" + "[" * 100_000, "--set"),
])
def test_non_finite_and_unreadable_values_are_one_line_naming_the_key(capsys, override, key):
    assert main(["design", RPV, "--set", override]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and key in err, err


def _named(tmp_path, size):
    huge = tmp_path / "huge.toml"
    text = problem_path("rpv_class1").read_text()
    assert "\nname = " in text
    huge.write_text(re.sub(r"\nname = .*\n", f'\nname = "{"N" * size}"\n', text))
    return str(huge)


CAPPED = "N" * (LABEL_MAX_CHARS - 1) + "…"


@pytest.mark.slow
def test_a_long_problem_name_is_capped_in_every_output(tmp_path, capsys):
    huge = _named(tmp_path, 1_000_000)
    for argv in (["design", huge], ["design", huge, "--stages", "all"]):
        assert main(argv) in (0, 1)
        out = capsys.readouterr().out
        assert len(out) < 20_000 and CAPPED in out and "N" * LABEL_MAX_CHARS not in out
    assert main(["design", huge, "--json"]) in (0, 1)
    assert json.loads(capsys.readouterr().out)["problem"] == CAPPED


@pytest.mark.slow
def test_a_20_mb_problem_name_is_capped(tmp_path, capsys):
    assert main(["design", _named(tmp_path, 20_000_000)]) in (0, 1)
    out = capsys.readouterr().out
    assert len(out) < 20_000 and CAPPED in out


def test_a_problem_name_is_one_short_line():
    from recopt.problem import Problem

    p = Problem(deployment_q=748.0, weight=4500.0, deployment_altitude=10000.0, final_q=50.0,
                design_limit_load=16800.0, density=0.002, name="a\nb" + "c" * 500)
    assert p.name.startswith("a b") and len(p.name) == LABEL_MAX_CHARS


def test_a_solver_that_cannot_finish_is_exit_1_with_one_line(monkeypatch, capsys):
    from recopt.errors import SolverError

    def fails(*args, **kwargs):
        raise SolverError("LSODA failed during the inflation: excess work done")

    monkeypatch.setattr(recopt.problem, "load_problem", fails)
    assert main(["design", RPV]) == 1
    out, err = capsys.readouterr()
    assert out == "" and err == ("recopt: no answer: LSODA failed during the inflation: "
                                 "excess work done\n")
    assert issubclass(SolverError, RecoptError)
