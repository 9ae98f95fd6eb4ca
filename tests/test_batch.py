"""Batch runs: sweep files, folders, local processes vs Dask, resume, bad input.

Reference values here are not printed numbers of the report: a batch row must equal
what the single-case functions give (``recopt.procedure.design`` on the same problem),
and two executions of the same batch (in-process, worker processes, Dask, killed and
resumed) must give the same table. Wall-clock columns (``TIMING_COLUMNS``) are the
only ones allowed to differ between runs.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

from helpers import PROBLEMS, bundled_problems, cli, problem, problem_path
from recopt.batch import (
    TIMING_COLUMNS,
    BatchOptions,
    load_sweep,
    run_batch,
    run_case,
    run_chunk,
    vector_designs,
)
from recopt.batch.parts import read_part
from recopt.problem import ProblemError, problem_from_dict
from recopt.procedure import design

RPV = problem_path("rpv_class1")
SWEEP_10K = problem_path("sweeps/rpv_envelope_10k.toml")
RECOPT = [sys.executable, "-m", "recopt"]


def _write(tmp_path, text, name="sweep.toml"):
    path = tmp_path / name
    path.write_text(text.replace("RPV", str(RPV)), encoding="utf-8")
    return path


SMALL = """
[base]
file = "RPV"
drop = ["design"]
[sweep]
"deployment.weight" = [4500.0, 5000.0, 6000.0]
"deployment.dynamic_pressure" = { start = 200.0, stop = 700.0, num = 4 }
"""


def _table(path):
    df = pd.read_csv(path) if str(path).endswith(".csv") else pd.read_parquet(path)
    return df.drop(columns=[c for c in TIMING_COLUMNS if c in df])


# ---------------------------------------------------------------------------
# Sweep files
# ---------------------------------------------------------------------------


def test_grid_is_the_cartesian_product_last_key_fastest(tmp_path):
    sweep = load_sweep(_write(tmp_path, SMALL))
    assert sweep.size == 12
    # np.linspace(200, 700, 4) = 200, 366.67, 533.33, 700
    assert sweep.overrides(0) == [("deployment", "weight", 4500.0),
                                  ("deployment", "dynamic_pressure", 200.0)]
    assert sweep.overrides(5)[0][2] == 5000.0
    assert sweep.overrides(5)[1][2] == pytest.approx(366.6666666666667, rel=1e-15)
    assert sweep.overrides(11) == [("deployment", "weight", 6000.0),
                                   ("deployment", "dynamic_pressure", 700.0)]


@pytest.mark.slow
def test_latin_hypercube_sample_is_stratified_and_seeded(tmp_path):
    text = """
