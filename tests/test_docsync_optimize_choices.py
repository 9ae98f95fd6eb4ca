"""`recopt optimize`'s line on the [design] choices names what the optimizer chooses.

docs/optimize.md (Decision variables): alpha always, each stage's drag area with `--free
drag_area`, the deployment q0 with `--free q0` and always for `--objective q0`.
problems/rpv_class1.toml has [design] choices that only `recopt design` reads, so the line is
printed; it must not call q0 given when the optimizer moves it.
"""

import pytest

from helpers import cli


def _choices_line(*options):
    out = cli("optimize", "problems/rpv_class1.toml", *options).stdout
    return next(x for x in out.splitlines() if x.startswith("[design]"))


@pytest.mark.parametrize("options", [("--objective", "q0"), ("--free", "q0")],
                         ids=["objective q0", "free q0"])
def test_a_free_q0_is_not_called_given(options):
    line = _choices_line(*options)
    assert "given q0" not in line, line
    assert line.endswith("optimize chooses the alphas and q0 itself"), line


def test_free_drag_areas_are_named():
    line = _choices_line("--free", "alpha,drag_area")
    assert line.endswith("optimize chooses the alphas and the drag areas at the given "
                         "q0 = 748.00 psf"), line
