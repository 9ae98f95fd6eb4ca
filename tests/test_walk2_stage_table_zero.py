"""The stage table shows a stage of no length as 0 ft, not -0.

A stage with alpha = 0 disreefs at once: its altitude loss q_T/(rho g) * -ln(1 - 0) is
the float -0.0, which the table printed as "-0".
"""

from __future__ import annotations

from helpers import cli, problem_path


def test_a_stage_of_alpha_zero_loses_zero_feet():
    run = cli("design", problem_path("rpv_class1.toml"), "--set", "design.alpha=0")
    assert run.returncode in (0, 1), run.stderr
    lines = run.stdout.splitlines()
    head = next(i for i, line in enumerate(lines) if line.startswith("stage  chute"))
    first = lines[head + 2].split()  # stage 1: ... dt, t, dz, z
    assert first[:3] == ["1", "1", "0.0000"] and first[-2:] == ["0", "0"], lines[head + 2]