[base]
file = "RPV"
[sweep]
method = "lhs"
samples = 40
seed = 7
"deployment.weight" = { low = 4000.0, high = 6000.0 }
"limits.design_limit_load" = { low = 14000.0, high = 20000.0 }
"""
    a = load_sweep(_write(tmp_path, text))
    b = load_sweep(_write(tmp_path, text, "again.toml"))
    assert a.size == 40
    np.testing.assert_array_equal(a.sample, b.sample)  # same seed, same sample
    for j, (low, high) in enumerate([(4000.0, 6000.0), (14000.0, 20000.0)]):
        u = (a.sample[:, j] - low) / (high - low)
        # Latin hypercube: exactly one point in each of the 40 equal strata per dimension
        assert sorted(np.floor(u * 40).astype(int)) == list(range(40))


@pytest.mark.parametrize(
    "sweep_table, key",
    [
        ('"deployment.wieght" = [1.0, 2.0]', "[sweep] deployment.wieght"),
        ('"deploy.weight" = [1.0, 2.0]', "[sweep] deploy.weight"),
        ('"deployment.weight" = { start = 1.0, stop = 2.0 }', "[sweep] deployment.weight"),
        ('"deployment.weight" = []', "[sweep] deployment.weight"),
        ('"deployment.weight" = { start = 1.0, stop = 2.0, num = 0 }',
         "[sweep] deployment.weight"),
        ('method = "sobol"\n"deployment.weight" = [1.0]', "[sweep] method"),
        ('method = "lhs"\n"deployment.weight" = { low = 1.0, high = 2.0 }', "[sweep] samples"),
        ('method = "random"\nsamples = 5\n"deployment.weight" = { low = 3.0, high = 2.0 }',
         "[sweep] deployment.weight"),
        ('method = "random"\nsamples = 5\n"deployment.weight" = [1.0, 2.0]',
         "[sweep] deployment.weight"),
        ("seed = 3\n\"deployment.weight\" = [1.0]", "[sweep] seed"),
        ("weight = [1.0]", "[sweep] weight"),
    ],
)
def test_malformed_sweep_names_the_key(tmp_path, sweep_table, key):
    path = _write(tmp_path, f'[base]\nfile = "RPV"\n[sweep]\n{sweep_table}\n')
    with pytest.raises(ProblemError) as info:
        load_sweep(path)
    assert info.value.key == key, f"expected the error to name {key!r}, got {info.value}"


@pytest.mark.parametrize(
    "text, key",
    [
        ('[sweep]\n"deployment.weight" = [1.0]\n', "[base]"),
        ('[base]\nfile = "nowhere.toml"\n[sweep]\n"deployment.weight" = [1.0]\n',
         "[base] file"),
        ('[base]\nfile = "RPV"\n', "[sweep]"),
        ('[base]\nfile = "RPV"\n[sweeps]\nx = 1\n', "[sweeps]"),
        ('[base]\nfile = "RPV"\ndrop = ["nosuch"]\n[sweep]\n"deployment.weight" = [1.0]\n',
         "[base] drop"),
        ('[base]\nfile = "RPV"\n[sweep]\n"deployment.weight" = [1.0]\n[run]\noptimise = 1\n',
         "[run] optimise"),
        # the base problem itself is broken (a key that is not swept)
        ('[base]\nfile = "RPV"\n[base.limits]\ndesign_limit_load = -5.0\n[sweep]\n'
         '"deployment.weight" = [1.0]\n', "[limits] design_limit_load"),
    ],
)
def test_malformed_sweep_file_tables(tmp_path, text, key):
    with pytest.raises(ProblemError) as info:
        load_sweep(_write(tmp_path, text))
    assert info.value.key == key, f"expected the error to name {key!r}, got {info.value}"


def test_malformed_sweep_from_the_cli_exits_2_naming_the_key(tmp_path, monkeypatch):
    path = _write(tmp_path, '[base]\nfile = "RPV"\n[sweep]\n"deployment.wieght" = [1.0]\n')
    monkeypatch.chdir(tmp_path)
    proc = cli("batch", path, "--out", tmp_path / "x.csv")
    assert proc.returncode == 2 and proc.stdout == ""
    assert "deployment.wieght" in proc.stderr and "unknown key" in proc.stderr


# ---------------------------------------------------------------------------
# Rows
# ---------------------------------------------------------------------------


def test_row_equals_the_single_case_design(tmp_path):
    sweep = load_sweep(_write(tmp_path, SMALL))
    for cid in (0, 7, 11):
        row = run_case(sweep, cid)
        d = design(problem_from_dict(sweep.problem_data(cid)))
        assert row["status"] == ("feasible" if d.feasible else "infeasible")
        assert row["design_N"] == d.operating_stages
        assert row["design_altitude_loss"] == d.altitude_loss
        assert row["design_total_time"] == d.total_time
        assert row["design_cutter_time"] == d.cutter_time
        assert json.loads(row["design_alphas"]) == [float(a) for a in d.stages.alpha]
        assert row["reason"] == "; ".join(d.violations)


def test_a_bad_case_is_a_row_and_never_stops_the_batch(tmp_path):
    text = """
