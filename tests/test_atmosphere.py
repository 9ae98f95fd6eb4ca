"""recopt.core.atmosphere against published 1976 U.S. Standard Atmosphere values.

Source of the table values: U.S. Standard Atmosphere, 1976 (NOAA-S/T 76-1562, NASA-TM-X-74335),
Table I (geometric altitude, SI units): temperature [K], pressure [Pa], density [kg/m^3] and
speed of sound [m/s], printed to 6 (T), 5 (p, rho) and 6 (a) significant figures; the tolerance
of each check is half a unit of the last printed digit. English-unit sea-level values from the
same document's Table II: rho_0 = 2.3769e-3 slug/ft^3, a_0 = 1116.45 ft/s, T_0 = 518.67 R.

The report's own densities (AFFDL-TR-79-3007, Sec. IV: .001756 at 10,000 ft, .002177 at
3,000 ft, .001267 at 20,000 ft, .002242 at 2,000 ft, .002310 at 1,000 ft; printed to 4
significant figures) are checked too; see test_report_densities for the three that disagree.
"""

import math

import numpy as np
import pytest

from recopt.core import atmosphere as atm

FT = 0.3048

# geometric altitude [m]: T [K], p [Pa], rho [kg/m^3], a [m/s]  (NOAA-S/T 76-1562, Table I);
# a = None where the printed speed of sound could not be confirmed from the source at hand
# (a follows from T alone, a = sqrt(1.4 R T), so the T check covers it there)
TABLE_SI = {
    0.0: (288.150, 1.01325e5, 1.2250, 340.294),
    1000.0: (281.651, 8.9876e4, 1.1117, 336.435),
    5000.0: (255.676, 5.4048e4, 0.73643, None),
    11000.0: (216.774, 2.2700e4, 0.36480, 295.154),
    20000.0: (216.650, 5.5293e3, 8.8910e-2, 295.070),
    32000.0: (228.490, 8.8906e2, 1.3555e-2, None),
}


def _half_unit(value, digits):
    """Half a unit of the last of ``digits`` significant figures of ``value``."""
    exponent = math.floor(math.log10(abs(value)))
    return 0.5 * 10.0 ** (exponent - digits + 1)


@pytest.mark.parametrize("alt_m", sorted(TABLE_SI))
def test_table_values_si(alt_m):
    T, p, rho, a = TABLE_SI[alt_m]
    h = alt_m / FT
    assert atm.temperature(h) == pytest.approx(T, abs=5e-4)
    assert atm.pressure(h) * atm.PSF == pytest.approx(p, abs=_half_unit(p, 5))
    assert atm.density(h) * atm.SLUG_PER_FT3 == pytest.approx(rho, abs=_half_unit(rho, 5))
    if a is not None:
        assert atm.speed_of_sound(h) * FT == pytest.approx(a, abs=5e-4)


def test_sea_level_english_units():
    # NOAA-S/T 76-1562, Table II (English units), 0 ft
    assert atm.density(0.0) == pytest.approx(2.3769e-3, abs=5e-8)
    assert atm.speed_of_sound(0.0) == pytest.approx(1116.45, abs=5e-3)
    assert atm.temperature(0.0) * 1.8 == pytest.approx(518.67, abs=5e-3)
    assert atm.pressure(0.0) == pytest.approx(2116.22, abs=5e-3)  # 101325 Pa in lbf/ft^2


@pytest.mark.parametrize("alt_ft,rho", [(10000.0, 0.001756), (20000.0, 0.001267)])
def test_report_densities_that_agree(alt_ft, rho):
    # AFFDL-TR-79-3007 Sec. IV.A (10,000 ft) and IV.B (20,000 ft), 4 significant figures
    assert atm.density(alt_ft) == pytest.approx(rho, abs=5e-7)


@pytest.mark.parametrize("alt_ft,rho,section", [(3000.0, 0.002177, "IV.A/IV.B"),
                                                (2000.0, 0.002242, "IV.C"),
                                                (1000.0, 0.002310, "IV.C")])
