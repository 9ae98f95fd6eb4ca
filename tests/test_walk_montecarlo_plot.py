"""Walkthrough: the Monte Carlo plot's chances read as the text's.

Found plotting ``recopt montecarlo problems/rpv_class1_affdl.toml --dispersions
problems/dispersions/generic.toml --samples 100000 --plot mc.png``: stage 2's panel said
"P(load > DLL) = 1" (a fraction to 4 significant figures) where the table said 99.9970 %.
"""

import pytest

from helpers import problem, problem_path
from recopt import design
from recopt.cli.montecarlo import load_dispersions_file
from recopt.montecarlo import run_montecarlo


@pytest.mark.slow  # 4,000 flights and a figure: about 0.6 CPU-s
def test_each_panel_title_gives_the_chance_as_the_text_does():
    from recopt.output.plots import montecarlo_figure

    affdl = design(problem("rpv_class1_affdl"))
    dispersions = load_dispersions_file(problem_path("dispersions/generic.toml"))
    r = run_montecarlo(affdl, dispersions, samples=4000, seed=0, workers=0,
                       keep_plot_data=True)
    titles = [ax.get_title() for ax in montecarlo_figure(r).axes[:len(r.stages)]]
    for stage, title in zip(r.stages, titles):
        # the text's P(> DLL) column: the fraction as a percentage to 4 decimals
        assert title == f"stage {stage['stage']}: P(load > DLL) = {stage['p_exceed']:.4%}"
    assert 0.999 < r.stages[1]["p_exceed"] < 1.0  # one flight in 4,000 below DLL: read "1"
