"""A problem built from Python with numbers read off numpy arrays or a DataFrame
(np.int64, np.float32, an array of alphas) or with tuples is read as the same TOML
would be: np.int64(3) stages were refused as "must be a whole number", np.float32(0.7)
as "must be a number", a tuple of alphas as "must be a number"."""

import copy
import tomllib

import numpy as np
import pytest

import recopt
from helpers import problem_path


@pytest.fixture(scope="module")
def tables():
    with open(problem_path("rpv_class1"), "rb") as fh:
        return tomllib.load(fh)


def _with(tables, table, key, value):
    data = copy.deepcopy(tables)
    data[table][key] = value
    return recopt.problem_from_dict(data)


@pytest.mark.parametrize("table, key, given, plain", [
    ("design", "operating_stages", np.int64(3), 3),
    ("limits", "max_operating_stages", np.int32(3), 3),
    ("deployment", "weight", np.int64(4500), 4500),
    ("deployment", "weight", np.float32(4500.0), 4500.0),
    ("design", "alpha", np.float32(0.75), float(np.float32(0.75))),
    ("design", "alpha", np.array([0.7, 0.75, 0.8]), [0.7, 0.75, 0.8]),
    ("design", "alpha", (0.7, 0.75, 0.8), [0.7, 0.75, 0.8]),
    ("design", "stages_per_parachute", [np.int64(3)], [3]),
], ids=lambda v: type(v).__name__)
def test_numpy_numbers_and_tuples_read_as_toml_values(tables, table, key, given, plain):
    assert _with(tables, table, key, given) == _with(tables, table, key, plain)


@pytest.mark.parametrize("given, allowed", [
    (np.float64(3.0), "must be a whole number from 1 to 1,000"),
    (np.bool_(True), "must be a whole number from 1 to 1,000"),
    (np.array([3, 3]), "must be a whole number from 1 to 1,000"),
])
def test_a_numpy_value_toml_would_refuse_is_refused(tables, given, allowed):
    with pytest.raises(recopt.ProblemError, match=rf"^\[design\] operating_stages = .*: "
                                                  rf"{allowed}$"):
        _with(tables, "design", "operating_stages", given)


@pytest.mark.parametrize("table, entry", [
    ("dispersions", {"weight": np.float32(0.01)}),
    ("dispersions", {"cutter_time": [np.float32(0.05), 0.05]}),
    ("inflation", {"fill_constant": np.int64(8)}),
    ("inflation", {"fill_constant": np.float32(8.0)}),
], ids=["dispersion", "dispersion-list", "inflation-int", "inflation-float"])
def test_numpy_numbers_in_the_dispersions_and_inflation_tables(tables, table, entry):
    # [dispersions] weight = np.float32(0.01) was refused as "a 1-sigma as a fraction (a
    # number)", [inflation] fill_constant = np.int64(8) as "must be a number"
    data = copy.deepcopy(tables)
    data[table] = entry
    plain = copy.deepcopy(tables)
    plain[table] = {k: np.asarray(v).tolist() for k, v in entry.items()}
    assert recopt.problem_from_dict(data) == recopt.problem_from_dict(plain)