[base]
file = "RPV"
[sweep]
"deployment.weight" = [4500.0, -1.0, 20000.0, 5000.0]
"""
    out = tmp_path / "bad.csv"
    summary = run_batch(_write(tmp_path, text), out=str(out), workers=0, progress=False)
    df = pd.read_csv(out, keep_default_na=False)
    assert list(df.case_id) == [0, 1, 2, 3]
    assert df.status[1] == "bad_input" and "[deployment] weight" in df.reason[1]
    # W_T X_S = 20000 * 1.5 >= DLL = 16800: design() refuses, with the reason (Eq. 20)
    assert df.status[2] == "bad_input" and "DLL must exceed W_T X_S" in df.reason[2]
    assert df.status[0] in ("feasible", "infeasible") and df.status[3] in ("feasible",
                                                                             "infeasible")
    assert summary.failed == 2 and summary.ran == 4


def test_folder_batch_rows_equal_each_files_design(tmp_path):
    out = tmp_path / "folder.parquet"
    run_batch(str(PROBLEMS), parquet=str(out), workers=0, progress=False)
    df = pd.read_parquet(out)
    files = bundled_problems()
    assert list(df.case) == [f.name for f in files]
    for f, (_, row) in zip(files, df.iterrows()):
        d = design(problem(f.name))
        assert row.design_altitude_loss == d.altitude_loss, f.name
        assert row.design_feasible == d.feasible, f.name


def test_vectorized_fast_path_equals_the_per_case_procedure():
    # Every 97th case of the shipped 10k sweep: the array closed form (vector_designs)
    # against design() case by case. Same equations; numpy's and libm's log/pow may
    # differ in the last ulp, amplified by at most a few operations: rtol 1e-12.
    sweep = load_sweep(SWEEP_10K)
    ids = list(range(0, sweep.size, 97))
    fast, slow = run_chunk(sweep, ids), run_chunk(sweep, ids, vectorize=False)
    for a, b in zip(fast, slow):
        for key in b:
            if key in TIMING_COLUMNS:
                continue
            if isinstance(b[key], float):
                assert a[key] == pytest.approx(b[key], rel=1e-12, abs=1e-12, nan_ok=True), \
                    (key, b["case"])
            elif key in ("design_alphas", "design_drag_areas"):
                np.testing.assert_allclose(json.loads(a[key]), json.loads(b[key]), rtol=1e-12,
                                           equal_nan=True)
            elif key != "reason":
                assert a[key] == b[key], (key, b["case"])
    assert {r["status"] for r in fast} == {"feasible", "infeasible"}


def test_vector_designs_match_the_report_equal_alpha_forms():
    # Eq. (19) and Eqs. (59), (61): the equal-alpha closed forms (staging.py) as
    # an independent evaluation of the array stage sequence.
    from recopt.core import staging

    q0 = np.array([300.0, 500.0, 748.0])
    res = vector_designs(q0, 4500.0, 50.0, 16800.0, 1.5, 0.001967, 32.2, stages=np.full(3, 3))
    (idx, seq), = res["groups"]
    alpha = seq.alpha[0]
    t = staging.equal_alpha_total_time(3, q0, alpha, 4500.0, 1.5, 16800.0, 0.001967, 32.2)
    z = staging.equal_alpha_altitude_loss(3, q0, alpha, 4500.0, 1.5, 16800.0, 0.001967, 32.2)
    np.testing.assert_allclose(seq.t[-1], t, rtol=1e-12)
    np.testing.assert_allclose(seq.z[-1], z, rtol=1e-12)
    np.testing.assert_allclose(seq.q_disreef[-1], 50.0, rtol=1e-12)


# ---------------------------------------------------------------------------
# Execution: processes, Dask, resume
# ---------------------------------------------------------------------------


def test_local_processes_equal_in_process_and_csv_equals_parquet(tmp_path):
    path = _write(tmp_path, SMALL)
    run_batch(path, out=str(tmp_path / "a.csv"), workers=0, chunk_size=5, progress=False)
    s = run_batch(path, out=str(tmp_path / "b.csv"), parquet=str(tmp_path / "b.parquet"),
                  workers=2, chunk_size=2, progress=False)
    assert s.workers == 2 and s.ran == 12
    a, b = _table(tmp_path / "a.csv"), _table(tmp_path / "b.csv")
    pd.testing.assert_frame_equal(a, b)
    c = _table(tmp_path / "b.parquet")
    assert list(c.columns) == list(a.columns) and len(c) == 12
    np.testing.assert_array_equal(c.design_altitude_loss.to_numpy(),
                                  pd.read_parquet(tmp_path / "b.parquet")
                                  .design_altitude_loss.to_numpy())
    assert not (tmp_path / "b.csv.parts").exists()  # parts merged and removed


@pytest.mark.slow
def test_parquet_of_the_workers_parts_equals_the_csv_and_the_in_process_run(tmp_path):
    # the workers encode each chunk's Parquet file and the merge joins their row groups
    # (recopt.batch.pqjoin): the table must equal the CSV's and a run in this process,
    # row for row in case order, one row group per chunk
    import pyarrow.parquet as pq

    path = _write(tmp_path, SMALL.replace("num = 4", "num = 40"))  # 120 cases, as columns
    one = tmp_path / "one.parquet"
    run_batch(path, parquet=str(one), workers=0, progress=False)
    s = run_batch(path, out=str(tmp_path / "two.csv"), parquet=str(tmp_path / "two.parquet"),
                  workers=2, chunk_size=7, progress=False)
    assert s.workers == 2 and s.ran == 120
    two = _table(tmp_path / "two.parquet")
    assert list(two.case_id) == list(range(120))
    pd.testing.assert_frame_equal(two, _table(one))
    import pyarrow.csv as pacsv

    pacsv.write_csv(pq.read_table(tmp_path / "two.parquet"), tmp_path / "ref.csv")
    assert (tmp_path / "ref.csv").read_bytes() == (tmp_path / "two.csv").read_bytes()
    meta = pq.ParquetFile(tmp_path / "two.parquet").metadata
    assert meta.num_row_groups == 18 and meta.num_rows == 120  # ceil(120 / 7) chunks
    assert pq.read_schema(tmp_path / "two.parquet") == pq.read_schema(one)


@pytest.mark.slow
@pytest.mark.parametrize("shared_files", [True, False])
def test_dask_cluster_gives_the_same_table_as_the_local_run(tmp_path, monkeypatch,
                                                            shared_files):
    # shared_files: the workers see the run's token in the parts directory and write
    # their parts there; else (a cluster on other machines) they return the tables and
    # the parts are written here
    import dask.distributed as distributed

    import recopt.batch.runner as runner

    path = _write(tmp_path, SMALL)
    run_batch(path, out=str(tmp_path / "local.csv"), parquet=str(tmp_path / "local.parquet"),
              workers=2, chunk_size=3, progress=False)
    import threading

    writers = []  # where each part was written: in this thread (the caller) or a worker's
    write = runner._write_part
    monkeypatch.setattr(runner, "_write_part", lambda *a: writers.append(
        threading.current_thread() is threading.main_thread()) or write(*a))
    if not shared_files:
        monkeypatch.setattr(runner, "_writes_parts", lambda shared: False)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster:
        s = run_batch(path, out=str(tmp_path / "dask.csv"), parquet=str(tmp_path / "d.parquet"),
                      scheduler=cluster.scheduler_address, chunk_size=3, progress=False)
    assert s.workers == cluster.scheduler_address and s.ran == 12
    assert writers == [not shared_files] * 4
    for local, dask in (("local.csv", "dask.csv"), ("local.parquet", "d.parquet")):
        pd.testing.assert_frame_equal(_table(tmp_path / local), _table(tmp_path / dask))


def _frozen_objects(shared, chunk):
    import gc

    return gc.get_freeze_count()


@pytest.mark.slow
def test_a_dask_tasks_chunks_leave_the_workers_objects_out_of_their_collections():
    # the worker's garbage collector walks only what the chunks make while they run
    # (gc.freeze around them), and collects its own objects again afterwards; an
    # in-process cluster: the worker's collector is this process's
    import gc

    import dask.distributed as distributed

    from recopt.batch.pool import run_chunks

    counts = []
    gc.unfreeze()  # what conftest froze after the collection: the tasks' start is a heap
    try:           # that nothing froze
        assert gc.get_freeze_count() == 0
        with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                      dashboard_address=None) as cluster:
            run_chunks(_frozen_objects, None, [1, 2, 3], counts.append,
                       scheduler=cluster.scheduler_address)
        assert len(counts) == 3 and min(counts) > 1000, f"frozen objects in the tasks: {counts}"
        assert gc.get_freeze_count() == 0, "objects stay frozen after the tasks"
    finally:
        gc.freeze()


@pytest.mark.parametrize("chunks, slots", [(20, 2), (21, 2), (3, 2), (1, 4), (0, 2),
                                            (200, 2), (20, 16), (100, 3)])
def test_dask_tasks_are_runs_of_consecutive_chunks_that_shrink_to_single_chunks(chunks,
                                                                                 slots):
    from recopt.batch.pool import DASK_MAX_GROUP, DASK_SHARE, dask_groups

    groups = dask_groups(list(range(chunks)), slots)
    assert [c for g in groups for c in g] == list(range(chunks))  # each once, in order
    sizes = [len(g) for g in groups]
    assert all(sizes) and max(sizes, default=0) <= DASK_MAX_GROUP
    assert sizes == sorted(sizes, reverse=True)  # the long runs first
    # each run at most its share of the chunks left, so the last ones are single chunks
    left = chunks
    for size in sizes:
        assert size <= max(1, -(-left // (DASK_SHARE * slots))), sizes
        left -= size
    assert sizes[-DASK_SHARE * slots:] == [1] * min(chunks, DASK_SHARE * slots)
    assert len(groups) < chunks or chunks <= DASK_SHARE * slots  # fewer tasks than chunks


def test_a_dask_worker_without_the_runs_token_returns_its_chunk(tmp_path):
    # a worker on another file system, or of an interrupted run whose parts directory
    # a resumed run took over, writes nothing there
    from recopt.batch.runner import _TOKEN_FILE, _batch_task, _Shared

    sweep = load_sweep(_write(tmp_path, SMALL))
    parts = tmp_path / "parts"
    parts.mkdir()
    shared = _Shared(sweep, BatchOptions(), parts, True, True, token="this run")
    (parts / _TOKEN_FILE).write_text("another run")
    table, rows, data = _batch_task(shared, range(3))
    assert table.num_rows == 3 and rows and data[:4] == b"PAR1"
    assert list(parts.iterdir()) == [parts / _TOKEN_FILE]
    (parts / _TOKEN_FILE).write_text("this run")
    assert _batch_task(shared, range(3))["ran"] == 3
    assert sorted(p.name for p in parts.iterdir()) == [  # report units: the Parquet file
        "part-000000000000.csv", "part-000000000000.parquet", _TOKEN_FILE]  # is the table


def test_optimize_and_simulate_columns(tmp_path):
    text = """
