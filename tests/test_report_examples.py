"""Every number printed in the three worked examples of Section IV, reproduced.

Reference values are the report's (AFFDL-TR-79-3007), each under a comment naming the
section and the line or table it comes from. Tolerances follow the printed digits: half a
unit of the last printed digit where the report's arithmetic is exact, one unit where it
rounded intermediate values by hand (said next to the test). Where ERRATA.md (or our own
check) says the report slipped, the corrected value is tested and the reason given.
"""

import math

import pytest

from helpers import problem
from recopt import design
from recopt.core import staging
from recopt.procedure import stage_count_table

# Sec. IV.A, RPV: the report's data
W1, W2, XS, DLL, RHO_RPV, G = 4500.0, 6000.0, 1.5, 16800.0, 0.001967, 32.2
Q0, QF = 748.0, 50.0


def half_unit(digits):
    """Half a unit of the last printed decimal."""
    return 0.5 * 10.0 ** (-digits)


def check(name, value, printed, tol):
    assert abs(value - printed) <= tol, (
        f"expected {name} = {printed} within {tol}, got {value:.6g}")


# ---------------------------------------------------------------------------
# Sec. IV.A  Remotely piloted vehicle
# ---------------------------------------------------------------------------


def test_rpv_both_classes_needs_433_stages():
    # Report, Sec. IV.A: "N = ln[50/748] / ln[1 + 1(6000(1.5)/16800 - 1)] = 4.33"
    n = staging.operating_stages(Q0, QF, 1.0, W2, XS, DLL)
    check("N (Classes I + II)", n, 4.33, half_unit(2))


def test_rpv_both_classes_is_infeasible_and_said_so():
    # Report, Sec. IV.A: N = 4.33 > 3: "physically impossible"
    d = design(problem("rpv_both_classes"))
    assert not d.feasible
    assert d.minimum_stages == 5
    assert any(v.startswith("operating stages N") for v in d.violations)
    assert any("needs at least 5 operating stages" in x for x in d.diagnosis)


def test_rpv_class1_stage_count_and_alpha():
    # Report, Sec. IV.A: "N = ln[50/748] / ln[4500(1.5)/16800] = 2.97"
    check("N (Class I)", staging.operating_stages(Q0, QF, 1.0, W1, XS, DLL), 2.97, half_unit(2))
    # Report, Sec. IV.A: alpha = .99 with N rounded up to 3; ERRATA.md: exact value .9932
    a = staging.equal_alpha(Q0, QF, 3, W1, XS, DLL)
    check("alpha", a, 0.99, half_unit(2))
    check("alpha (exact, ERRATA.md)", a, 0.9932, half_unit(4))


def test_rpv_class1_first_cutter_time_5774():
    # Report, Sec. IV.A: t_DR2 = 57.74 s by Eq. (59) with alpha = .99 (ERRATA.md: .99 is
    # what the 57.74 follows from; the exact alpha .9932 gives a longer time)
    seq = staging.stage_sequence(Q0, [0.99] * 3, W1, DLL, XS, RHO_RPV, G)
    check("t_DR2", seq.t[1], 57.74, half_unit(2))
    eq59 = staging.equal_alpha_total_time(2, Q0, 0.99, W1, XS, DLL, RHO_RPV, G)
    assert eq59 == pytest.approx(seq.t[1], rel=1e-12)
    # the design procedure itself (exact alpha) reports the cutter-time violation
    d = design(problem("rpv_class1").with_design(
        alpha=None, last_alpha=None, deployment_q="given"))
    assert d.stages.alpha[0] == pytest.approx(0.99322, abs=5e-6)
    assert d.cutter_time > 57.74
    assert "max_cutter_time" in {c.name for c in d.constraints if not c.met}


