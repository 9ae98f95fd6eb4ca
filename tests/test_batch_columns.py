"""Sweeps as columns (recopt.batch.columns) against the per-case paths.

Two references: the rows built one Problem and one Design per case from the same array
stage tables (``vector._problem_rows``: recopt.procedure's own constraints and wording),
which the column path must equal exactly, every column but the timing; and run_case
(the scalar design() per case), which it must equal up to the last-ulp differences of
numpy's and libm's log/pow (verdicts and error rows exactly).
"""

import json
import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from helpers import examples, problem_path
from recopt.batch import TIMING_COLUMNS, BatchOptions, Sweep, load_sweep, run_case, run_chunk
from recopt.batch.case import columns
from recopt.batch.columns import COLUMN_KEYS, sweep_columns
from recopt.batch.parts import column_values
from recopt.batch.vector import _problem_rows


def _assert_rows_equal(fast, reference):
    assert len(fast) == len(reference)
    for a, b in zip(fast, reference):
        for key in set(a) | set(b):
            if key not in TIMING_COLUMNS:
                assert a.get(key) == b.get(key) or (
                    isinstance(a.get(key), float) and math.isnan(a[key])
                    and math.isnan(b[key])), (key, b["case"], a.get(key), b.get(key))


def _assert_rows_close(fast, slow):
    """Column rows against run_case: equal verdicts and texts of errors, numbers to 1e-12
    (numpy's and libm's log/pow may differ in the last ulp, a few operations amplify it)."""
    for a, b in zip(fast, slow):
        assert a["status"] == b["status"], (b["case"], a["reason"], b["reason"])
        if b["status"] not in ("feasible", "infeasible"):
            assert a["reason"] == b["reason"] and "\n" not in a["reason"]
            continue
        for key, value in b.items():
            if key in TIMING_COLUMNS or key == "reason":
                continue
            if isinstance(value, float):
                assert a[key] == pytest.approx(value, rel=1e-12, abs=1e-12), (key, b["case"])
            elif key in ("design_alphas", "design_drag_areas"):
                np.testing.assert_allclose(json.loads(a[key]), json.loads(value), rtol=1e-12)
            else:
                assert a[key] == value, (key, b["case"])


def _column_rows(sweep, ids, options=BatchOptions()):
    names = list(columns(sweep, options))
    cols = sweep_columns(sweep, ids, options, names)
    assert cols is not None, "the sweep should fit the columns"
    return [dict(zip(names, values)) for values in zip(*(column_values(cols[n]) for n in names))]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["rpv_envelope_10k.toml"])
def test_bundled_sweep_columns_equal_the_rows_built_case_by_case(name):
    sweep = load_sweep(problem_path(f"sweeps/{name}"))
    ids = list(range(0, sweep.size, 7))
    fast = _column_rows(sweep, ids)
    _assert_rows_equal(fast, _problem_rows(sweep, ids, BatchOptions()))
    assert {r["status"] for r in fast} == {"feasible", "infeasible"}
    _assert_rows_close(fast[::10], [run_case(sweep, i) for i in ids[::10]])


@pytest.mark.slow
def test_sweeps_that_do_not_fit_the_columns_run_case_by_case():
    # designer's alphas (the Latin-hypercube sweep keeps [design]), and any optimizer run
    lhs = load_sweep(problem_path("sweeps/rpv_lhs_small.toml"))
    assert sweep_columns(lhs, [0, 1], BatchOptions(), list(columns(lhs, BatchOptions()))) is None
    grid = load_sweep(problem_path("sweeps/rpv_envelope_10k.toml"))
    opts = BatchOptions(optimize="altitude")
    assert sweep_columns(grid, [0, 1], opts, list(columns(grid, opts))) is None


def _base(q0, weight, dll, xs, alt, dar, chutes):
    return {
        "problem": {"name": "columns"},
        "deployment": {"dynamic_pressure": q0, "weight": weight, "altitude": alt},
        "final": {"dynamic_pressure": 50.0, "altitude": 3000.0},
        "limits": {"design_limit_load": dll, "max_operating_stages": 5,
                   "max_parachute_stages": chutes, "min_drag_area_ratio": dar,
                   "max_cutter_time": 12.0, "max_altitude_loss": 9000.0, "max_time": 20.0},
        "parachute": {"shock_factor": xs},
    }


