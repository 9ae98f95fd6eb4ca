"""recopt optimize --model trajectory warns of an optimum that deploys past Mach 0.8.

The walk's air-launched store (508 lbf, released level at 205 psf from 3,000 ft) has a
trajectory q0 optimum of 1,982 psf: Mach 1.2 at release in the standard atmosphere, and
the command said nothing of it, while the closed-form optimizer warns "the optimum: Mach
..." and recopt simulate of the same hardware warns "Mach ... exceeds 0.8 (stage 1)".
"""

from __future__ import annotations

import math
import warnings
from types import SimpleNamespace

import pytest

from recopt.core.atmosphere import density, speed_of_sound
from recopt.simulator.inputs import DEFAULT_MACH_WARNING, mach_warning_text

#: the walk's store, its q0 raised to the trajectory optimum's (report units)
STORE = """\
[problem]
name = "air-launched store"

[deployment]
dynamic_pressure = {q0}
weight = 508
altitude = 3000

[final]
dynamic_pressure = 12
altitude = 0

[limits]
design_limit_load = 4000
max_operating_stages = 4
min_drag_area_ratio = 0.1
max_cutter_time = 6
max_altitude_loss = 2500

[parachute]
shock_factor = 1.4
payload_drag_area = 0.22
"""


def _store(tmp_path, q0):
    path = tmp_path / "store.toml"
    path.write_text(STORE.format(q0=q0))
    return path


def _flight(tmp_path, q0):
    """The file's design flown level in the standard atmosphere (it reaches the ground,
    which is warned of and does not matter here: its fastest point is the release)."""
    import recopt

    d = recopt.design(recopt.load_problem(_store(tmp_path, q0)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return recopt.simulate(d, dive_angle=0.0, atmosphere="standard")


def test_the_reflight_of_a_supersonic_optimum_is_warned(tmp_path, capsys):
    from recopt.cli.trajopt import _warn_mach

    q0 = 1982.08
    sim = _flight(tmp_path, q0)
    # released level, the store only decelerates: its fastest point is the release, at q0
    # in the standard atmosphere at ALT_0 = 3,000 ft (the simulator starts there exactly)
    mach = math.sqrt(2.0 * q0 / float(density(3000.0))) / float(speed_of_sound(3000.0))
    assert sim.mach_max == pytest.approx(mach, rel=1e-9), (sim.mach_max, mach)
    assert mach > 1.0
    capsys.readouterr()
    _warn_mach(SimpleNamespace(success=True, simulation=sim), "report")
    _, err = capsys.readouterr()
    assert err.splitlines() == [
        "recopt: warning: the optimum's re-flight: "
        + mach_warning_text(sim.mach_max, DEFAULT_MACH_WARNING, "stage 1")], err


def test_no_warning_for_an_answer_that_is_no_optimum(tmp_path, capsys):
    from recopt.cli.trajopt import _warn_mach

    sim = _flight(tmp_path, 1982.08)
    capsys.readouterr()
    _warn_mach(SimpleNamespace(success=False, simulation=sim), "report")
    _warn_mach(SimpleNamespace(success=True, simulation=None), "report")
    assert capsys.readouterr().err == ""


def test_the_command_warns_on_stderr_after_its_answer(tmp_path, capsys, monkeypatch):
    import recopt.trajopt
    from recopt.cli import main
    from recopt.cli import trajopt as command

    sim = _flight(tmp_path, 1982.08)
    # the solve itself is recopt.trajopt's (its own tests): here only what the command
    # does with an optimal answer whose re-flight is supersonic
    answer = SimpleNamespace(success=True, simulation=sim)
    monkeypatch.setattr(recopt.trajopt, "optimize_trajectory", lambda *a, **k: answer)
    monkeypatch.setattr(command, "render_trajectory", lambda result, units: "the answer")
    capsys.readouterr()
    code = main(["optimize", str(_store(tmp_path, 205)), "--model", "trajectory",
                 "--dive-angle", "0", "--atmosphere", "standard", "--objective", "q0"])
    out, err = capsys.readouterr()
    assert code == 0
    assert out == "the answer\n"
    assert err.splitlines()[-1] == (
        "recopt: warning: the optimum's re-flight: "
        + mach_warning_text(sim.mach_max, DEFAULT_MACH_WARNING, "stage 1")), err
