"""Walkthrough: ``recopt simulate``'s table compares times from one datum.

Found flying the RPV with ``--set inflation.deployment_time=1``: the flight's "t end"
counts from deployment, the design's "closed t" from line stretch (the cutters' clock), so
the two columns stood 1 s apart at every stage (8.740 against 7.740 s) for a flight that
reproduces the closed form's timeline.
"""

from helpers import cli, problem_path


def _rows(stdout):
    lines = stdout.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("stage  ends by")) + 2
    return [line.split() for line in lines[start:] if line.strip()[:1].isdigit()]


def test_the_closed_forms_times_are_shown_from_deployment_beside_the_flights():
    done = cli("simulate", problem_path("rpv_class1.toml"), "--set",
               "inflation.deployment_time=1")
    assert done.returncode == 0, done.stderr  # q_F reached, every load within DLL
    rows = _rows(done.stdout)
    assert len(rows) == 3
    for row in rows:
        # reference: the closed form's stage ends shifted by the 1 s to line stretch; the
        # flight reproduces them (docs/trajectory.md: to about 2e-10), so to the printed ms
        t_end, closed_t = float(row[2]), float(row[3])
        assert t_end == closed_t, row
    assert "t_N = 21.324 s from deployment" in done.stdout
