"""Computed-load messages in SI under ``--units si``, their report-unit text unchanged.

The walkthrough: ``recopt design FILE --units si`` with computed loads and a long
``[inflation] fill_constant`` refused the fill "of one that reaches 100 ft^2", and a
computed-load iteration that does not settle named its trial's drag area and loads in
ft^2 and lbf, in an otherwise SI output.
"""

from __future__ import annotations

import re
from types import SimpleNamespace

from helpers import problem, problem_path
from recopt.cli import main
from recopt.cli.main import _error_line
from recopt.inflation.computed import _refusal, _unsettled
from recopt.inflation.fill import FillTooLong

#: exact factors (NIST SP 811: 1 ft = 0.3048 m, 1 lbf = 4.4482216152605 N)
M2_PER_FT2 = 0.3048 ** 2
N_PER_LBF = 4.4482216152605
#: the messages print 6 significant digits (":.6g"): half a unit in the 6th digit
PRINTED_RTOL = 5e-6

COMPUTED = ("parachute.shock_factor=computed",)


def _stderr(capsys, name, sets, units):
    args = ["design", str(problem_path(name)), "--units", units]
    for s in sets:
        args += ["--set", s]
    code = main(args)
    out, err = capsys.readouterr()
    assert code == 2 and out == "", (code, out)
    assert len(err.splitlines()) == 1, err
    return err


def _number(pattern, line):
    match = re.search(pattern, line)
    assert match, f"{pattern!r} not in {line!r}"
    return float(match.group(1).replace(",", ""))


def test_a_fill_too_long_names_its_drag_area_in_si(capsys):
    sets = (*COMPUTED, "inflation.fill_constant=10000")
    report = _stderr(capsys, "rpv_class1", sets, "report")
    si = _stderr(capsys, "rpv_class1", sets, "si")
    area = _number(r"of one that reaches (\S+) ft\^2 ", report)
    assert "ft^2" not in si, si
    got = _number(r"of one that reaches (\S+) m\^2 ", si)
    assert abs(got - area * M2_PER_FT2) <= PRINTED_RTOL * got, (got, area)
    # the same line otherwise: only the area and its unit differ
    assert si.replace(f"{got:.6g} m^2", "AREA") == report.replace(f"{area:.6g} ft^2", "AREA")


def test_a_fill_too_slow_to_size_stage_1_names_its_load_and_q0_in_si(capsys):
    # 10 ft^2 of payload drag: 16,135 lbf at q0 = 1,613 psf, just below the DLL (with more,
    # the payload's drag alone exceeds the DLL: the design's verdict, exit 1)
    sets = (*COMPUTED, "inflation.fill_constant=50", "parachute.payload_drag_area=10")
    report = _stderr(capsys, "rpv_class1", sets, "report")
    si = _stderr(capsys, "rpv_class1", sets, "si")
    assert "lbf" not in si and "psf" not in si, si
    load = _number(r"= (\S+) N at q0", si)
    assert abs(load - _number(r"= (\S+) lbf at q0", report) * N_PER_LBF) <= PRINTED_RTOL * load
    q0 = _number(r"at q0 = (\S+) Pa", si)
    assert abs(q0 - _number(r"at q0 = (\S+) psf", report) * N_PER_LBF / 0.3048 ** 2) \
        <= PRINTED_RTOL * q0


def test_an_unsettled_iteration_names_its_drag_area_and_loads_in_si():
    # the iteration's own refusal of a trial fill, built as the iteration builds it (the
    # whole iteration of a fill this long costs seconds of solves)
    p = problem("rpv_class1", COMPUTED)
    refusal = FillTooLong("[inflation] fill_constant", 1000.0, "the fill of stage 2", 49.1,
                          34.7, 640.0)
    flown = SimpleNamespace(shock_factors=(0.5, 0.004946), loads=(8400.0, 6058.0))
    exc = _unsettled(p, 7, (0.01562, 0.01562), flown, _refusal(refusal))
    report, si = _error_line(exc, "report"), _error_line(exc, "si")
    assert report == str(exc)
    assert "at the 640 ft^2 it reaches" in report, report
    assert "the loads 8,400, 6,058 lbf against DLL = 16,800 lbf" in report, report
    assert "stage 2 the lowest at 6,058 lbf" in report, report
    # 640 ft^2 = 59.46 m^2; 8,400, 6,058 and 16,800 lbf = 37,365, 26,947 and 74,730 N
    assert "at the 59 m^2 it reaches" in si, si
    assert "the loads 37,365, 26,947 N against DLL = 74,730 N" in si, si
    assert "stage 2 the lowest at 26,947 N" in si, si
    assert "lbf" not in si and "ft^2" not in si, si