@pytest.mark.parametrize(
    "alpha, alpha_n, q0_printed, t_printed, t_tol",
    [
        # Report, Sec. IV.A: "we pick alpha = .8 ... q0 = 352.68 psf" (no time printed)
        (0.80, 0.80, 352.68, None, None),
        # Report, Sec. IV.A: alpha = .8, alpha_N = .95: q0 = 425.99 psf, t_DR2 = 13.80 s. The
        # time was worked by hand with ln[A] rounded to ln[3.44] and other rounded factors;
        # the exact evaluation is 13.794 s, within one unit of the last printed digit.
        (0.80, 0.95, 425.99, 13.80, 0.01),
        # Report, Sec. IV.A: alpha = .75: q0 = 381.03, t_DR2 = 11.13 s (exact 11.138 s: the
        # printed value is truncated, within one unit of the last digit)
        (0.75, 0.95, 381.03, 11.13, 0.01),
        # Report, Sec. IV.A: alpha = .77: q0 = 398.12 psf, t_DR2 = 12.11 s
        (0.77, 0.95, 398.12, 12.11, half_unit(2)),
    ],
)
def test_rpv_trial_steps(alpha, alpha_n, q0_printed, t_printed, t_tol):
    p = problem("rpv_class1", [
        "design.deployment_q=alpha", f"design.alpha={alpha}", f"design.last_alpha={alpha_n}"])
    d = design(p)
    check("q0", d.q0, q0_printed, half_unit(2))
    check("q_DRN", d.final_q, QF, 1e-9)
    if t_printed is not None:
        check("t_DR2", d.stages.t[1], t_printed, t_tol)


def test_rpv_trial_077_altitude_and_drag_areas():
    p = problem("rpv_class1", [
        "design.deployment_q=alpha", "design.alpha=0.77", "design.last_alpha=0.95"])
    d = design(p)
    # Report, Sec. IV.A: z_3 = z_DR2 + dz_3 = 5714 + 2201 = 7915 ft ("exceeds ... by 915 feet")
    check("z_DR2", d.stages.z[1], 5714, half_unit(0))
    check("dz_3", d.stages.dz[2], 2201, half_unit(0))
    check("z_3", d.altitude_loss, 7915, half_unit(0))
    check("excess over 7000 ft", -[c for c in d.constraints
                                   if c.name == "max_altitude_loss"][0].margin, 915, half_unit(0))
    # Report, Sec. IV.A: the two factors of dz_3: u0^2 = 404799 (ft/s)^2 and [.54]^2
    # (u0^2 from the printed q0 = 398.12; the exact 398.116 gives 404,795)
    check("u0^2", 2 * 398.12 / RHO_RPV, 404799, half_unit(0))
    check("r", staging.decay_ratio(0.77, W1, XS, DLL), 0.54, half_unit(2))
    # Report, Sec. IV.A: drag areas by Eqs. (2), (7), (10): 28.13, 52.16, 96.70 ft^2
    for n, printed in enumerate([28.13, 52.16, 96.70]):
        check(f"(CDS)_R{n + 1}", d.stages.drag_area[n], printed, half_unit(2))


def test_rpv_class1_final_design_table():
    d = design(problem("rpv_class1"))
    # Report, Sec. IV.A: q0 = 384.98 psf (Eq. 16 with (CDS)_N = 100 ft^2); summary "385 psf"
    check("q0", d.q0, 384.98, half_unit(2))
    # Report, Sec. IV.A: alpha_N = .925; ERRATA.md: exact .92537
    check("alpha_N", d.stages.alpha[2], 0.92537, half_unit(5))
    # Report, Sec. IV.A final table, exact alpha_N (ERRATA.md: dz_3 = 1844 ft, z_N = 7369 ft,
    # where the report printed 1840 and 7365, computed with alpha_N = .925)
    check("dz_3 (exact alpha_N)", d.stages.dz[2], 1844, half_unit(0))
    check("z_N (exact alpha_N)", d.altitude_loss, 7369, half_unit(0))
    assert not d.feasible and [c.name for c in d.constraints if not c.met] == [
        "max_altitude_loss", "final_altitude"]

    # The printed table itself, with the printed alpha_N = .925
    p = problem("rpv_class1", ["design.last_alpha=0.925"])
    t = design(p).stages
    # Report, Sec. IV.A final table: (CDS)_Rn, dt_n, t_n, dz_n, z_n
    for n, printed in enumerate([29.09, 53.94, 100.00]):
        check(f"(CDS)_R{n + 1}", t.drag_area[n], printed, half_unit(2))
    for n, printed in enumerate([6.87, 5.04, 7.10]):
        check(f"dt_{n + 1}", t.dt[n], printed, half_unit(2))
    # t_n: 6.87, 11.91 to the printed digit; t_3 = 19.01 is the sum of the rounded dt's
    # (6.87 + 5.04 + 7.10); the exact sum is 19.004, within one unit of the last digit.
    check("t_1", t.t[0], 6.87, half_unit(2))
    check("t_2", t.t[1], 11.91, half_unit(2))
    check("t_3", t.t[2], 19.01, 0.01)
    for n, printed in enumerate([3589, 1936, 1840]):
        check(f"dz_{n + 1}", t.dz[n], printed, half_unit(0))
    for n, printed in enumerate([3589, 5525, 7365]):
        check(f"z_{n + 1}", t.z[n], printed, half_unit(0))
    # Report, Sec. IV.A: DAR = 29.09/100 = .291 >= .22; "exceeds it by 365 feet"
    dar = [c for c in design(p).constraints if c.name == "min_drag_area_ratio"][0]
    check("DAR", dar.value, 0.291, half_unit(3))
    assert dar.met
    check("excess", t.z[2] - 7000.0, 365, half_unit(0))


