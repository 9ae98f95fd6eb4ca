"""`recopt optimize` names the [design] choices only `recopt design` reads.

problems/rpv_class1.toml backs q0 off to 384.98 psf under `recopt design` (deployment_q =
"final_drag_area", Sec. IV.A); the optimizer keeps the given 748 psf and chooses the
alphas itself, so its answer is of another system and the text must say so.
"""

from helpers import cli


def test_backed_off_q0_and_fixed_alphas_are_named():
    out = cli("optimize", "problems/rpv_class1.toml").stdout
    line = next(x for x in out.splitlines() if x.startswith("[design]"))
    assert 'alpha = 0.77, last_alpha = "final", deployment_q = "final_drag_area"' in line
    assert "read by `recopt design` only" in line and "q0 = 748.00 psf" in line


def test_dar_areas_are_named_and_files_without_choices_get_no_line():
    out = cli("optimize", "problems/crew_escape.toml").stdout
    assert '[design] drag_areas = "dar":' in out
    # low g: only the stage count and the parachute split, which the optimizer reads;
    # the AFFDL file: hardware, the optimizer's baseline and start
    for name in ("low_g", "rpv_class1_affdl"):
        lines = cli("optimize", f"problems/{name}.toml").stdout.splitlines()
        assert not any(x.startswith("[design]") for x in lines)