[base]
file = "RPV"
drop = ["design.alpha", "design.last_alpha", "design.deployment_q",
        "parachute.final_drag_area"]
[sweep]
"deployment.dynamic_pressure" = [250.0, 300.0]
"""  # [design] operating_stages = 3 kept: equal alpha and optimum both with N = 3
    out = tmp_path / "opt.csv"
    run_batch(_write(tmp_path, text), out=str(out),
              options=BatchOptions(optimize="altitude", simulate=True), workers=0,
              progress=False)
    df = pd.read_csv(out)
    assert {"opt_status", "opt_iterations", "opt_solver", "sim_time"} <= set(df.columns)
    for _, r in df.iterrows():
        assert r.design_feasible and r.design_N == 3
        assert r.opt_success and r.opt_feasible and r.opt_N == 3, r.reason
        assert r.status == "feasible"
        # the optimum is never worse than the feasible equal-alpha design it starts from
        assert r.opt_altitude_loss <= r.design_altitude_loss * (1 + 1e-9)
        assert r.sim_time > 0 and np.isfinite(r.sim_altitude_loss)


def _equal_rows(fast, slow, rtol):
    # every column but the timings and the solvers' own iteration counts (a key a row
    # leaves out is an empty cell of the table)
    for a, b in zip(fast, slow):
        for key in a.keys() | b.keys():
            x, y = a.get(key), b.get(key)
            if key in TIMING_COLUMNS or key == "opt_iterations":
                continue
            if isinstance(y, float):
                assert x == pytest.approx(y, rel=rtol, abs=1e-12, nan_ok=True), (key, b["case"])
            elif key.endswith(("_alphas", "_drag_areas")):
                np.testing.assert_allclose(json.loads(x), json.loads(y), rtol=rtol,
                                           equal_nan=True)
            else:
                assert x == y, (key, b["case"])


@pytest.mark.parametrize("certify", [False, True])
@pytest.mark.slow
def test_optimize_sweep_through_the_batch_interior_point_equals_case_by_case(
        tmp_path, monkeypatch, certify):
    # RPV without its cutter limit (altitude is then convex in q: the batch forms cover it);
    # q0 up to 600 psf makes some cases infeasible with N = 3, which go to optimize() alone.
    # Both paths re-evaluate the optimal alphas with procedure.evaluate; the solvers stop
    # at their own tolerances (1e-8 relative in the objective), so numbers agree to 1e-6
    import recopt.optimizer

    text = """
