"""recopt envelope notes a largest q0 that deploys above Mach 0.8.

The walk's air-launched store (508 lbf) swept over 500-30,000 ft and 40-500 lbf gave a
largest q0 of 6,192 psf at 30,000 ft for 40 lbf, Mach 3.75 at deployment, with no word,
while `recopt design` of the same point warns of its Mach number on stderr.
"""

from __future__ import annotations

import json
import math
from types import SimpleNamespace

from recopt.core.atmosphere import density, speed_of_sound

#: the walk's store with a sonobuoy-like weight (report units)
STORE = """\
[problem]
name = "air-launched store"

[deployment]
dynamic_pressure = 205
weight = 40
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

PROBLEM = SimpleNamespace(deployment_altitude=3000.0)


def _mach(q0, altitude):
    """The speed at q0 in the standard atmosphere at ALT_0 over its speed of sound."""
    return math.sqrt(2.0 * q0 / float(density(altitude))) / float(speed_of_sound(altitude))


def test_the_note_counts_the_points_and_names_the_fastest():
    from recopt.output.cautions import envelope_mach_note

    # the standard atmosphere is thinner at ALT_0 than the mean density (0.002, the design
    # density of each row), so its speed is the faster one
    rows = [{"deployment.altitude": 500.0, "density": 0.0023, "equal_alpha_q0": 150.0,
             "optimal_q0": 160.0},
            {"deployment.altitude": 30000.0, "density": 0.0016, "equal_alpha_q0": 5124.0,
             "optimal_q0": 6192.49},
            {"deployment.altitude": 20000.0, "density": 0.0019, "equal_alpha_q0": None,
             "optimal_q0": float("nan")}]
    note = str(envelope_mach_note(rows, ["deployment.altitude"], PROBLEM))
    mach = _mach(6192.49, 30000.0)
    assert _mach(160.0, 500.0) < 0.8 < mach
    assert note.startswith(f"the largest q0 deploys above Mach 0.8 at 1 of 3 points (up to "
                           f"Mach {mach:.3f}, at deployment.altitude = 30,000 ft;"), note
    assert "compressibility is not modelled" in note


def test_a_subsonic_envelope_has_no_note():
    from recopt.output.cautions import envelope_mach_note

    rows = [{"deployment.altitude": 500.0, "density": 0.0023, "equal_alpha_q0": 150.0}]
    assert envelope_mach_note(rows, ["deployment.altitude"], PROBLEM) is None
    # outside the standard atmosphere's tables there is no speed of sound to compare with
    rows = [{"deployment.altitude": 300000.0, "density": 1e-9, "equal_alpha_q0": 1e4}]
    assert envelope_mach_note(rows, ["deployment.altitude"], PROBLEM) is None


def test_the_command_prints_it_in_its_notes(tmp_path, capsys):
    from recopt.cli import main

    path = tmp_path / "store.toml"
    path.write_text(STORE)
    code = main(["envelope", str(path), "--over", "altitude=30000:30000:1", "--no-optimal",
                 "--json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0
    (row,) = data["rows"]
    mach = max(_mach(row["equal_alpha_q0"], 30000.0),
               math.sqrt(2.0 * row["equal_alpha_q0"] / row["density"])
               / float(speed_of_sound(30000.0)))
    assert mach > 0.8
    assert (f"the largest q0 deploys above Mach 0.8 at 1 of 1 points (up to Mach {mach:.3f}, "
            f"at deployment.altitude = 30,000 ft;") in data["notes"][-1], data["notes"]