def test_rpv_comparison_table_preliminary_row():
    # Report, Sec. IV.A comparison table, PRELIMINARY DESIGN row: q0 385, (CDS)_R1 29.1,
    # alpha_1 .77, dt_1 6.9, (CDS)_R2 53.9, alpha_2 .77, dt_2 5.0, alpha_N .93, z_N 7365
    d = design(problem("rpv_class1", ["design.last_alpha=0.925"]))
    s = d.stages
    check("q0", d.q0, 385, half_unit(0))
    check("(CDS)_R1", s.drag_area[0], 29.1, half_unit(1))
    check("dt_1", s.dt[0], 6.9, half_unit(1))
    check("(CDS)_R2", s.drag_area[1], 53.9, half_unit(1))
    check("dt_2", s.dt[1], 5.0, half_unit(1))
    # alpha_N = .93 is .925 rounded half-up: the exact .92537 rounds to .93 as well
    check("alpha_N (exact)", design(problem("rpv_class1")).stages.alpha[2],
          0.93, half_unit(2))


# ---------------------------------------------------------------------------
# Sec. IV.B  Low g
# ---------------------------------------------------------------------------

W_LG, RHO_LG, QF_LG = 6000.0, 0.001722, 67.0


def test_low_g_stage_count():
    # Report, Sec. IV.B: ln[67/748] / ln[9000/16800] = -2.41 / -.62 = 3.87
    check("ln(qF/q0)", math.log(QF_LG / Q0), -2.41, half_unit(2))
    check("ln(W X_S/DLL)", math.log(W_LG * XS / DLL), -0.62, half_unit(2))
    check("N", staging.operating_stages(Q0, QF_LG, 1.0, W_LG, XS, DLL), 3.87, half_unit(2))
    # Report, Sec. IV.B: q_F <= W_T / (CDS) = 6000 / (4500/50) = 67 psf (66.67 rounded)
    check("q_F", 6000 / (4500 / 50), 67, half_unit(0))


def test_low_g_n4_intermediate_values():
    # Report, Sec. IV.B: alpha = .98 for N = 4 (Eq. 19)
    a = staging.equal_alpha(Q0, QF_LG, 4, W_LG, XS, DLL)
    check("alpha", a, 0.98, half_unit(2))
    # Report, Sec. IV.B: t_F = sqrt(2(748)/.001722)(.73)(1/64.4) ln[36.03]{...} with alpha = .98;
    # the printed "ln[3603]" lost its decimal point in the text conversion: A = 36.03
    check("sqrt(W X_S/DLL)", math.sqrt(W_LG * XS / DLL), 0.73, half_unit(2))
    check("A", math.exp(staging._log_factor(0.98, W_LG, XS, DLL)), 36.03, half_unit(2))
    # r = 1 + .98(.5357 - 1) = .5450 exactly, printed .55 (rounded half up)
    check("r", staging.decay_ratio(0.98, W_LG, XS, DLL), 0.55, half_unit(2) + 1e-12)
    # ERRATA.md: the exact alpha for N = 4 gives t_F = 96.50 s, z_F = 53,904 ft. (ERRATA.md
    # prints that alpha as .9757; Eq. (19) gives .97554, and it is .97554 that yields the
    # 96.50 s and 53,904 ft quoted there, so the .9757 is a typo in ERRATA.md.)
    check("alpha exact", a, 0.97554, half_unit(5))
    check("t_F exact alpha", staging.equal_alpha_total_time(4, Q0, a, W_LG, XS, DLL, RHO_LG, G),
          96.50, half_unit(2))
    check("z_F exact alpha", staging.equal_alpha_altitude_loss(4, Q0, a, W_LG, XS, DLL, RHO_LG, G),
          53904, half_unit(0))