def test_report_densities(alt_ft, rho, section):
    """The report's low-altitude densities are 1.1e-6 to 1.9e-6 slug/ft^3 (0.05-0.09 %) above
    the 1976 values, more than their printed rounding (5e-7): 1976 gives .0021752, .0022409
    and .0023081. The report names no table; these differences are the report's, not a fault of
    recopt.core.atmosphere, which matches NOAA-S/T 76-1562 to its printed digits (test above). The
    check records the size of the disagreement."""
    ours = float(atm.density(alt_ft))
    assert abs(ours - rho) > 5e-7, "now agrees to the printed digit: update this note"
    assert ours == pytest.approx(rho, rel=1e-3), f"Sec. {section}: {rho} vs 1976 {ours:.7f}"


def test_mean_density_of_report():
    # Sec. IV.A: (.001756 + .002177) / 2 = .001967; with the 1976 values .0019654 (the 3,000 ft
    # difference above, halved)
    assert atm.mean_density(10000.0, 3000.0) == pytest.approx(0.001967, rel=1e-3)
    assert atm.mean_density(10000.0, 3000.0) == pytest.approx(
        0.5 * (atm.density(10000.0) + atm.density(3000.0)), rel=1e-15)


def test_numpy_arrays_match_floats():
    h = np.array([-1000.0, 0.0, 3000.0, 36089.0, 36200.0, 65617.0, 100000.0, 200000.0])
    for fn in (atm.density, atm.temperature, atm.pressure, atm.speed_of_sound):
        vec = np.asarray(fn(h))
        assert vec.shape == h.shape
        np.testing.assert_allclose(vec, [float(fn(float(x))) for x in h], rtol=1e-15)
    grid = np.linspace(0.0, 80000.0, 50).reshape(5, 10)
    assert np.asarray(atm.density(grid)).shape == (5, 10)


def test_casadi_sx_matches_floats():
    import casadi
    h = casadi.SX.sym("h")
    f = casadi.Function("atm", [h], [atm.density(h), atm.temperature(h), atm.pressure(h),
                                     atm.speed_of_sound(h)])
    for x in (0.0, 3000.0, 11000.0 / FT, 50000.0, 150000.0, 250000.0):
        got = [float(v) for v in f(x)]
        want = [float(fn(x)) for fn in (atm.density, atm.temperature, atm.pressure,
                                        atm.speed_of_sound)]
        np.testing.assert_allclose(got, want, rtol=1e-12)
    # derivative of density (used by optimisers) against a central difference
    df = casadi.Function("drho", [h], [casadi.jacobian(atm.density(h), h)])
    x = 10000.0
    fd = (atm.density(x + 1.0) - atm.density(x - 1.0)) / 2.0
    assert float(df(x)) == pytest.approx(fd, rel=1e-6)


def test_density_decreases_with_altitude():
    h = np.linspace(0.0, 280000.0, 2000)
    assert np.all(np.diff(np.asarray(atm.density(h))) < 0)


def test_the_lowest_layers_give_the_density_below_their_top():
    # layers_to counts the layers up to an altitude (bases 11, 20, 32, 47, 51, 71 km
    # geopotential, Table 4); the density of a CasADi symbol from that many layers equals
    # the full atmosphere's, value and derivative, anywhere below the top of the last one
    import casadi

    def geometric_ft(h_geopotential_m):
        return 6356766.0 * h_geopotential_m / (6356766.0 - h_geopotential_m) / FT

    assert atm.layers_to(0.0) == 1 and atm.layers_to(35000.0) == 1
    assert atm.layers_to(geometric_ft(11000.0) - 1.0) == 1
    assert atm.layers_to(geometric_ft(11000.0) + 1.0) == 2 and atm.layers_to(1e6) == 7
    h = casadi.SX.sym("h")
    for top_ft in (10000.0, 40000.0, 120000.0, 200000.0):
        layers = atm.layers_to(top_ft)
        rho = atm.density(h, layers)
        f = casadi.Function("rho", [h], [rho, casadi.jacobian(rho, h)])
        full = casadi.Function("full", [h], [atm.density(h), casadi.jacobian(atm.density(h), h)])
        for x in np.linspace(-1000.0, top_ft, 7):
            assert [float(v) for v in f(x)] == [float(v) for v in full(x)], (top_ft, x)
