"""recopt montecarlo --model trajectory --atmosphere standard warns of the Mach number its
flights start at.

The walk's air-launched store released level at its trajectory q0 optimum, 1,982 psf from
3,000 ft: `recopt optimize --model trajectory` warns of its re-flight's Mach 1.222 (the
standard atmosphere's density at ALT_0), while `recopt montecarlo` of the same hardware in
the same atmosphere warned "Mach 1.194 (at deployment)", the design density's (the mean of
ALT_0 and ALT_F), which none of its flights flies.
"""

from __future__ import annotations

import math

from recopt.core.atmosphere import density, speed_of_sound
from recopt.simulator.inputs import DEFAULT_MACH_WARNING, mach_warning_text

STORE = """\
[problem]
name = "air-launched store"

[deployment]
dynamic_pressure = 1982.08
weight = 508
altitude = 3000

[final]
dynamic_pressure = 12
altitude = 0

[limits]
design_limit_load = 4000
max_operating_stages = 4

[parachute]
shock_factor = 1.4
payload_drag_area = 0.22
"""


def _warnings(tmp_path, capsys, *options):
    from recopt.cli import main

    path = tmp_path / "store.toml"
    path.write_text(STORE)
    capsys.readouterr()
    assert main(["montecarlo", str(path), "--samples", "4", "--json", *options]) == 0
    return [x for x in capsys.readouterr().err.splitlines() if "Mach" in x]


def test_the_standard_atmosphere_flights_are_warned_of_their_own_mach(tmp_path, capsys):
    (line,) = _warnings(tmp_path, capsys, "--model", "trajectory", "--atmosphere",
                        "standard", "--dive-angle", "0")
    # the speed at q0 in the standard atmosphere at ALT_0 = 3,000 ft over its speed of sound
    mach = math.sqrt(2.0 * 1982.08 / float(density(3000.0))) / float(speed_of_sound(3000.0))
    assert line == "recopt: warning: " + mach_warning_text(
        mach, DEFAULT_MACH_WARNING, "at deployment in the standard atmosphere"), line
    assert f"{mach:.3f}" == "1.222"


def test_the_closed_form_keeps_the_design_density(tmp_path, capsys):
    (line,) = _warnings(tmp_path, capsys)
    # the design density: the standard atmosphere's mean of ALT_0 = 3,000 ft and ALT_F = 0
    rho = 0.5 * (float(density(3000.0)) + float(density(0.0)))
    mach = math.sqrt(2.0 * 1982.08 / rho) / float(speed_of_sound(3000.0))
    assert line == "recopt: warning: " + mach_warning_text(
        mach, DEFAULT_MACH_WARNING, "at deployment"), line
    assert f"{mach:.3f}" == "1.194"