[base]
file = "RPV"
drop = ["design.alpha", "design.last_alpha", "design.deployment_q",
        "parachute.final_drag_area", "limits.max_cutter_time"]
[sweep]
"deployment.weight" = [4200.0, 4800.0]
"deployment.dynamic_pressure" = { start = 200.0, stop = 600.0, num = 6 }
"""
    sweep = load_sweep(_write(tmp_path, text))
    options = BatchOptions(optimize="altitude", simulate=True, certify=certify)
    ids = list(range(sweep.size))
    slow = [run_case(sweep, i, options) for i in ids]
    calls = []
    original = recopt.optimizer.optimize
    monkeypatch.setattr(recopt.optimizer, "optimize",
                        lambda *a, **k: calls.append(1) or original(*a, **k))
    fast = run_chunk(sweep, ids, options)
    _equal_rows(fast, slow, 1e-6)
    statuses = [r["status"] for r in slow]
    assert {"feasible", "infeasible"} <= set(statuses), statuses
    # every feasible case was answered by the batch; optimize() ran for the others only
    failed = statuses.count("infeasible") + statuses.count("not_converged")
    assert len(calls) == failed
    # the sweep as columns (no simulation): no Problem per case, the same rows
    from recopt.batch.case import columns as table_columns
    from recopt.batch.optimized import optimized_columns

    plain = BatchOptions(optimize="altitude", certify=certify)
    names = list(table_columns(sweep, plain))
    calls.clear()
    cols = optimized_columns(sweep, ids, plain, names)
    assert len(calls) == failed
    _equal_rows([dict(zip(names, v)) for v in zip(*(cols[n] for n in names))],
                [run_case(sweep, i, plain) for i in ids], 1e-6)


@pytest.mark.slow
def test_killed_batch_resumes_without_redoing_or_losing_cases(tmp_path):
    # A grid whose cases take the per-case path (the designer's [design] choices of the
    # file are kept), run by one worker in small chunks so that it is still running when
    # it is killed (SIGKILL: no cleanup at all).
    text = """
