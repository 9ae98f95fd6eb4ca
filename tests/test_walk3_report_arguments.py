"""build_report's arguments from Python: a missing file raised FileNotFoundError, a
folder IsADirectoryError, None TypeError (the file was read before load_problem checked
it); one override string was read a character at a time; units "imperial" built a
report labelled so; simulate={"bogus": 1} raised TypeError and a string ValueError; an
envelope_over string ValueError. Each is refused by name before any work."""

import pytest

import recopt
from helpers import problem_path
from recopt.output.report import build_report

RPV = problem_path("rpv_class1")


@pytest.mark.parametrize("path, match", [
    (None, r"^path = None: a problem file's path"),
    ("no_such_file.toml", r"^\(file\) = 'no_such_file\.toml': cannot be read: No such file"),
    (RPV.parent, r"cannot be read: Is a directory"),
], ids=["None", "missing", "folder"])
def test_a_path_that_cannot_be_read_is_refused(path, match):
    with pytest.raises(recopt.ProblemError, match=match):
        build_report(path, envelope_over=None)


@pytest.mark.parametrize("kwargs, match", [
    ({"overrides": "design.alpha=0.7"}, r"^overrides = 'design\.alpha=0\.7': a list of"),
    ({"units": "imperial"}, r"^units = 'imperial': 'report' or 'si'$"),
    ({"simulate": {"bogus": 1}}, r"^simulate = \{'bogus': 1\}: a dict of settings, each one "
                                 r"of dive_angle"),
    ({"simulate": "dive_angle=45"}, r"^simulate = 'dive_angle=45': a dict of settings"),
    ({"envelope_over": "altitude=1:2:3"}, r"^envelope_over = 'altitude=1:2:3': a list of"),
], ids=["overrides", "units", "simulate-key", "simulate-str", "envelope-str"])
def test_a_bad_argument_is_refused_by_name(kwargs, match):
    with pytest.raises(recopt.ProblemError, match=match):
        build_report(RPV, **{"envelope_over": None, **kwargs})