# Report, Sec. IV.B, the table over N (first printing; the second repeats it with t_F to one
# decimal). ERRATA.md: t_F and z_F were computed with alpha rounded to two decimals; the N_m
# column is |ln DAR| / |ln r| without Eq. (30)'s "+ 1".
LOW_G_TABLE = [
    # N, alpha, t_F, z_F, N_m, M
    (4, 0.98, 101.97, 56653, 2.5, 1.1),
    (5, 0.82, 50.44, 29585, 3.2, 1.2),
    (6, 0.71, 41.52, 24676, 3.8, 1.3),
    (7, 0.63, 37.54, 22385, 4.4, 1.3),
    (8, 0.56, 34.64, 20767, 5.0, 1.3),
    (10, 0.46, 31.48, 18964, 6.3, 1.4),
]


@pytest.mark.parametrize("n, alpha, t_f, z_f, n_m, m", LOW_G_TABLE)
def test_low_g_table_over_n(n, alpha, t_f, z_f, n_m, m):
    check("alpha (Eq. 19)", staging.equal_alpha(Q0, QF_LG, n, W_LG, XS, DLL), alpha, half_unit(2))
    t = staging.equal_alpha_total_time(n, Q0, alpha, W_LG, XS, DLL, RHO_LG, G)
    z = staging.equal_alpha_altitude_loss(n, Q0, alpha, W_LG, XS, DLL, RHO_LG, G)
    # t_F: ERRATA.md says the printed t_F follow from the rounded alphas. z_F does to the
    # foot, and t_F for N = 4 and 7 to the printed 0.01 s; for N = 5, 6, 8, 10 the printed
    # t_F differ from Eq. (59) by 0.006-0.024 s (at most 0.05 %, N = 5), consistent with the
    # report's hand evaluation with rounded factors (r = .62 for .6193 at N = 5 alone moves
    # t_F by 0.03 %). Compared within 0.05 % for that reason.
    assert t == pytest.approx(t_f, rel=5e-4), f"t_F: expected {t_f}, got {t:.4f}"
    # z_F to the printed foot; for N = 6 the exact 24,675.3 prints as 24,675 where the report
    # has 24,676 (its stage table sums rounded dz's, see test_low_g_n6_stage_table): one unit.
    # z_F within one foot (0.004 %): the printed hand values are sometimes truncated
    # (29,585.7 -> 29,585; 20,767.5 -> 20,767) and for N = 6 rounded up from the stage table's
    # rounded dz's (24,675.3 -> 24,676).
    check("z_F", z, z_f, 1.0)
    eq30 = staging.max_stages_per_parachute(0.22, alpha, W_LG, XS, DLL)
    check("N_m (Eq. 30 without its + 1, ERRATA.md)", eq30 - 1.0, n_m, half_unit(1))
    check("M (Eq. 33a)", staging.min_parachute_stages_from_q(Q0, QF_LG, 0.22, alpha, W_LG, XS,
                                                             DLL), m, half_unit(1))


def test_low_g_ideal_limit():
    # Report, Sec. IV.B second table, N -> infinity row: t_F 23.4 s, z_F 14171 ft, M > 1.6
    check("t_min", staging.ideal_time(Q0, QF_LG, W_LG, DLL, XS, RHO_LG, G), 23.4, half_unit(1))
    check("z_min", staging.ideal_altitude_loss(Q0, QF_LG, W_LG, DLL, XS, RHO_LG, G), 14171,
          half_unit(0))
    check("M (alpha -> 0)", staging.min_parachute_stages_from_q(Q0, QF_LG, 0.22, 0.0, W_LG, XS,
                                                                DLL), 1.6, half_unit(1))