[base]
file = "RPV"
[sweep]
"deployment.weight" = { start = 4000.0, stop = 5000.0, num = 20 }
"limits.design_limit_load" = { start = 15000.0, stop = 18000.0, num = 100 }
"""
    path = _write(tmp_path, text)
    out = tmp_path / "resume.csv"
    parts = tmp_path / "resume.csv.parts"
    table = tmp_path / "resume.parquet"  # the workers' Parquet parts, joined
    cmd = RECOPT + ["batch", str(path), "--out", str(out), "--parquet", str(table),
                    "--workers", "1", "--chunk-size", "40", "--no-progress", "--json"]
    proc = subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True)
    deadline = time.time() + 30
    # the parts' tables: their Parquet files (report units; recopt.batch.parts.write_part)
    while time.time() < deadline and len(list(parts.glob("part-*.parquet"))) < 3:
        if proc.poll() is not None:
            break
        time.sleep(0.02)
    assert proc.poll() is None, "the batch finished before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.communicate()  # reaps it and closes its pipes
    assert not out.exists()
    partial = tmp_path / ".resume.csv.partial.csv"  # the CSV merged so far
    assert partial.exists()
    done_before = pd.concat([read_part(f).to_pandas() for f in parts.glob("part-*.parquet")])
    assert 0 < len(done_before) < 2000

    again = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True)
    assert again.returncode != 0 and "--resume" in again.stderr  # never silently restarts
    resumed = subprocess.run(cmd + ["--resume"], cwd=tmp_path, capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr
    summary = json.loads(resumed.stdout)
    assert summary["skipped"] == len(done_before)  # none redone
    assert summary["ran"] == 2000 - len(done_before)
    assert not partial.exists(), "the resumed run wrote the killed run's partial CSV anew"
    assert not (tmp_path / ".resume.parquet.partial.parquet").exists()
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    pacsv.write_csv(pq.read_table(table), tmp_path / "from_parquet.csv")
    assert (tmp_path / "from_parquet.csv").read_bytes() == out.read_bytes()

    df = pd.read_csv(out)
    assert list(df.case_id) == list(range(2000))  # none lost, none twice, in order
    before = done_before.set_index("case_id").sort_index()
    after = df.set_index("case_id").loc[before.index]
    np.testing.assert_array_equal(after.design_altitude_loss.to_numpy(),
                                  before.design_altitude_loss.to_numpy())
    sweep = load_sweep(path)
    for cid in (0, 999, 1999):  # rows of the resumed run equal a fresh evaluation
        row = run_case(sweep, cid)
        if row["design_altitude_loss"] is None:  # no number (a stage that never disreefs)
            assert pd.isna(df.design_altitude_loss[cid])
        else:
            assert df.design_altitude_loss[cid] == row["design_altitude_loss"]
        assert df.status[cid] == row["status"]
    assert not parts.exists()


# ---------------------------------------------------------------------------
# Property: the array fast path gives design()'s verdicts on any default-procedure case
# ---------------------------------------------------------------------------

from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from recopt.batch import Sweep  # noqa: E402


@settings(max_examples=25, deadline=None)
@given(q0=st.floats(60.0, 2000.0), weight=st.floats(500.0, 9000.0),
       dll=st.floats(5000.0, 40000.0), xs=st.floats(1.0, 2.0),
       alt=st.floats(4000.0, 40000.0), n=st.sampled_from([None, 2, 3, 5]))
def test_fast_path_verdicts_equal_design_for_any_case(q0, weight, dll, xs, alt, n):
    base = {
        "deployment": {"dynamic_pressure": q0, "weight": weight, "altitude": alt},
        "final": {"dynamic_pressure": 50.0, "altitude": 3000.0},
        "limits": {"design_limit_load": dll, "max_operating_stages": 4,
                   "max_parachute_stages": 1, "min_drag_area_ratio": 0.22,
                   "max_cutter_time": 12.0, "max_altitude_loss": 9000.0},
        "parachute": {"shock_factor": xs},
    }
    if n is not None:
        base["design"] = {"operating_stages": n}
    sweep = Sweep(base=base, keys=["deployment.weight"], values=[[weight]])
    fast, = run_chunk(sweep, [0])
    slow = run_case(sweep, 0)
    assert fast["status"] == slow["status"], (fast.get("reason"), slow.get("reason"))
    if slow["status"] in ("feasible", "infeasible"):
        assert fast["design_violated"] == slow["design_violated"]
        assert fast["design_N"] == slow["design_N"] and fast["design_M"] == slow["design_M"]
        if slow["design_altitude_loss"] is None:  # no number: a stage never disreefs
            assert fast["design_altitude_loss"] is None
        else:
            assert fast["design_altitude_loss"] == pytest.approx(slow["design_altitude_loss"],
                                                                 rel=1e-12)
