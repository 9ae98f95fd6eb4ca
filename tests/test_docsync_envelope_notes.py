"""`recopt envelope --no-optimal` says which designs it solves, and only those.

docs/batch-runs.md: `--no-optimal` leaves out the optimizer. The header note that names the
envelope's designs must then name the equal-alpha design alone, not an optimal design whose
column the table does not have.
"""

from helpers import cli


def _notes(*options):
    run = cli("envelope", "problems/rpv_class1.toml", "--over", "altitude=5000:20000:2",
              *options)
    assert run.returncode == 0, run.stderr
    return run.stdout.split("\n\n")[0]


def test_no_optimal_names_no_optimal_design():
    notes = _notes("--no-optimal")
    assert "optimal q0" not in notes and "recopt optimize" not in notes, notes
    assert "equal alpha: the report's procedure" in notes, notes
    # the file's existing canopy is still not imposed, on the one design there is
    assert "an existing final canopy is not imposed" in notes, notes


def test_with_the_optimizer_both_designs_are_named():
    notes = _notes()
    assert "optimal: recopt optimize --objective q0, best N" in notes, notes
    assert "an existing final canopy is not imposed on either" in notes, notes


def test_free_drag_areas_are_named():
    # docs/batch-runs.md: `--free drag_area` frees the optimum's drag areas too
    notes = _notes("--free", "drag_area")
    assert "optimal: recopt optimize --objective q0 --free drag_area, best N" in notes, notes