def test_low_g_table_from_the_procedure():
    # recopt design --stages all: the same rows with exact alphas, and the ideal row last
    rows = stage_count_table(problem("low_g"))
    assert [r["N"] for r in rows[:-1]] == list(range(4, 11))
    assert math.isinf(rows[-1]["N"])
    for r in rows[:-1]:
        assert r["alpha"] == pytest.approx(staging.equal_alpha(Q0, QF_LG, r["N"], W_LG, XS, DLL),
                                           rel=1e-12)
        assert r["design"].final_q == pytest.approx(QF_LG, rel=1e-12)
    check("ideal z", rows[-1]["z_F"], 14171, half_unit(0))
    # time and altitude decrease with N and stay above the ideal limit
    z = [r["z_F"] for r in rows]
    assert all(a > b for a, b in zip(z[:-1], z[1:]))


def test_low_g_n6_stage_table():
    # Report, Sec. IV.B stage table for N = 6 (Eqs. 13, 51, 55), computed with alpha = .71
    # (ERRATA.md). The dz column was evaluated from the drag areas rounded to two decimals
    # (e.g. 14.97 for 14.973, 0.02 %), so dz and z are compared within 0.03 %.
    d = design(problem("low_g", ["design.alpha=0.71"]))
    s = d.stages
    table = [
        (14.97, 10.77, 10.77, 8948, 8948),
        (22.34, 8.82, 19.59, 5996, 14944),
        (33.32, 7.22, 26.81, 4020, 18964),
        (49.70, 5.91, 32.72, 2695, 21659),
        (74.15, 4.84, 37.56, 1806, 23465),
        (110.61, 3.96, 41.52, 1211, 24676),
    ]
    for n, (area, dt, t, dz, z) in enumerate(table):
        check(f"(CDS)_R{n + 1}", s.drag_area[n], area, half_unit(2))
        check(f"dt_{n + 1}", s.dt[n], dt, half_unit(2))
        # the printed t_n are sums of the printed (rounded) dt's: n rounding errors add up
        assert t == pytest.approx(sum(row[1] for row in table[: n + 1]), abs=1e-9)
        check(f"t_{n + 1}", s.t[n], t, (n + 1) * half_unit(2))
        assert s.dz[n] == pytest.approx(dz, rel=3e-4, abs=0.5), f"dz_{n + 1}"
        assert s.z[n] == pytest.approx(z, rel=3e-4, abs=0.5), f"z_{n + 1}"
    # M = 2 parachute stages of N_m = 3 (the report's choice), each within DAR .22
    assert d.stages_per_parachute == [3, 3]
    assert all(c.met for c in d.constraints if c.name == "min_drag_area_ratio")
    # the rounded alpha misses q_F = 67 psf slightly (67.9 psf): recopt says so
    assert d.final_q == pytest.approx(67.88, abs=0.01)
    assert "final_q" in {c.name for c in d.constraints if not c.met}


# ---------------------------------------------------------------------------
# Sec. IV.C  Crew escape (payload drag, Appendix)
# ---------------------------------------------------------------------------

W_CE, DLL_CE, Q0_CE, QF_CE, CDS_M, RHO_CE = 400.0, 12000.0, 1200.0, 250.0, 7.0, 0.002276


def test_crew_escape_staging_feasibility():
    # Report, Sec. IV.C: with alpha = 1, K_1 = .0370, K_2 = .0494, K_1 K_2 = .0018 <= .21
    k1 = staging.decay_factor(1.0, Q0_CE, W_CE, DLL_CE, XS, CDS_M)
    k2 = staging.decay_factor(1.0, Q0_CE * k1, W_CE, DLL_CE, XS, CDS_M)
    check("K_1", k1, 0.0370, half_unit(4))
    check("K_2", k2, 0.0494, half_unit(4))
    # (the product line prints K_2 as .0496, a typo: .0370 x .0494 = .0018 as printed)
    check("K_1 K_2", k1 * k2, 0.0018, half_unit(4))
    check("q_F/q0", QF_CE / Q0_CE, 0.21, half_unit(2))


