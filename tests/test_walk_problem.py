"""Walkthrough: problem-file refusals name the key that is out of range."""

from helpers import cli, problem_path

PAYLOAD = problem_path("../docs/examples/payload_si.toml")  # density = "mean"


def test_a_final_altitude_below_the_standard_atmosphere_names_final_altitude():
    # was: "[deployment] altitude = 13123.4: the standard atmosphere covers ...", the
    # deployment altitude, which is inside the tables, for a final altitude that is not
    done = cli("design", PAYLOAD, "--set", "final.altitude=-20000")
    assert done.returncode == 2 and done.stdout == ""
    line, = done.stderr.strip().splitlines()
    assert "[final] altitude = -20000" in line and "-16,000 to 282,000 ft" in line


def test_a_deployment_altitude_above_the_standard_atmosphere_names_deployment_altitude():
    done = cli("design", PAYLOAD, "--set", "deployment.altitude=300000")
    assert done.returncode == 2 and done.stdout == ""
    line, = done.stderr.strip().splitlines()
    assert "[deployment] altitude = 300000" in line and "-16,000 to 282,000 ft" in line
