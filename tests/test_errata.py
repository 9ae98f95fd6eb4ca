"""The report's printed equations that slipped (docs/errata.md), each against the form that
agrees with the rest of the report. The numeric slips of the worked examples are tested in
tests/test_report_examples.py (docs/errata.md names each test)."""

import math

import pytest

from helpers import problem
from recopt.core import staging
from recopt.procedure import design

# Sec. IV.A RPV: W_T = 4,500 lbf, X_S = 1.5, DLL = 16,800 lbf, q0 = 748 psf (problem file)
W, XS, DLL, Q0 = 4500.0, 1.5, 16800.0, 748.0


@pytest.fixture(scope="module")
def rpv():
    return design(problem("rpv_class1"))


def test_eq4_denominator_is_the_stage_own_terminal_q(rpv):
    # Eq. (4) as printed divides by q_DR(n-1) - q_T1; the List of Symbols (and Eq. 5, which
    # builds every stage) use q_Tn. Stage 2 of the RPV design has alpha = .77 (the file's).
    s = rpv.stages
    own = staging.alpha_from_q(s.q_start[1], s.q_terminal[1], s.q_disreef[1])
    printed = (s.q_start[1] - s.q_disreef[1]) / (s.q_start[1] - s.q_terminal[0])
    assert own == pytest.approx(0.77, rel=1e-12)
    assert abs(printed - 0.77) > 0.1, printed  # q_T1 gives another alpha


def test_eq17_last_terminal_q_starts_from_q0():
    # Eq. (17) prints q_s, a symbol the report never defines; with q_o (as Eqs. 14-16 have)
    # it is the last stage's terminal q of the stage sequence
    n, alpha = 3, 0.8
    seq = staging.stage_sequence(Q0, [alpha] * n, W, DLL, [XS] * n, 0.002, 32.2)
    eq17 = staging.equal_alpha_terminal_q(n, Q0, alpha, W, XS, DLL)
    assert eq17 == pytest.approx(float(seq.q_terminal[-1]), rel=1e-12)


def test_eq26_denominator_bracket_has_the_minus_one():
    # Eq. (26): DAR of a parachute stage = r^(N_max - 1) / r^(N_min - 1), r = 1 + alpha (W X/DLL
    # - 1) (Eq. 19's ratio, as in its numerator); the printed denominator drops the "- 1".
    # Stages 2..4 of a 5-stage equal-alpha sequence form one parachute stage here.
    alpha, n = 0.7, 5
    seq = staging.stage_sequence(Q0, [alpha] * n, W, DLL, [XS] * n, 0.002, 32.2)
    ratio = float(seq.drag_area[1] / seq.drag_area[3])  # (C_D S)_R2 / (C_D S)_R4
    r = staging.decay_ratio(alpha, W, XS, DLL)
    assert r ** 4 / r ** 2 == pytest.approx(ratio, rel=1e-12)  # N_max = 5, N_min = 3
    printed = r ** 4 / (1.0 + alpha * W * XS / DLL) ** 2
    assert abs(printed / ratio - 1.0) > 0.5


def test_eq50_with_alpha1_throughout_is_the_stage_time():
    # Eq. (50), the time of stage 1, prints alpha in (1 - alpha) DLL/(W X_S1) and alpha_1
    # beside it; with alpha_1 in both places it is the stage-1 time the sequence flies
    # (Eq. 46); with another alpha in the first place it is not
    a1, rho, g = 0.75, 0.002, 32.2
    seq = staging.stage_sequence(Q0, [a1, 0.9, 0.9], W, DLL, [XS] * 3, rho, g)
    k = DLL / (W * XS)

    def eq50(alpha, alpha_1):
        inner = math.sqrt((1.0 - alpha) * k + alpha_1)
        return (1.0 / (2.0 * g) * math.sqrt(2.0 * W / (rho * float(seq.drag_area[0])))
                * math.log((math.sqrt(k) - 1.0) / (math.sqrt(k) + 1.0)
                           * (inner + 1.0) / (inner - 1.0)))

    assert eq50(a1, a1) == pytest.approx(float(seq.dt[0]), rel=1e-12)
    assert abs(eq50(0.5, a1) / float(seq.dt[0]) - 1.0) > 0.1