def test_crew_escape_drag_areas_and_dynamic_pressures():
    # Report, Sec. IV.C: (CDS)_R1 = 12000/(1200 x 1.5) - 7/1.5 = 2.00 ft^2
    a1 = staging.load_limited_drag_area(Q0_CE, DLL_CE, XS, CDS_M)
    check("(CDS)_R1", a1, 2.00, half_unit(2))
    # Report, Sec. IV.C: with alpha = 1, (CDS)_R2 = 175 ft^2
    k1 = staging.decay_factor(1.0, Q0_CE, W_CE, DLL_CE, XS, CDS_M)
    check("(CDS)_R2 alpha=1", staging.load_limited_drag_area(Q0_CE * k1, DLL_CE, XS, CDS_M), 175,
          half_unit(0))
    d = design(problem("crew_escape"))
    s = d.stages
    # Report, Sec. IV.C: DAR-limited (CDS)_RN = 2/.3 = 6.67 ft^2 (ERRATA.md: 6.667)
    check("(CDS)_RN", s.drag_area[1], 2.0 / 0.3, 1e-9)
    check("(CDS)_RN printed", s.drag_area[1], 6.67, half_unit(2))
    # Report, Sec. IV.C: q_DR1 = 706 psf, q_T1 = 44.4 psf, q_T2 = 29.3 psf
    check("q_DR1", s.q_disreef[0], 706, half_unit(0))
    check("q_T1", s.q_terminal[0], 44.4, half_unit(1))
    check("q_T2", s.q_terminal[1], 29.3, half_unit(1))
    # Report, Sec. IV.C: alpha_1 = .4275 and alpha_2 = .6739, computed from the rounded
    # q_DR1 = 706 and q_T2 = 29.3; the exact values are .42760 and .67377, so the printed
    # digits are matched to one unit of the fourth decimal.
    check("alpha_1 (from rounded q's)", staging.alpha_from_q(1200, 44.4, 706), 0.4275,
          half_unit(4))
    check("alpha_2 (from rounded q's)", staging.alpha_from_q(706, 29.3, 250), 0.6739, half_unit(4))
    check("alpha_1", s.alpha[0], 0.4275, 1.5e-4)
    check("alpha_2", s.alpha[1], 0.6739, 1.5e-4)
    # both stages open exactly at the design limit load, q_DRN = q_F
    check("load 1", s.load[0], DLL_CE, 1e-6)
    check("load 2", s.load[1], DLL_CE, 1e-6)
    check("q_DRN", d.final_q, QF_CE, 1e-9)
    # ERRATA.md: with (CDS)_R2 = 6.67 (rounded) the stage-2 load at the printed q_DR1 = 706
    # is 12,005 lbf, 0.05 % over DLL (706 x 17.005 = 12,005.5, printed truncated)
    check("load with 6.67", staging.opening_load(706, 6.67, XS, CDS_M), 12005, 1.0)
    check("overload", staging.opening_load(706, 6.67, XS, CDS_M) / DLL_CE - 1, 0.0005,
          half_unit(4))


def test_crew_escape_k_values():
    # Report, Sec. IV.C: K_1 = .5883 and K_2 = .3540 from the printed alphas, K_2 by the
    # Appendix formula with K_1 in the denominator (ERRATA.md)
    k1 = staging.decay_factor(0.4275, Q0_CE, W_CE, DLL_CE, XS, CDS_M)
    k2 = staging.decay_factor(0.6739, Q0_CE * k1, W_CE, DLL_CE, XS, CDS_M)
    check("K_1", k1, 0.5883, half_unit(4))
    check("K_2", k2, 0.3540, half_unit(4))


