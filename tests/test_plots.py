"""Plots a reviewer accepts: legends off the data, each stage end labelled once, units on
every axis (SI with units="si"), the binding constraint marked on envelopes."""

import re
import warnings

import pytest

from helpers import problem
from recopt.batch.envelope import EnvelopeResult
from recopt.output.plots import binding_label, envelope_figure, figure_svg, trajectory_figure
from recopt.procedure import design
from recopt.simulator import simulate

UNIT = re.compile(r"\[[^\]]+\]")


@pytest.fixture(scope="module")
def low_g_flights():
    d = design(problem("low_g"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return [simulate(d, dive_angle=a) for a in (90.0, 25.0)]  # cutters at the same times


def _legends_clear_of_axes(fig):
    """True if no figure legend overlaps an axes (drawn once, by Agg)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    r = canvas.get_renderer()
    return not any(lg.get_window_extent(r).overlaps(ax.get_window_extent(r))
                   for lg in fig.legends for ax in fig.axes)


@pytest.mark.slow
@pytest.mark.parametrize("units,length", [("report", "ft"), ("si", "m")])
def test_trajectory_figure(units, length, low_g_flights):
    fig = trajectory_figure(low_g_flights, units)
    axes = fig.axes
    for ax in axes:
        assert UNIT.search(ax.get_ylabel()), ax.get_ylabel()
    assert f"[{length}]" in axes[1].get_ylabel() and "[s]" in axes[2].get_xlabel()
    stage_texts = [t.get_text() for t in axes[0].texts]
    assert len(stage_texts) == len(set(stage_texts)), stage_texts  # each stage end once
    assert "1: cutter" in stage_texts and "4: ground" in stage_texts  # 90 deg lands in 4
    assert not any(ax.get_legend() for ax in axes)  # legends are the figure's, below
    assert fig.legends and _legends_clear_of_axes(fig)


def _envelope():
    rows = []
    for w, base in ((5000.0, 300.0), (7000.0, 150.0)):
        for alt, binding in ((6000.0, "final_altitude,max_altitude_loss"),
                             (10000.0, "max_cutter_time")):
            rows.append({"deployment.altitude": alt, "deployment.weight": w,
                         "equal_alpha_q0": base, "equal_alpha_binding": binding,
                         "optimal_q0": base * 1.1,
                         "optimal_binding": "design_limit_load,final_q,max_cutter_time"})
    return EnvelopeResult(problem="test", keys=["deployment.altitude", "deployment.weight"],
                          rows=rows)


@pytest.mark.slow
def test_envelope_figure_marks_the_binding_constraint():
    fig = envelope_figure(_envelope())
    ax = fig.axes[0]
    titles = {lg.get_title().get_text() for lg in fig.legends}
    assert "binding constraint (marker)" in titles
    entries = {t.get_text() for lg in fig.legends for t in lg.get_texts()}
    assert {"altitude (z_N, ALT_F)", "cutter time"} <= entries
    assert {"weight W_T = 5,000 lbf", "weight W_T = 7,000 lbf"} <= entries
    assert _legends_clear_of_axes(fig)
    assert "[psf]" in ax.get_ylabel() and "[ft]" in ax.get_xlabel()


def test_binding_label_leaves_out_the_staging_constraints():
    assert binding_label("design_limit_load,final_q,max_altitude_loss") == \
        "altitude (z_N, ALT_F)"
    assert binding_label("final_altitude,max_altitude_loss") == "altitude (z_N, ALT_F)"
    assert binding_label("N = 3: alpha -> 1 (Eq. 19)") == "stage count N"
    assert binding_label("final_q") == "staging (q_F, DLL)"


@pytest.mark.slow
def test_svg_is_self_contained():
    svg = figure_svg(envelope_figure(_envelope()))
    assert svg.startswith("<svg") and "<text" not in svg  # glyphs as paths: no font needed
    assert not re.search(r"(href|src)\s*=\s*[\"'](https?:)?//|url\(\s*['\"]?(https?:)?//", svg)
