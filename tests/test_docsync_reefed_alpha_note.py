"""`[design] last_alpha` without `alpha`: the procedure's note says whether q_F is reached.

docs/design.md: "`[design] last_alpha` without `alpha` solves the equal alpha of the reefed
stages so that the last is as given". The RPV Class I problem (Sec. IV.A: q0 = 748 psf,
W_T = 4,500 lbf, DLL = 16,800 lbf, X_S = 1.5, q_F = 50 psf) with three load-limited stages
and a last alpha of .95 cannot end at q_F: even reefed stages that never disreef on their
own (alpha -> 1) leave the last one at q_DRN = 52.13 psf. The note said "solved so that
... q_DRN = q_F" regardless; the verdict was already infeasible.
"""

from helpers import cli

PROBLEM = """\
[deployment]
dynamic_pressure = 748
weight = 4500
altitude = 10000
[final]
dynamic_pressure = 50
altitude = 3000
[limits]
design_limit_load = 16800
[parachute]
shock_factor = 1.5
[design]
operating_stages = 3
last_alpha = {last}
"""


def _design(tmp_path, last):
    path = tmp_path / "rpv_last_alpha.toml"
    path.write_text(PROBLEM.format(last=last))
    run = cli("design", path)
    note = next(x for x in run.stdout.splitlines() if "of the 2 reefed stages" in x)
    return run, note.strip()


def test_an_unreachable_q_f_is_not_called_reached(tmp_path):
    run, note = _design(tmp_path, 0.95)
    assert run.returncode == 1
    assert "q_DRN = q_F" not in note, note
    # the q the stages end at, with the report's own psf: 52.13 as the constraint table shows
    assert "no equal alpha in [0, 1) of the 2 reefed stages ends at q_F" in note, note
    assert "q_DRN = 52.13 psf at alpha 1.0000" in note, note


def test_a_reached_q_f_keeps_its_note(tmp_path):
    _, note = _design(tmp_path, 0.99)
    assert note == ("- equal alpha = 0.9948 of the 2 reefed stages, solved so that with the "
                    "last alpha_N = 0.99 q_DRN = q_F (Eq. 19)"), note