def test_crew_escape_time_and_altitude():
    d = design(problem("crew_escape"))
    s = d.stages
    # Report, Sec. IV.C: dt_1 = 3.0687 ln[1.1309] = .38 s
    check("dt_1", s.dt[0], 0.38, half_unit(2))
    pre1 = math.sqrt(Q0_CE / (2 * RHO_CE)) / G * math.sqrt(s.q_terminal[0] / Q0_CE)
    check("3.0687", pre1, 3.0687, half_unit(4))
    check("1.1309 (exact K_1: 1.13093)", math.exp(s.dt[0] / pre1), 1.1309, half_unit(4))
    # Report, Sec. IV.C: dt_2 = 2.4904 ln[1.2889] = .75 s. The printed bracket evaluates to
    # 1.3502, not 1.2889 (a slip in the intermediate value; 2.4904 ln 1.2889 = .63 s), and
    # 2.4904 ln 1.3502 = .748 s = the printed .75 s.
    check("dt_2", s.dt[1], 0.75, half_unit(2))
    pre2 = math.sqrt(Q0_CE / (2 * RHO_CE)) / G * math.sqrt(s.q_terminal[1] / Q0_CE)
    # the printed factor 2.4904 uses the printed K_1 = .5883 (exact .58824)
    check("2.4904", math.sqrt(Q0_CE / (2 * RHO_CE)) / G * math.sqrt(
        staging.load_ratio(Q0_CE * 0.5883, W_CE, DLL_CE, XS, CDS_M) * 0.5883), 2.4904,
        half_unit(4))
    check("bracket (exact K's)", math.exp(s.dt[1] / pre2), 1.3499, half_unit(4))
    c1 = math.sqrt(staging.load_ratio(Q0_CE * 0.5883, W_CE, DLL_CE, XS, CDS_M) ** -1)
    c2 = math.sqrt(0.3540 * staging.load_ratio(Q0_CE * 0.5883, W_CE, DLL_CE, XS, CDS_M) ** -1)
    printed_bracket = (c1 - 1) / (c1 + 1) * (c2 + 1) / (c2 - 1)
    check("bracket (printed K's)", printed_bracket, 1.3502, half_unit(4))
    check("2.4904 ln(1.3502)", 2.4904 * math.log(printed_bracket), 0.75, half_unit(2))
    # Report, Sec. IV.C: dt_F = .38 + .75 = 1.13 s (sum of rounded values; exact 1.125 s),
    # summary "1.1 seconds"
    check("t_F", d.total_time, 1.13, 0.01)
    check("t_F summary", d.total_time, 1.1, half_unit(1))
    # Report, Sec. IV.C: dz_1 = 606.44 ln[1.7468] = 338 ft
    check("dz_1", s.dz[0], 338, half_unit(0))
    check("606.44", s.q_terminal[0] / (RHO_CE * G), 606.44, half_unit(2))
    # 1.7468 is from K_1 = .5883 (rounded); exact K_1 = .58824 gives 1.7471
    check("1.7468", 1.0 / (1.0 - s.alpha[0]), 1.7468, 5e-4)
    # Report, Sec. IV.C: dz_2 = 399.40 ln[3.0670] = 448 ft, where 3.0670 follows from the
    # rounded K_2 = .3540; the exact design (K_2 = 250/705.88 = .35417) gives 447.35 ft,
    # and the report's own alpha_2 = .6739 gives 447.55 ft, which prints as 448.
    # 399.40 is q0/(rho g) W X_S K_1/(DLL + q0 K_1 (CDS)_M/S (X_S - 1)) with the printed
    # K_1 = .5883; the exact design's q_T2/(rho g) is 399.36
    check("399.40", Q0_CE / (RHO_CE * G) * 0.5883 * staging.load_ratio(
        Q0_CE * 0.5883, W_CE, DLL_CE, XS, CDS_M), 399.40, half_unit(2))
    check("399.36", s.q_terminal[1] / (RHO_CE * G), 399.36, half_unit(2))
    check("dz_2 exact", s.dz[1], 447.35, half_unit(2))
    check("dz_2 with alpha_2 = .6739",
          staging.stage_altitude(s.q_terminal[1], 0.6739, RHO_CE, G), 448, half_unit(0))
    # Report, Sec. IV.C: dz_F = 338 + 448 = 786 ft
    check("z_F", d.altitude_loss, 786, half_unit(0))
    assert d.feasible, d.violations
