"""An envelope in SI: a grid over a key outside the six the conversion listed
(limits.max_altitude_loss, limits.max_time ...) kept its report numbers (5,000 ft shown
as 5,000 under --units si), and the table (--csv) wrote SI numbers under the same bare
headers as report units, where a batch table names each header's unit."""

import pytest

import recopt
from helpers import problem
from recopt.units import to_si


@pytest.fixture(scope="module")
def rpv():
    return problem("rpv_class1")


def test_every_grid_quantity_is_converted(rpv):
    res = recopt.envelope(rpv, [("limits.max_altitude_loss", [5000.0])], optimal=False)
    si = res.in_units("si")
    # 5,000 ft is 1,524 m exactly (1 ft = 0.3048 m)
    assert si.rows[0]["limits.max_altitude_loss"] == pytest.approx(1524.0, rel=1e-12)
    assert si.axis_label("limits.max_altitude_loss") == "limits.max_altitude_loss [m]"
    assert si.rows[0]["equal_alpha_q0"] == pytest.approx(
        to_si(res.rows[0]["equal_alpha_q0"], "pressure"), rel=1e-12)


def test_the_si_table_names_its_units(rpv):
    res = recopt.envelope(rpv, [("deployment.altitude", [5000.0]),
                                ("limits.max_time", [60.0])], optimal=False)
    assert list(res.table.columns[:3]) == ["deployment.altitude", "limits.max_time", "density"]
    si = res.in_units("si").table
    assert list(si.columns) == ["deployment.altitude [m]", "limits.max_time [s]",
                                "density [kg/m^3]", "equal_alpha_q0 [Pa]", "equal_alpha_N",
                                "equal_alpha_binding"]