# Values each swept key may take: in range, out of range (the case's own error row), with
# units, of the wrong type
VALUES = {
    "deployment.dynamic_pressure": [-5.0, 0.0, 49.0, 120.0, 400.0, 748.0, 3000.0, "300 psf"],
    "deployment.weight": [0.0, 800.0, 4500.0, 9000.0, 30000.0, "2 tf", True],
    "deployment.altitude": [2000.0, 8000.0, 20000.0, 300000.0, "5 km"],
    "final.dynamic_pressure": [30.0, 50.0, 900.0, -1.0],
    "final.altitude": [-20000.0, 0.0, 3000.0, 9000.0],
    "limits.design_limit_load": [1000.0, 12000.0, 16800.0, 40000.0, "nope"],
    "limits.max_operating_stages": [1, 2, 3, 5, 0, 1001],
    "limits.max_parachute_stages": [1, 2, 3],
    "limits.min_drag_area_ratio": [0.05, 0.22, 0.6, 1.0, 1.5, "0.3"],
    "limits.max_cutter_time": [0.5, 5.0, 30.0, -2.0],
    "limits.max_time": [1.0, 10.0, 100.0],
    "limits.max_altitude_loss": [100.0, 3000.0, 20000.0],
    "design.operating_stages": [1, 2, 3, 4, 7, 250],
    "parachute.shock_factor": [0.9, 1.0, 1.3, 2.0, [1.5, 1.5]],
    "atmosphere.gravity": [10.0, 32.2, -1.0],
    "atmosphere.density": [0.0005, 0.002, "mean", -0.001],
}


@settings(max_examples=examples(20), deadline=None)
@given(q0=st.floats(60.0, 2000.0), weight=st.floats(500.0, 9000.0),
       dll=st.floats(5000.0, 40000.0), xs=st.floats(1.0, 2.0), alt=st.floats(4000.0, 40000.0),
       dar=st.sampled_from([0.1, 0.22, 0.5]), chutes=st.integers(1, 3),
       keys=st.lists(st.sampled_from(sorted(VALUES)), min_size=1, max_size=3, unique=True),
       data=st.data())
@pytest.mark.slow
def test_random_grid_sweeps_equal_the_per_case_rows(q0, weight, dll, xs, alt, dar, chutes,
                                                    keys, data):
    values = [data.draw(st.lists(st.sampled_from(VALUES[k]), min_size=1, max_size=3,
                                 unique_by=repr)) for k in keys]
    sweep = Sweep(base=_base(q0, weight, dll, xs, alt, dar, chutes), keys=keys, values=values)
    ids = list(range(sweep.size))
    names = list(columns(sweep, BatchOptions()))
    cols = sweep_columns(sweep, ids, BatchOptions(), names)
    assume(cols is not None)  # no case of this sweep reads as a problem
    fast = [dict(zip(names, v)) for v in zip(*(column_values(cols[n]) for n in names))]
    _assert_rows_equal(fast, _problem_rows(sweep, ids, BatchOptions()))
    _assert_rows_close(fast, [run_case(sweep, i) for i in ids])


@pytest.mark.slow
@settings(max_examples=examples(15), deadline=None)
@given(seed=st.integers(0, 2**16), method=st.sampled_from(["random", "lhs"]),
       keys=st.lists(st.sampled_from(sorted(k for k in COLUMN_KEYS if k != "atmosphere.density")),
                     min_size=1, max_size=4, unique=True))
def test_random_samples_equal_the_per_case_rows(tmp_path_factory, seed, method, keys):
    bounds = {"limits.max_operating_stages": (0, 7), "limits.max_parachute_stages": (1, 3),
              "design.operating_stages": (0, 9), "limits.min_drag_area_ratio": (0.05, 1.2),
              "parachute.shock_factor": (0.9, 2.0), "deployment.altitude": (-20000.0, 30000.0),
              "final.altitude": (-1000.0, 9000.0)}
    lines = [f'[base]\nfile = "{problem_path("rpv_class1.toml")}"',
             'drop = ["design", "parachute.final_drag_area"]',
             f'[sweep]\nmethod = "{method}"\nsamples = 40\nseed = {seed}']
    for k in keys:
        low, high = bounds.get(k, (1.0, 20000.0))
        lines.append(f'"{k}" = {{ low = {low}, high = {high} }}')
    path = tmp_path_factory.mktemp("s") / "sweep.toml"
    path.write_text("\n".join(lines) + "\n")
    try:
        sweep = load_sweep(path)
    except Exception:  # noqa: BLE001 - a base the sample makes unreadable is not this test's
        assume(False)
    ids = list(range(sweep.size))
    names = list(columns(sweep, BatchOptions()))
    cols = sweep_columns(sweep, ids, BatchOptions(), names)
    assume(cols is not None)
    fast = [dict(zip(names, v)) for v in zip(*(column_values(cols[n]) for n in names))]
    _assert_rows_equal(fast, _problem_rows(sweep, ids, BatchOptions()))
    _assert_rows_close(fast, [run_case(sweep, i) for i in ids])


