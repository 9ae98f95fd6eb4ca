"""optimize --robust names the terminal q it shows with the payload's drag in it.

The walk's air-launched store (508 lbf, 0.22 ft^2 of payload drag) flown level by its
trajectory q0 optimum, whose last canopy is 42.67 ft^2: "the last canopy's terminal q W_T /
(C_D S)_N = 11.84 psf", but 508 / 42.67 is 11.91 psf; 11.84 is 508 / (42.67 + 0.22).
"""

from __future__ import annotations

from types import SimpleNamespace


def _design(last):
    return SimpleNamespace(stages=SimpleNamespace(drag_area=[1.28, last]))


def test_the_formula_names_the_payload_drag_it_holds():
    from recopt.montecarlo.robust import _never_reached

    problem = SimpleNamespace(weight=508.0, payload_drag_area=0.22, final_q=12.0)
    text = str(_never_reached(problem, _design(42.67), "altitude"))
    q_t = 508.0 / (42.67 + 0.22)
    assert f"terminal q W_T / ((C_D S)_N + (C_D S)_M/S) = {q_t:.4g} psf" in text, text
    assert f"{q_t:.4g}" == "11.84"


def test_without_payload_drag_the_formula_is_the_canopys():
    from recopt.montecarlo.robust import _never_reached

    problem = SimpleNamespace(weight=508.0, payload_drag_area=0.0, final_q=12.0)
    text = str(_never_reached(problem, _design(42.67), "altitude"))
    assert f"terminal q W_T / (C_D S)_N = {508.0 / 42.67:.4g} psf" in text, text
