"""Batch benchmarks: vectorized closed form, batch throughput vs workers, memory.

Run: ``.venv/bin/python benchmarks/bench_batch.py [--quick]``; writes
``benchmarks/results/batch.md``. Every figure is measured in this one run on this
machine (printed with it); nothing here is a pass/fail test.

1. Vectorized closed form: :func:`recopt.core.staging.stage_sequence` on numpy arrays (one
   array entry per case, 3 equal-alpha stages, random cases that 3 stages fit), and
   :func:`recopt.batch.vector_designs` (N from Eq. 20, alpha from Eq. 19, then the stage
   table): stage evaluations per second = cases x stages / wall time (best of 5).
2. Design-only throughput (cases/s of the whole ``run_batch`` call: pool start-up, the
   sweep as columns, part files and the merged table) on a 100,000-case sweep with 1
   and 2 local worker processes and on a Dask ``LocalCluster`` of 2 single-threaded
   worker processes, as configured by default and with its monitors quiet
   (:data:`QUIET_DASK`) (started and warmed before each timed Dask call, as a cluster is, in
   a process of its own, and closed after it, so that its idle event loops take no CPU
   from the local runs), each call a fresh process, in interleaved rounds (each ratio
   against the mean of the two runs beside it), with the CPU time of the calling process and of
   the workers beside each wall time (a ratio of CPU times is what the load of other
   jobs disturbs least), and of a cluster's CPU the part its workers' task threads took
   (the rest is its event loops); the shipped
   10,000-case sweep case by case (``vectorize=False``) for reference; a batch of
   optimized designs (objective altitude, alphas); and a longer series of 1 against 2 workers
   alone, in turn, at 100,000 and at 1,000,000 cases (:func:`bench_series`).
3. Peak memory of a 100,000-case design batch run as a subprocess (``recopt batch``,
   2 workers): the peak of the summed RSS of the process tree, sampled with psutil
   every 50 ms, the parent's ru_maxrss and the largest single child process (the
   workers, forks of the batch process or of its fork server, may be grandchildren,
   which RUSAGE_CHILDREN does not see).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
SWEEP_10K = ROOT / "problems" / "sweeps" / "rpv_envelope_10k.toml"
sys.path.insert(0, str(HERE))

from _machine import Results  # noqa: E402


def bench_vectorized(cases: int) -> list:
    import numpy as np

    from recopt.batch import vector_designs
    from recopt.core import staging

    rng = np.random.default_rng(0)
    xs, dll, qf, rho, g = 1.5, 16800.0, 50.0, 0.001967, 32.2
    # the first ``cases`` draws that 3 equal stages take from q0 to q_F, Eq. (19) giving
    # alpha < 1 (the domain of stage_sequence); the others, about 3 %, need a 4th stage:
    # at alpha >= 1 a stage never disreefs (its time the logarithm of a negative number)
    q0 = rng.uniform(200.0, 748.0, 2 * cases)
    w = rng.uniform(4000.0, 4800.0, 2 * cases)
    fits = staging.equal_alpha(q0, qf, 3, w, xs, dll) < 1.0
    q0, w = q0[fits][:cases], w[fits][:cases]
    alpha = staging.equal_alpha(q0, qf, 3, w, xs, dll)
    rows = []

    def best(fn, repeat=5):
        times = []
        for _ in range(repeat):
            t = time.perf_counter()
            fn()
            times.append(time.perf_counter() - t)
        return min(times)

    t = best(lambda: staging.stage_sequence(q0, [alpha] * 3, w, dll, xs, rho, g))
    rows.append(("staging.stage_sequence, arrays, 3 stages", cases, cases * 3 / t, t))
    t = best(lambda: vector_designs(q0, w, qf, dll, xs, rho, g, stages=np.full(cases, 3)))
    rows.append(("batch.vector_designs (Eq. 19 alpha + stages), N = 3", cases, cases * 3 / t, t))
    t = best(lambda: vector_designs(q0, w, qf, dll, xs, rho, g))
    n = vector_designs(q0, w, qf, dll, xs, rho, g)["N"]
    rows.append(("batch.vector_designs, N from Eq. 20 (mixed N)", cases, float(n.sum()) / t, t))
    # scalar reference: the same closed form on Python floats, one case at a time
    k = min(cases, 20000)
    qs, ws, als = q0[:k].tolist(), w[:k].tolist(), alpha[:k].tolist()
    t = best(lambda: [staging.stage_sequence(a, [b] * 3, c, dll, xs, rho, g)
                      for a, b, c in zip(qs, als, ws)], repeat=2)
    rows.append(("staging.stage_sequence, one float case at a time", k, k * 3 / t, t))
    return rows


def _median_ms(path) -> float:
    """Median wall time of one case inside its worker [ms] (the table's seconds column)."""
    import pyarrow.parquet as pq

    col = pq.read_table(path, columns=["seconds"]).column("seconds").to_numpy()
    return float(sorted(col)[len(col) // 2] * 1e3)


def _design_sweep(path, cases):
    """A design-only grid sweep of ``cases`` cases around the RPV (weight x altitude x q0)."""
    n_w, n_a = 40, 50
    n_q = max(1, cases // (n_w * n_a))
    path.write_text(
        f'[base]\nfile = "{ROOT / "problems" / "rpv_class1.toml"}"\n'
        'drop = ["design", "parachute.final_drag_area"]\n'
        '[base.atmosphere]\ndensity = "mean"\n[sweep]\n'
        f'"deployment.weight" = {{ start = 4500.0, stop = 6000.0, num = {n_w} }}\n'
        f'"deployment.altitude" = {{ start = 5000.0, stop = 25000.0, num = {n_a} }}\n'
        f'"deployment.dynamic_pressure" = {{ start = 100.0, stop = 748.0, num = {n_q} }}\n')
    return path


_RUN_SCRIPT = r"""
import os, resource, sys, time
from recopt.batch import run_batch
where = sys.argv[3]
kwargs = {"scheduler": where} if where.startswith("tcp://") else {"workers": int(where)}
client_import = 0.0
if "scheduler" in kwargs:  # the client library, as a Dask user's process has it loaded
    t = time.perf_counter()
    import dask.distributed
    client_import = time.perf_counter() - t
import recopt.batch.pool as chunk_pool
import recopt.batch.runner as runner
pool = {}  # the parent's CPU clocks when the chunks start running and when the last ends
def clocks():  # the process's, and its main thread's (which runs the batch)
    return time.process_time(), time.thread_time()
run_chunks = runner._run
def timed_run(*args):
    *args, last = args
    def timed_last():  # the outputs' end, after the last chunk: serial
        pool["end"] = clocks()
        last()
    pool["start"] = clocks()
    return run_chunks(*args, timed_last)
runner._run = timed_run
context = chunk_pool._context
def timed_context(preload):  # local workers: they start after the imports they need
    try:
        return context(preload)
    finally:
        pool["start"] = clocks()
chunk_pool._context = timed_context
output = {"out" if sys.argv[2].endswith(".csv") else "parquet": sys.argv[2]}
print("ready", flush=True)  # the caller reads the cluster's CPU clocks, then answers
sys.stdin.readline()
load = os.getloadavg()[0]
t, (c, m) = time.perf_counter(), clocks()
s = run_batch(sys.argv[1], progress=False, **output, **kwargs)
wall, (cpu, main) = time.perf_counter() - t, [b - a for a, b in zip((c, m), clocks())]
kids = resource.getrusage(resource.RUSAGE_CHILDREN)  # the local workers, joined by now
during, main_during = [b - a for a, b in zip(pool["start"], pool["end"])]
print(s.ran, wall, load, os.getloadavg()[0], cpu, kids.ru_utime + kids.ru_stime, client_import,
      during, main, main_during)
"""

_CLUSTER_SCRIPT = r"""
import json, sys
import dask
from dask.distributed import LocalCluster
if __name__ == "__main__":
    dask.config.set(json.loads(sys.argv[1]))  # before the nannies start: the workers' too
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                           dashboard_address=None)
    print(cluster.scheduler_address, flush=True)
    sys.stdin.read()  # until the benchmark closes the pipe
    cluster.close()
"""


def _task_threads_cpu(pid) -> float:
    """CPU time [s] so far of the threads of process ``pid``'s descendants (the Dask
    workers) other than each one's main thread, which runs its event loop: the threads
    that run the tasks (psutil)."""
    import psutil

    total = 0.0
    try:
        for proc in psutil.Process(pid).children(recursive=True):
            total += sum(t.user_time + t.system_time for t in proc.threads()
                         if t.id != proc.pid)
    except psutil.Error:
        pass
    return total


def _own_cpu(pid) -> float:
    """CPU time [s] so far of process ``pid`` alone (a LocalCluster's own process: the
    scheduler and the nannies, on one event loop) (psutil)."""
    import psutil

    try:
        t = psutil.Process(pid).cpu_times()
    except psutil.Error:
        return 0.0
    return t.user + t.system


def _tree_cpu(pid) -> float:
    """CPU time [s] of process ``pid`` and its descendants so far (psutil)."""
    import psutil

    total = 0.0
    try:
        root = psutil.Process(pid)
        for proc in [root] + root.children(recursive=True):
            t = proc.cpu_times()
            total += t.user + t.system
    except psutil.Error:
        pass
    return total


#: the configuration of the second Dask cluster: its own periodic work (the workers'
#: statistical profiler, which samples the running task's stack every 10 ms, and the
#: event loops' health ticks and memory and system monitors, every 20-500 ms) made rare;
#: the tasks, the results and the table are the same
QUIET_DASK = {"distributed.worker.profile.enabled": False,
              "distributed.admin.tick.interval": "1s",
              "distributed.admin.system-monitor.interval": "2s",
              "distributed.worker.memory.monitor-interval": "1s"}

#: the two Dask clusters of a round: name -> its dask.config settings
_DASK = {"Dask LocalCluster, 2 workers": {},
         "Dask LocalCluster, 2 workers, quiet monitors": QUIET_DASK}

#: one round of the scaling benchmark, in order: each ratio is taken against the mean of
#: the two runs beside it (A B A), so a load that drifts through the round cancels
_ROUND = (("local, 2 workers", "2", "parquet"), ("local, 1 worker", "1", "parquet"),
          ("local, 2 workers", "2", "parquet"), ("Dask LocalCluster, 2 workers", None, "parquet"),
          ("local, 2 workers", "2", "parquet"),
          ("Dask LocalCluster, 2 workers, quiet monitors", None, "parquet"),
          ("local, 2 workers", "2", "parquet"), ("local, 2 workers, CSV", "2", "csv"),
          ("local, 1 worker, CSV", "1", "csv"), ("local, 2 workers, CSV", "2", "csv"))


def _timed_run(path, out, where, cluster=None) -> dict:
    """One ``run_batch`` call in a fresh process (:data:`_RUN_SCRIPT`) and its figures.

    A cluster's CPU clocks are read just before the call and just after it, not while
    the process starts and imports or while it exits: the cluster idles then, and its
    event loops' CPU would be counted against the call.
    """
    proc = subprocess.Popen([sys.executable, "-c", _RUN_SCRIPT, str(path), out, where],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                            cwd=os.path.dirname(out))
    with proc:
        ready = proc.stdout.readline()
        if ready.strip() != "ready":
            proc.wait()
            raise RuntimeError(f"the timed run failed before its call (exit {proc.returncode})")
        if cluster is not None:
            before, tasks_before = _tree_cpu(cluster.pid), _task_threads_cpu(cluster.pid)
            scheduler_before = _own_cpu(cluster.pid)
        proc.stdin.write("go\n")
        proc.stdin.flush()
        figures = proc.stdout.readline()
        if cluster is not None:
            workers_cpu = _tree_cpu(cluster.pid) - before
            tasks_cpu = _task_threads_cpu(cluster.pid) - tasks_before
            scheduler_cpu = _own_cpu(cluster.pid) - scheduler_before
    if proc.returncode:
        raise RuntimeError(f"the timed run failed (exit {proc.returncode}): {figures}")
    ran, wall, load, load_end, cpu, kids, client, during, main, main_during = figures.split()
    if cluster is None:  # local workers: each one's work is its tasks'
        workers_cpu = tasks_cpu = float(kids)
        scheduler_cpu = 0.0
    os.remove(out)
    return {"cases": int(ran), "wall": float(wall), "load": float(load),
            "load_end": float(load_end), "parent_cpu": float(cpu), "workers_cpu": workers_cpu,
            "tasks_cpu": tasks_cpu, "scheduler_cpu": scheduler_cpu,
            "parent_during": float(during), "main_cpu": float(main),
            "main_during": float(main_during),
            "client_import": float(client)}


@contextmanager
def _cluster(folder, config=None):
    """A Dask LocalCluster in a process of its own, with the dask.config settings
    ``config``: (its process, its address)."""
    import json

    proc = subprocess.Popen([sys.executable, "-c", _CLUSTER_SCRIPT, json.dumps(config or {})],
                            stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                            cwd=folder)
    try:
        yield proc, proc.stdout.readline().strip()
    finally:
        proc.stdin.close()
        proc.wait(timeout=60)


def _idle_cpu(cluster, seconds=5.0) -> float:
    """CPU time [s] per second of wall time of an idle cluster's process tree."""
    before, t = _tree_cpu(cluster.pid), time.perf_counter()
    time.sleep(seconds)
    return (_tree_cpu(cluster.pid) - before) / (time.perf_counter() - t)


def _dask_run(path, out, folder, config) -> dict:
    """One timed Dask run on a cluster (dask.config ``config``) started for it and
    warmed by one untimed batch (its workers' imports, as a cluster that serves batches
    has), closed after it."""
    with _cluster(folder, config) as (cluster, address):
        _timed_run(path, os.path.join(folder, "warm.parquet"), address, cluster)
        return _timed_run(path, out, address, cluster)


def bench_scaling(quick: bool) -> dict:
    """Interleaved rounds of the design-only sweep: 1 and 2 local workers, Dask.

    Each timed call runs in a fresh process of its own (as ``recopt batch`` does). The
    Dask cluster runs in a process of its own, started for each Dask run (outside the
    timer) and warmed by one untimed batch, and closed after it: an idle cluster keeps
    its event loops ticking (:func:`_idle_cpu`), which would take CPU from the local
    runs beside it. One untimed round of every run, local and Dask alike, comes first:
    the file cache then holds the sweep and the modules of both kinds of run, so no timed
    round is the first of its kind. A round is
    :data:`_ROUND`. Each run records the wall time of the whole ``run_batch`` call, the
    CPU time of the calling process during it (set-up and pool start before the chunks
    run, the merge while they run, its end after) and of its workers (local: the joined
    child processes; Dask: the cluster's process tree, scheduler included, by psutil,
    before and after the call).
    """

    from recopt.batch import load_sweep

    cases, rounds = (20_000, 1) if quick else (100_000, 5)
    runs = {name: [] for name, _, _ in _ROUND}
    order = []  # (round, name, index in runs[name]) in the order run
    with tempfile.TemporaryDirectory() as tmp:
        path = _design_sweep(Path(tmp) / "design.toml", cases)
        sweep = load_sweep(path)
        idle = {}
        for name, config in _DASK.items():
            with _cluster(tmp, config) as (cluster, _):
                idle[name] = _idle_cpu(cluster)
        for r in range(-1, rounds):  # round -1: every run once, untimed (the warm round)
            for name, where, kind in _ROUND:
                out = os.path.join(tmp, f"s{r}{len(runs[name])}.{kind}")
                run = _timed_run(path, out, where) if where \
                    else _dask_run(path, out, tmp, _DASK[name])
                if r >= 0:
                    order.append((r, name, len(runs[name])))
                    runs[name].append(run)
        # CPU time of the column path itself, in this process: what the load of other
        # jobs inflates least (the ceiling of 2 cores is 2 / this, before any overhead)
        from recopt.batch import COLUMN_CHUNK_SIZE, BatchOptions
        from recopt.batch.vector import chunk_table

        ids = list(range(min(sweep.size, 20_000)))
        chunk_table(sweep, ids[:COLUMN_CHUNK_SIZE], BatchOptions())  # imports, caches
        c0 = time.process_time()
        for k in range(0, len(ids), COLUMN_CHUNK_SIZE):
            chunk_table(sweep, ids[k:k + COLUMN_CHUNK_SIZE], BatchOptions())
        cpu_per_case = (time.process_time() - c0) / len(ids)
    return {"cpu_per_case": cpu_per_case, "cases": sweep.size, "rounds": rounds,
            "runs": runs, "order": order, "idle_cluster_cpu": idle, **_ratios(runs, rounds)}


def _ratios(runs, rounds) -> dict:
    """The per-round ratios (each run against the mean of the two beside it in
    :data:`_ROUND`), the CPU models and the medians of a scaling benchmark's runs."""
    import statistics

    med = statistics.median
    two, two_csv = runs["local, 2 workers"], runs["local, 2 workers, CSV"]
    one, one_csv = runs["local, 1 worker"], runs["local, 1 worker, CSV"]
    dask, quiet = runs["Dask LocalCluster, 2 workers"], \
        runs["Dask LocalCluster, 2 workers, quiet monitors"]

    def beside(a, b, key="wall"):  # the mean of runs a and b of a round
        return (a[key] + b[key]) / 2

    def total(x):  # CPU time of the whole call: the caller's and its workers'
        return x["parent_cpu"] + x["workers_cpu"]

    def model(one, two):
        # the CPU model on 2 cores: the parent's CPU before and after the chunks run is
        # serial; while they run, its work (the merge) shares the cores with the workers:
        # 1 worker takes serial + max(workers, parent during), 2 take serial +
        # (workers + parent during) / 2 (each the median over rounds): the scaling the
        # work allows, whatever the load
        # the parent's work is its main thread's: the process's CPU also counts the
        # thread that numpy's OpenBLAS starts at import and that spins on until some
        # tens of milliseconds after it, on the core that no chunk uses yet
        def parts(runs):
            during = med([x["main_during"] for x in runs])
            return med([x["main_cpu"] for x in runs]) - during, during, \
                med([x["workers_cpu"] for x in runs])

        serial1, during1, workers1 = parts(one)
        serial2, during2, workers2 = parts(two)
        return (serial1 + max(workers1, during1)) / (serial2 + (workers2 + during2) / 2)

    return {
        "median_rate": {k: med([x["cases"] / x["wall"] for x in v]) for k, v in runs.items()},
        "speedup_2_over_1": [one[r]["wall"] / beside(two[4 * r], two[4 * r + 1])
                             for r in range(rounds)],
        "dask_over_local": [dask[r]["wall"] / beside(two[4 * r + 1], two[4 * r + 2])
                            for r in range(rounds)],
        "dask_cpu_over_local": [total(dask[r]) / ((total(two[4 * r + 1])
                                                   + total(two[4 * r + 2])) / 2)
                                for r in range(rounds)],
        "quiet_over_local": [quiet[r]["wall"] / beside(two[4 * r + 2], two[4 * r + 3])
                             for r in range(rounds)],
        "quiet_cpu_over_local": [total(quiet[r]) / ((total(two[4 * r + 2])
                                                     + total(two[4 * r + 3])) / 2)
                                 for r in range(rounds)],
        # the cluster's task threads against the local workers, and the rest of its CPU
        # (scheduler, nannies, the workers' event loops) per second of the call
        "dask_tasks_over_local": [dask[r]["tasks_cpu"] / beside(two[4 * r + 1], two[4 * r + 2],
                                                                "tasks_cpu")
                                  for r in range(rounds)],
        "quiet_tasks_over_local": [quiet[r]["tasks_cpu"] / beside(two[4 * r + 2],
                                                                  two[4 * r + 3], "tasks_cpu")
                                   for r in range(rounds)],
        "dask_loops_per_second": [(x["workers_cpu"] - x["tasks_cpu"]) / x["wall"] for x in dask],
        "quiet_loops_per_second": [(x["workers_cpu"] - x["tasks_cpu"]) / x["wall"]
                                   for x in quiet],
        "cpu_model_2_over_1": model(one, two),
        "cpu_model_per_round": [model([one[r]], two[4 * r:4 * r + 2]) for r in range(rounds)],
        "speedup_csv": [one_csv[r]["wall"] / beside(two_csv[2 * r], two_csv[2 * r + 1])
                        for r in range(rounds)],
        "cpu_model_csv": model(one_csv, two_csv),
        "client_import": med([x["client_import"] for x in dask + quiet]),
        "median_cpu": {k: (med([x["parent_cpu"] for x in v]), med([x["workers_cpu"] for x in v]))
                       for k, v in runs.items()},
        "median_main_cpu": {k: med([x["main_cpu"] for x in v]) for k, v in runs.items()},
        "median_tasks_cpu": {k: med([x["tasks_cpu"] for x in v]) for k, v in runs.items()},
        "median_scheduler_cpu": {k: med([x["scheduler_cpu"] for x in v]) for k, v in runs.items()},
    }


_PAIR_SCRIPT = r"""
import gc, sys, time
from recopt.batch import COLUMN_CHUNK_SIZE, BatchOptions, load_sweep
from recopt.batch.parts import parquet_part
from recopt.batch.vector import chunk_table
sweep, chunks = load_sweep(sys.argv[1]), int(sys.argv[2])
def chunk(k):  # the chunks 8.. of the sweep, the same in every process
    first = (8 + k % 8) * COLUMN_CHUNK_SIZE
    parquet_part(chunk_table(sweep, range(first, first + COLUMN_CHUNK_SIZE), BatchOptions()))
chunk(0)
gc.freeze()  # as a forked worker's inherited heap
print("ready", flush=True)
sys.stdin.readline()
c = time.process_time()
for k in range(chunks):
    chunk(k)
print(time.process_time() - c, flush=True)
"""


def _chunk_cpu(path, copies, chunks) -> list:
    """CPU time [s] of ``chunks`` chunks in each of ``copies`` processes started together
    (:data:`_PAIR_SCRIPT`; timed after every one has imported and run a first chunk)."""
    procs = [subprocess.Popen([sys.executable, "-c", _PAIR_SCRIPT, str(path), str(chunks)],
                              stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
             for _ in range(copies)]
    for proc in procs:
        if proc.stdout.readline().strip() != "ready":
            raise RuntimeError("a chunk process failed before its chunks")
    for proc in procs:
        proc.stdin.write("go\n")
        proc.stdin.flush()
    times = [float(proc.stdout.readline()) for proc in procs]
    for proc in procs:
        proc.wait()
    return times


def bench_pair(quick: bool) -> dict:
    """CPU time of a design chunk (5,000 cases: the table and its Parquet file) in one
    process alone and in two processes at once, in interleaved rounds (alone, pair,
    alone: each pair against the mean of the two alone runs beside it): what the two
    workers of a batch cost each other through what the cores share (the caches above
    each core's own, memory), whatever the pool, the parts and the merge do."""
    import statistics

    rounds, chunks = (1, 4) if quick else (3, 8)
    alone, pair, ratios = [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        path = _design_sweep(Path(tmp) / "design.toml", 100_000)
        for _ in range(rounds):
            a = _chunk_cpu(path, 1, chunks)
            b = _chunk_cpu(path, 2, chunks)
            c = _chunk_cpu(path, 1, chunks)
            alone += a + c
            pair += b
            ratios.append(statistics.mean(b) / statistics.mean(a + c))
    return {"chunks": chunks, "alone": statistics.median(alone) / chunks,
            "pair": statistics.median(pair) / chunks, "ratios": ratios,
            "load": os.getloadavg()[0]}


#: one-worker runs of the series of 1 against 2 workers, each between two 2-worker runs
SERIES_PAIRS = 8
#: the same at ten times the cases (fewer runs: a run takes ten times as long)
LARGE_CASES, LARGE_PAIRS = 1_000_000, 2


def bench_series(quick: bool, cases: int = 100_000, pairs: int = SERIES_PAIRS) -> dict:
    """A longer series of the design-only sweep with 2 and 1 local workers only, in
    turn (2, 1, 2, 1, ..., 2): each 1-worker run against the mean of the two 2-worker
    runs beside it. The rounds of :func:`bench_scaling` give one such ratio each, among
    Dask and CSV runs; this gives :data:`SERIES_PAIRS` more, close together in time, so
    the median and the spread of the ratio say more than five figures can on a host
    whose speed drifts from one run to the next."""
    if quick:
        cases, pairs = cases // 5, 1
    with tempfile.TemporaryDirectory() as tmp:
        path = _design_sweep(Path(tmp) / "design.toml", cases)
        out = os.path.join(tmp, "series.parquet")
        _timed_run(path, out, "2")  # untimed: the file cache
        two, one = [_timed_run(path, out, "2")], []
        for _ in range(pairs):
            one.append(_timed_run(path, out, "1"))
            two.append(_timed_run(path, out, "2"))
    ratios = [one[k]["wall"] / ((two[k]["wall"] + two[k + 1]["wall"]) / 2)
              for k in range(pairs)]
    return {"ratios": ratios, "median": statistics.median(ratios),
            "one": one, "two": two, "cases": one[0]["cases"]}


def bench_throughput(quick: bool) -> list:
    from recopt.batch import BatchOptions, load_sweep, run_batch

    rows = []
    sweep = load_sweep(SWEEP_10K)
    with tempfile.TemporaryDirectory() as tmp:
        for workers in (1, 2):
            out = os.path.join(tmp, f"t{workers}.parquet")
            load = os.getloadavg()[0]
            s = run_batch(sweep, parquet=out, workers=workers, chunk_size=500,
                          options=BatchOptions(vectorize=False), progress=False)
            rows.append(("design only, case by case (vectorize=False)", workers, s.ran,
                         s.seconds, s.rate, _median_ms(out), load))
        # optimized designs: objective altitude, alphas free, N = 3 (the file's)
        text = (f'[base]\nfile = "{ROOT / "problems" / "rpv_class1.toml"}"\n'
                'drop = ["design.alpha", "design.last_alpha", "design.deployment_q", '
                '"parachute.final_drag_area"]\n[sweep]\n'
                '"deployment.weight" = { start = 4300.0, stop = 4700.0, num = 40 }\n'
                f'"deployment.dynamic_pressure" = {{ start = 200.0, stop = 300.0, num = '
                f'{10 if quick else 75} }}\n')
        path = Path(tmp) / "opt.toml"
        path.write_text(text)
        # the same grid without the cutter limit: altitude is then convex in q and the
        # batch interior point answers the cases (recopt.batch.optimized); case by case
        # (vectorize=False) every case goes through optimize()
        convex = Path(tmp) / "opt_convex.toml"
        convex.write_text(text.replace('"parachute.final_drag_area"]',
                                       '"parachute.final_drag_area", "limits.max_cutter_time"]'))
        import pandas as pd

        for label, sweep_path, vectorize in (
                ("optimize altitude, N = 3", path, True),
                ("optimize altitude, N = 3, no cutter limit, batch interior point",
                 convex, True),
                ("optimize altitude, N = 3, no cutter limit, case by case (vectorize=False)",
                 convex, False)):
            for workers in (1, 2):
                out = os.path.join(tmp, f"o{workers}{vectorize}.parquet")
                load = os.getloadavg()[0]
                s = run_batch(str(sweep_path), parquet=out, workers=workers, chunk_size=100,
                              options=BatchOptions(optimize="altitude", vectorize=vectorize),
                              progress=False)
                df = pd.read_parquet(out)
                ok = int(df.opt_success.sum())
                rows.append((f"{label} ({ok}/{len(df)} converged)", workers, s.ran,
                             s.seconds, s.rate, _median_ms(out), load))
                os.remove(out)
    return rows


_MEMORY_SCRIPT = r"""
import resource, sys
from recopt.batch import run_batch
s = run_batch(sys.argv[1], parquet=sys.argv[2], workers=2, chunk_size=1000, progress=False)
me = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
kids = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
print(s.ran, s.seconds, me, kids)
"""


def bench_memory(cases: int) -> dict:
    import psutil

    n_w, n_a = 40, 50
    n_q = cases // (n_w * n_a)
    text = (f'[base]\nfile = "{ROOT / "problems" / "rpv_class1.toml"}"\n'
            'drop = ["design", "parachute.final_drag_area"]\n'
            '[base.atmosphere]\ndensity = "mean"\n[sweep]\n'
            f'"deployment.weight" = {{ start = 4500.0, stop = 6000.0, num = {n_w} }}\n'
            f'"deployment.altitude" = {{ start = 5000.0, stop = 25000.0, num = {n_a} }}\n'
            f'"deployment.dynamic_pressure" = {{ start = 100.0, stop = 748.0, num = {n_q} }}\n')
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "big.toml"
        path.write_text(text)
        out = Path(tmp) / "big.parquet"
        proc = subprocess.Popen([sys.executable, "-c", _MEMORY_SCRIPT, str(path), str(out)],
                                stdout=subprocess.PIPE, text=True)
        peak = single = 0
        ps = psutil.Process(proc.pid)
        while proc.poll() is None:
            try:
                tree = [ps] + ps.children(recursive=True)
                rss = [p.memory_info().rss for p in tree if p.is_running()]
                peak, single = max(peak, sum(rss)), max([single] + rss[1:])
            except psutil.Error:
                pass
            time.sleep(0.05)
        ran, seconds, me, _ = proc.stdout.read().split()
        import pyarrow.parquet as pq

        rows = pq.ParquetFile(out).metadata.num_rows
        size = out.stat().st_size
    return {"cases": int(ran), "rows": rows, "seconds": float(seconds),
            "tree_peak_mib": peak / 2**20, "parent_maxrss_mib": int(me) / 1024,
            "worker_peak_mib": single / 2**20, "parquet_mib": size / 2**20}


def _series_lines(series, rounds) -> list:
    """The table and the summary of a :func:`bench_series` run (``rounds``: the per-round
    ratios of the same sweep's rounds, counted with it, or None)."""
    lines = ["", f"### 2 workers over 1: a longer series, {series['cases']:,} cases", "",
             f"The design-only sweep above at {series['cases']:,} cases (Parquet output), "
             f"{len(series['one'])} runs of 1 worker, each between two runs of 2 workers (2, 1, "
             "2, ..., 2, right after each other, nothing else in between; each a fresh "
             "process as above): each 1-worker run over the mean of the two beside it.", "",
             "| pair | 1 worker wall [s] | its workers CPU [s] | 2 workers wall, before / "
             "after [s] | their workers CPU [s] | 2 over 1 | load |",
             "|---:|---:|---:|---:|---:|---:|---:|"]
    for k, (x, ratio) in enumerate(zip(series["one"], series["ratios"])):
        a, b = series["two"][k], series["two"][k + 1]
        lines.append(f"| {k + 1} | {x['wall']:.2f} | {x['workers_cpu']:.3f} | "
                     f"{a['wall']:.2f} / {b['wall']:.2f} | {a['workers_cpu']:.3f} / "
                     f"{b['workers_cpu']:.3f} | {ratio:.2f}x | {x['load']:.1f} |")
    ranked = sorted(series["ratios"])
    summary = (f"2 workers over 1 in this series: median **{series['median']:.2f}x**, "
               f"{ranked[0]:.2f}-{ranked[-1]:.2f}x, "
               f"{sum(r >= 1.8 for r in ranked)} of {len(ranked)} pairs >= 1.8x")
    if rounds:
        both = ranked + rounds
        summary += (f"; with the {len(rounds)} rounds above, {sum(r >= 1.8 for r in both)} "
                    f"of {len(both)} >= 1.8x, median {statistics.median(both):.2f}x")
    return lines + ["", summary + "."]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller sizes (a smoke run)")
    args = ap.parse_args(argv)
    results = Results(__file__, "Batch benchmarks")
    lines = []
    vec = bench_vectorized(100_000 if args.quick else 1_000_000)
    lines += ["## Vectorized closed form (target >= 1,000,000 stage evaluations/s)", "",
              "| evaluation | cases | stage evaluations/s | wall [s] |", "|---|---:|---:|---:|"]
    lines += [f"| {name} | {n:,} | {rate:,.0f} | {t:.4f} |" for name, n, rate, t in vec]
    sc = bench_scaling(args.quick)
    idle = dict(zip(("default", "quiet"), sc["idle_cluster_cpu"].values()))
    lines += ["", "## Design-only throughput: workers and Dask (targets: >= 50,000 cases/s on 2 "
              "cores; 2 workers >= 1.8x one; Dask within 1.2x of local processes)", "",
              f"A {sc['cases']:,}-case grid sweep (RPV, weight x altitude x q0, mean density), "
              "design only, the sweep as columns (`recopt.batch.columns`), Parquet output "
              "(each worker encodes its chunks' Parquet files, the parent joins their row "
              "groups, `recopt.batch.pqjoin`; the CSV rows: a CSV output instead, the "
              "workers' rows concatenated); "
              "*wall*: the whole `run_batch` call (set-up, pool start-up, the chunks, part "
              "files, the merged Parquet table), timed inside a fresh process per call "
              "(`import recopt.batch` before the timer); default chunks (5,000 cases for a "
              f"sweep run as columns); {sc['rounds']} interleaved round(s), each in the "
              "order local 2 workers, local 1 worker, local 2, Dask, local 2, Dask with "
              "quiet monitors, local 2, then CSV: "
              "local 2, local 1, local 2, every ratio taken against the mean of the two "
              "runs beside it in its round (A B A: a load that drifts through the round "
              "cancels). The Dask LocalCluster (2 worker processes of 1 thread, nannies, "
              "in a process of its own) is started before each Dask run and warmed by one "
              "untimed batch, so its workers have imported recopt and pyarrow, as a "
              "cluster that serves batches has, and closed after it: an idle cluster "
              f"takes {idle['default']:.3f} CPU-s per second (its event loops, "
              "measured here), which would slow the local runs beside it. One untimed "
              "round of every run, local and Dask alike, comes first (the file cache, "
              "the modules both read), so the first timed round is not the first of "
              "its kind. The second cluster, *quiet monitors*, is "
              "the same with the workers' statistical profiler off and the event loops' "
              "health ticks and memory and system monitors every 1-2 s instead of every "
              "20-500 ms (`QUIET_DASK`, a configuration of the user's cluster, which "
              "gives up the tasks' profiles and answers the memory thresholds and "
              "monitors more slowly: `docs/batch.md`); idle, it takes "
              f"{idle['quiet']:.3f} CPU-s per second. "
              "The Dask runs import `dask.distributed` "
              "before the timer, as a Dask user's process has it loaded: "
              f"{sc['client_import']:.2f} s, median, not in the wall times; connecting "
              "the client is. "
              "*parent CPU*: CPU time of the calling process during the call, and the part "
              "of it while the chunks run (the merge, which shares the cores with the "
              "workers; the rest is serial); *workers CPU*: of the worker processes (local: "
              "the joined children; "
              "Dask: the cluster's process tree by psutil, scheduler included, from just "
              "before the call to just after it); *load*: "
              "1-minute load average at the start and the end of the run.", "",
              "| run | round | cases | wall [s] | cases/s | parent CPU [s] | parent CPU while "
              "the chunks run [s] | workers CPU [s] | load |",
              "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r, name, k in sc["order"]:
        x = sc["runs"][name][k]
        lines.append(f"| {name} | {r + 1} | {x['cases']:,} | {x['wall']:.2f} | "
                     f"{x['cases'] / x['wall']:,.0f} | {x['parent_cpu']:.3f} | "
                     f"{x['parent_during']:.3f} | {x['workers_cpu']:.3f} | "
                     f"{x['load']:.1f}-{x['load_end']:.1f} |")
    fmt = ", ".join
    lines += ["", "Medians: " + fmt(f"{k} {v:,.0f} cases/s" for k, v in sc["median_rate"].items())
              + "; CPU (parent, workers): "
              + fmt(f"{k} {p:.3f} s, {w:.3f} s" for k, (p, w) in sc["median_cpu"].items()) + ".",
              "2 workers over 1 (wall-time ratio, per round): "
              + fmt(f"{x:.2f}x" for x in sc["speedup_2_over_1"])
              + "; from the CPU times on 2 cores (the CPU of the parent's main thread, "
              "which runs the batch, before and after the chunks run is serial, while they "
              "run it shares the cores: 1 worker takes "
              "serial + max(workers, parent during), 2 workers serial + (workers + parent "
              "during) / 2; no core ever idle, so an upper bound of the wall-time "
              "ratio on a quiet machine; the main thread's CPU, medians: "
              + fmt(f"{k} {v:.3f} s" for k, v in sc["median_main_cpu"].items()
                    if k.startswith("local"))
              + ", against the process's in the table, which also counts the thread that "
              "numpy's OpenBLAS starts at import and that spins on for some tens of "
              "milliseconds after it, on a core that no chunk uses yet): "
              f"{sc['cpu_model_2_over_1']:.2f}x of the medians, "
              "per round (its 1-worker run and the two 2-worker runs beside it): "
              + fmt(f"{x:.2f}x" for x in sc["cpu_model_per_round"]) + ". "
              "With the CSV output (the workers encode its rows): "
              + fmt(f"{x:.2f}x" for x in sc["speedup_csv"])
              + f"; from the CPU times {sc['cpu_model_csv']:.2f}x. "
              "Dask over local 2 workers (wall-time ratio, per round): "
              + fmt(f"{x:.2f}x" for x in sc["dask_over_local"])
              + "; its CPU time over theirs (the caller's and the workers', the Dask "
              "scheduler's included: what the cluster costs the 2 cores, per round): "
              + fmt(f"{x:.2f}x" for x in sc["dask_cpu_over_local"]) + "; "
              "with quiet monitors: " + fmt(f"{x:.2f}x" for x in sc["quiet_over_local"])
              + " in wall time, " + fmt(f"{x:.2f}x" for x in sc["quiet_cpu_over_local"])
              + " in CPU time. Where the cluster's CPU goes (medians): the workers' threads "
              "that run the tasks (all but each worker's main thread, psutil) "
              + fmt(f"{k.removeprefix('Dask LocalCluster, 2 workers').strip(', ') or 'default'}"
                    f" {tasks:.3f} s of {sc['median_cpu'][k][1]:.3f} s"
                    for k, tasks in sc["median_tasks_cpu"].items() if k in _DASK)
              + f" (the local workers: {sc['median_tasks_cpu']['local, 2 workers']:.3f} s); "
              "the rest is the event loops of the scheduler and the nannies (the cluster's "
              "own process: "
              + fmt(f"{k.removeprefix('Dask LocalCluster, 2 workers').strip(', ') or 'default'}"
                    f" {sc['median_scheduler_cpu'][k]:.3f} s" for k in _DASK)
              + ") and of the workers (their main threads: monitors, heartbeats, the "
              "profiler, the tasks' messages). Per round, the task threads' CPU over the "
              "local workers' (the same chunks): default "
              + fmt(f"{x:.2f}x" for x in sc["dask_tasks_over_local"]) + ", quiet "
              + fmt(f"{x:.2f}x" for x in sc["quiet_tasks_over_local"])
              + "; the rest of the cluster's CPU (its event loops) per second of the call: "
              "default " + fmt(f"{x:.3f}" for x in sc["dask_loops_per_second"]) + ", quiet "
              + fmt(f"{x:.3f}" for x in sc["quiet_loops_per_second"]) + " CPU-s/s.",
              f"CPU time of the column path in one process (chunks of 5,000, table built, "
              f"after a first chunk): {sc['cpu_per_case'] * 1e6:.1f} us per case, so at most "
              f"{2 / sc['cpu_per_case']:,.0f} cases/s on 2 cores before pool, part files and "
              "merge."]
    pair = bench_pair(args.quick)
    lines += [f"CPU time of a design chunk (5,000 cases: the table and its Parquet file; "
              f"processes of their own, after a first chunk) alone and with a second "
              f"process running the same chunks at once: {pair['alone'] * 1e3:.1f} ms "
              f"alone, {pair['pair'] * 1e3:.1f} ms in pairs (per round, a pair over the "
              f"mean of the alone runs beside it: "
              + fmt(f"{x:.2f}x" for x in pair["ratios"])
              + f"; load {pair['load']:.1f} at the end): what two workers cost each other "
              "through what the cores share (the caches above each core's own, memory), "
              "before the pool, the part files and the merge."]
    lines += _series_lines(bench_series(args.quick), sc["speedup_2_over_1"])
    lines += _series_lines(bench_series(args.quick, LARGE_CASES, LARGE_PAIRS), None)
    thr = bench_throughput(args.quick)
    lines += ["", "## Case by case, and optimized designs", "",
              "10,000-case sweep `problems/sweeps/rpv_envelope_10k.toml` (design only, one "
              "Problem and one design() per case) and a "
              "sweep of optimized designs; wall time includes starting the worker pool and "
              "merging the table. *case ms*: median wall time of one case inside its worker "
              "(the table's `seconds` column); "
              "*load*: 1-minute load average when the run started (2 cores: above 2, other "
              "jobs compete for them).", "",
              "| batch | workers | cases | wall [s] | cases/s | case ms | load |",
              "|---|---:|---:|---:|---:|---:|---:|"]
    lines += [f"| {name} | {w} | {n:,} | {t:.2f} | {r:,.0f} | {ms:.3f} | {ld:.1f} |"
              for name, w, n, t, r, ms, ld in thr]
    mem = bench_memory(20_000 if args.quick else 100_000)
    lines += ["", "## Memory of a large batch (target: 100,000 cases under 1 GiB)", "",
              f"{mem['cases']:,} design cases (table rows written: {mem['rows']:,}), 2 workers, "
              f"chunks of 1,000, in {mem['seconds']:.1f} s.", "",
              f"- peak summed RSS of the process tree (psutil, 50 ms samples): "
              f"**{mem['tree_peak_mib']:.0f} MiB**",
              f"- parent ru_maxrss {mem['parent_maxrss_mib']:.0f} MiB; largest single "
              f"child process (psutil) {mem['worker_peak_mib']:.0f} MiB; conservative "
              f"bound parent + 3 x largest child (2 workers and a fork server, if any): "
              f"**{mem['parent_maxrss_mib'] + 3 * mem['worker_peak_mib']:.0f} MiB**",
              f"- Parquet table: {mem['parquet_mib']:.1f} MiB", ""]
    results.write(lines)
    return 0


if __name__ == "__main__":
    sys.exit(main())