@pytest.mark.slow
def test_error_rows_are_the_cases_own_one_line_messages():
    base = _base(400.0, 4500.0, 16800.0, 1.5, 10000.0, 0.22, 1)
    sweep = Sweep(base=base, keys=["deployment.weight", "final.altitude"],
                  values=[[4500.0, -1.0, 20000.0, "3 lightyears"], [3000.0, 12000.0]])
    rows = run_chunk(sweep, list(range(sweep.size)))
    slow = [run_case(sweep, i) for i in range(sweep.size)]
    for a, b in zip(rows, slow):
        assert a["status"] == b["status"] and a["reason"] == b["reason"], b["case"]
    bad = [r for r in rows if r["status"] == "bad_input"]
    # weight -1 (x2), the unreadable unit (x2), ALT_F above ALT_0 (x2 of the good weights),
    # and W_T X_S = 30,000 lbf above DLL (design() refuses it, x1 at the low ALT_F)
    assert len(bad) == 7, [r["reason"] for r in bad]
    assert all("\n" not in r["reason"] and r["reason"] for r in bad)
    assert any("[deployment] weight" in r["reason"] for r in bad)
    assert any("DLL must exceed W_T X_S" in r["reason"] for r in bad)


def test_ideal_time_and_altitude_loss_on_arrays_equal_the_floats():
    # Sec. IV.B's t_min and z_min without payload drag: one array call over many cases
    # gives each case's float evaluation exactly (sqrt and the four operations are
    # correctly rounded in numpy and in math alike)
    from recopt.core import staging

    rng = np.random.default_rng(5)
    q0, w = rng.uniform(100.0, 1500.0, 50), rng.uniform(500.0, 9000.0, 50)
    xs, rho = rng.uniform(1.0, 2.0, 50), rng.uniform(5e-4, 2.4e-3, 50)
    args = (q0, 50.0, w, 40000.0, xs, rho, 32.2)
    for fn in (staging.ideal_time, staging.ideal_altitude_loss):
        many = fn(*args)
        one = [fn(*(float(a) if np.ndim(a) == 0 else float(a[i]) for a in args))
               for i in range(50)]
        assert many.tolist() == one, fn.__name__


@settings(max_examples=200, deadline=None)
@given(value=st.floats(-1e12, 1e12), limit=st.floats(-1e12, 1e12),
       sense=st.sampled_from(["<=", ">=", ">"]),
       kind=st.sampled_from(["force", "dimensionless", "area", "pressure", "time", "length"]),
       description=st.sampled_from(["opening load, stage 2", "drag area {ratio}, stage 1"]))
def test_the_columns_violation_template_is_the_procedures_sentence(value, limit, sense, kind,
                                                                   description):
    # the column path fills recopt.procedure's sentence row by row from one template per
    # constraint; the per-design path builds it as a Message: the same text
    from recopt.procedure import violation_format, violation_message

    margin = limit - value if sense == "<=" else value - limit
    filled = violation_format(description, sense, kind).format(value, limit, abs(margin))
    assert filled == violation_message(description, value, limit, sense, kind, margin)


@pytest.mark.slow
def test_a_chunk_of_finite_columns_imports_no_masked_arrays(tmp_path):
    # numpy.ma's import would be every worker's cost in its first chunk; a column of
    # finite values is a plain array, and its table and Parquet part need no mask
    import subprocess
    import sys

    sweep = tmp_path / "grid.toml"
    sweep.write_text(
        f'[base]\nfile = "{problem_path("rpv_class1.toml").as_posix()}"\n'
        'drop = ["design", "parachute.final_drag_area"]\n'
        '[base.atmosphere]\ndensity = "mean"\n[sweep]\n'
        '"deployment.weight" = { start = 4500.0, stop = 6000.0, num = 4 }\n'
        '"deployment.altitude" = { start = 5000.0, stop = 25000.0, num = 5 }\n'
        '"deployment.dynamic_pressure" = { start = 100.0, stop = 748.0, num = 25 }\n')
    code = ("import sys\nfrom recopt.batch import BatchOptions, load_sweep\n"
            "from recopt.batch.parts import parquet_part\n"
            "from recopt.batch.vector import chunk_table\n"
            f"s = load_sweep({str(sweep)!r})\n"
            "t = chunk_table(s, range(s.size), BatchOptions())\n"
            "parquet_part(t)\n"
            "print(t.num_rows, t.column('design_total_time').null_count, "
            "len(set(t.column('design_N').to_pylist())), 'numpy.ma' in sys.modules)\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True)
    # several stage counts: the columns are written group by group (_scatter)
    rows, nulls, counts, masked = done.stdout.split()
    assert (rows, nulls, masked) == ("500", "0", "False") and int(counts) > 1, \
        done.stdout + done.stderr


@pytest.mark.parametrize("limits", [[60.0, 60.0, 60.0], [60.0, 61.5, 60.0],
                                    [math.nan, math.nan, math.nan], [math.inf] * 3])
def test_violation_sentences_equal_the_templates_case_by_case(limits):
    # the reference: recopt.procedure.violation_format filled case by case, as documented
    # there; a description with braces, which the template escapes, checks the escapes
    from recopt.batch.columns import _sentences
    from recopt.procedure import violation_format

    template = violation_format("total {time} of the stages", "<=", "time")
    values, margins = [61.25, 1e7, -0.0], [1.25, 9999940.0, 60.0]
    expected = [template.format(v, lim, m) for v, lim, m in zip(values, limits, margins)]
    assert list(_sentences(template, values, limits, margins)) == expected
