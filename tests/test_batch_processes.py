"""Batch processes: an unreachable scheduler, output folders, workers of a killed batch."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from helpers import problem_path, running
from recopt.cli import main

SWEEP = problem_path("sweeps/rpv_lhs_small.toml")
SWEEP_10K = problem_path("sweeps/rpv_envelope_10k.toml")


def _one_line_exit_2(capsys, argv, *words):
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1, err
    for w in words:
        assert w in err, err
    return err


@pytest.mark.parametrize("where, words", [
    ("missing/out.csv", "does not exist"),
    ("afile.txt/out.csv", "is not a directory"),
])
def test_out_in_a_folder_that_is_not_there_is_refused(tmp_path, capsys, where, words):
    (tmp_path / "afile.txt").write_text("")
    out = tmp_path / where
    err = _one_line_exit_2(capsys, ["batch", str(SWEEP), "--out", str(out), "--no-progress"],
                           "--out", words, str(out.parent))
    assert "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile.txt"]  # no silent mkdir


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="needs a read-only /proc")
def test_out_in_a_folder_that_cannot_be_written_is_refused(capsys):
    # /proc takes no new files, not even from root (a chmod'ed folder would not stop root)
    _one_line_exit_2(capsys, ["batch", str(SWEEP), "--parquet", "/proc/out.parquet",
                              "--no-progress"], "--parquet",
                     "a directory this process can write (/proc:")


@pytest.mark.slow
def test_a_closed_scheduler_port_is_one_line_within_the_timeout(tmp_path, capsys):
    out = tmp_path / "o.csv"
    t0 = time.monotonic()
    _one_line_exit_2(capsys, ["batch", str(SWEEP), "--out", str(out), "--no-progress",
                              "--scheduler", "tcp://127.0.0.1:1", "--connect-timeout", "0.5"],
                     "--scheduler", "tcp://127.0.0.1:1", "0.5 s")
    # a hang guard, not a speed target: the refusal comes after the 0.5 s timeout
    assert time.monotonic() - t0 < 60
    assert list(tmp_path.iterdir()) == []  # no OUT.parts/ left to refuse the next run


@pytest.mark.slow
def test_a_port_that_is_no_scheduler_is_one_line(tmp_path, capsys):
    server = socket.create_server(("127.0.0.1", 0))
    port = server.getsockname()[1]

    def answer_garbage():  # a service that is not Dask (here: an SSH banner)
        with server:
            conn, _ = server.accept()
            with conn:
                conn.sendall(b"\xff" * 64 + b"SSH-2.0-OpenSSH_9.0\r\n" * 10)

    threading.Thread(target=answer_garbage, daemon=True).start()
    _one_line_exit_2(capsys, ["batch", str(SWEEP), "--out", str(tmp_path / "o.csv"),
                              "--no-progress", "--scheduler", f"tcp://127.0.0.1:{port}",
                              "--connect-timeout", "5"], "--scheduler")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("value", ["0", "-1", "nan", "1e9"])
def test_connect_timeout_is_checked(tmp_path, capsys, value):
    _one_line_exit_2(capsys, ["batch", str(SWEEP), "--out", str(tmp_path / "o.csv"),
                              "--scheduler", "tcp://127.0.0.1:1", "--connect-timeout", value],
                     "--connect-timeout")


def _descendants(pid):
    children = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                ppid = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            children.setdefault(ppid, []).append(int(d.name))
    found, todo = [], [pid]
    while todo:
        for kid in children.get(todo.pop(), []):
            found.append(kid)
            todo.append(kid)
    return found


@pytest.mark.slow
@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="reads the process tree in /proc")
def test_workers_end_when_the_main_batch_process_is_killed(tmp_path):
    proc = subprocess.Popen(
        [sys.executable, "-m", "recopt", "batch", str(SWEEP_10K), "--simulate", "--workers",
         "2", "--chunk-size", "50", "--no-progress", "--out", str(tmp_path / "o.csv")],
        cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not list(tmp_path.glob("o.csv.parts/part-*")):
            assert proc.poll() is None, "the batch ended before it could be killed"
            time.sleep(0.05)
        kids = _descendants(proc.pid)
        assert len(kids) >= 2, kids  # two workers at least (and a fork server, if any)
    finally:
        os.kill(proc.pid, signal.SIGKILL)  # only the main process
        proc.wait()
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and any(running(k) for k in kids):
        time.sleep(0.05)
    left = [k for k in kids if running(k)]
    for k in left:  # do not leave them to the rest of the suite
        os.kill(k, signal.SIGKILL)
    assert left == [], f"processes {left} outlived the killed batch"


@pytest.mark.slow
def test_workers_fork_from_a_process_without_threads_else_from_a_fork_server():
    # a fork copies the calling thread only: with another thread running the workers come
    # from the fork server (a clean process), alone the batch process forks them itself
    code = ("import threading; from recopt.batch.pool import _context; "
            "ctx = _context(()); alone = 'fork' if ctx is None else ctx.get_start_method(); "
            "stop = threading.Event(); "
            "t = threading.Thread(target=stop.wait); t.start(); "
            "shared = _context(()).get_start_method(); stop.set(); t.join(); "
            "print(alone, shared)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.split() == ["fork", "forkserver"], out.stdout + out.stderr


@pytest.mark.slow
def test_forked_workers_leave_the_objects_they_inherit_out_of_their_collections():
    # the workers' garbage collector never walks what they inherited (gc.freeze before the
    # fork), and the batch process collects its own objects again afterwards
    code = ("import gc; from recopt.batch.pool import run_chunks\n"
            "def task(shared, chunk): return gc.get_freeze_count()\n"
            "counts = []\n"
            "run_chunks(task, None, [1, 2, 3, 4], counts.append, workers=2)\n"
            "print(min(counts), gc.get_freeze_count())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    in_workers, in_main = map(int, out.stdout.split())
    assert in_workers > 1000, f"workers see {in_workers} frozen objects: {out.stderr}"
    assert in_main == 0, f"{in_main} objects stay frozen in the batch process"
    # a caller that froze its objects itself finds them frozen still
    out = subprocess.run([sys.executable, "-c", "import gc; gc.freeze(); " + code],
                         capture_output=True, text=True, check=True)
    in_workers, in_main = map(int, out.stdout.split())
    assert in_main > 1000, f"the caller's frozen objects were unfrozen: {out.stderr}"


def _run_script(code, timeout=60, env=None):
    """Run ``code`` in a fresh interpreter (no other thread: the workers are its forks)."""
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=timeout, env=env)


_NO_CHILD_LEFT = ("import os\n"
                  "try:\n    os.waitpid(-1, os.WNOHANG)\n    print('children left')\n"
                  "except ChildProcessError:\n    print('no child left')\n")


@pytest.mark.slow
def test_a_workers_exception_is_raised_in_the_caller_with_its_traceback():
    # the cause shows where in the worker it was raised (the task's frame)
    code = ("from recopt.batch.pool import run_chunks\n"
            "def task(shared, chunk):\n"
            "    if chunk == 3:\n"
            "        raise ValueError(f'chunk {chunk} is bad')\n"
            "    return chunk\n"
            "try:\n    run_chunks(task, None, range(8), print, workers=2)\n"
            "except ValueError as exc:\n"
            "    print('raised:', exc, '|', 'in task' in str(exc.__cause__))\n"
            + _NO_CHILD_LEFT)
    out = _run_script(code)
    assert "raised: chunk 3 is bad | True" in out.stdout, out.stdout + out.stderr
    assert out.stdout.endswith("no child left\n"), out.stdout + out.stderr


@pytest.mark.slow
def test_a_worker_that_dies_is_an_error_not_a_hang():
    code = ("import os, time\n"
            "from recopt.batch.pool import WorkerError, run_chunks\n"
            "def task(shared, chunk):\n"
            "    if chunk == 2:\n"
            "        os._exit(7)  # as a crash or a kill would end it\n"
            "    time.sleep(0.05)\n"
            "    return chunk\n"
            "try:\n    run_chunks(task, None, range(10), lambda r: None, workers=2)\n"
            "except WorkerError as exc:\n    print('worker error:', exc)\n"
            + _NO_CHILD_LEFT)
    out = _run_script(code)
    assert "worker error: a worker process (pid" in out.stdout, out.stdout + out.stderr
    assert "exited with code 7 before it returned its chunk's result" in out.stdout
    assert out.stdout.endswith("no child left\n"), out.stdout + out.stderr


@pytest.mark.slow
@pytest.mark.parametrize("returned, words", [
    ("threading.Lock()", "a chunk's result cannot be sent back"),
    # pickles, but its class takes other arguments than its args: it does not unpickle
    ("raise ProblemError('key', 1, 'allowed')",
     "a chunk's exception (ProblemError('key = 1: allowed')) cannot be sent back"),
])
def test_what_cannot_come_back_from_a_worker_is_an_error_naming_it(returned, words):
    body = returned if returned.startswith("raise") else f"return {returned}"
    code = ("import threading\n"
            "from recopt.batch.pool import run_chunks\n"
            "from recopt.problem import ProblemError\n"
            "def task(shared, chunk):\n"
            f"    if chunk == 1:\n        {body}\n"
            "    return chunk\n"
            "try:\n    run_chunks(task, None, range(4), lambda r: None, workers=2)\n"
            "except RuntimeError as exc:\n    print('error:', exc)\n"
            + _NO_CHILD_LEFT)
    out = _run_script(code)
    assert f"error: {words}" in out.stdout, out.stdout + out.stderr
    assert out.stdout.endswith("no child left\n"), out.stdout + out.stderr


@pytest.mark.slow
@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="reads the process tree in /proc")
def test_ctrl_c_in_the_main_process_stops_the_workers_at_once():
    # the workers are in chunks of a minute when the main process is interrupted. Ctrl-C
    # raises KeyboardInterrupt there as in a terminal's process: a process started with
    # SIGINT ignored (a shell's background job, nohup) passes that on to its children,
    # and Python then leaves SIGINT ignored
    code = ("import os, signal, time\n"
            "signal.signal(signal.SIGINT, signal.default_int_handler)\n"
            "from recopt.batch.pool import run_chunks\n"
            "def task(shared, chunk):\n"
            "    if chunk >= 2:\n"
            "        time.sleep(60)\n"
            "    return os.getpid()\n"
            "pids = []\n"
            "def finished(pid):\n"
            "    pids.append(pid)\n"
            "    if len(pids) == 2:\n"
            "        print(*pids, flush=True)\n"
            "try:\n    run_chunks(task, None, range(6), finished, workers=2)\n"
            "except KeyboardInterrupt:\n    print('interrupted', flush=True)\n"
            + _NO_CHILD_LEFT)
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        pids = [int(p) for p in proc.stdout.readline().split()]
        assert len(set(pids)) == 2, pids
        time.sleep(0.2)  # both are in their minute-long chunks now
        t0 = time.monotonic()
        os.kill(proc.pid, signal.SIGINT)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:  # do not leave it to the rest of the suite
            proc.kill()
            proc.wait()
    # a hang guard, not a speed target: the workers would sleep on for a minute
    assert time.monotonic() - t0 < 30
    assert out == "interrupted\nno child left\n", out + err
    assert not any(running(p) for p in pids), "a worker outlived the interrupted batch"


@pytest.mark.slow
def test_what_the_caller_printed_before_the_workers_started_is_written_once():
    # its stdout is a pipe (and buffered), so the line waits in the buffer when the
    # workers fork
    code = ("import os\n"
            "from recopt.batch.pool import run_chunks\n"
            "def task(shared, chunk):\n"
            "    print('chunk', chunk, 'in a worker')\n"
            "    return chunk\n"
            "print('before')\n"
            "run_chunks(task, None, range(4), lambda r: None, workers=2)\n"
            "print('after')\n")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    out = _run_script(code, env=env)
    lines = out.stdout.splitlines()
    assert lines[0] == "before" and lines[-1] == "after", out.stdout + out.stderr
    assert sorted(lines[1:-1]) == [f"chunk {k} in a worker" for k in range(4)], out.stdout


@pytest.mark.slow
def test_a_caller_that_ignores_sigchld_gets_its_results_and_its_errors():
    # with SIGCHLD ignored the kernel reaps the workers itself: no exit status is left
    code = ("import os, signal\n"
            "from recopt.batch.pool import WorkerError, run_chunks\n"
            "signal.signal(signal.SIGCHLD, signal.SIG_IGN)\n"
            "def task(shared, chunk):\n"
            "    if shared and chunk == 2:\n"
            "        os._exit(7)\n"
            "    return chunk\n"
            "got = []\n"
            "run_chunks(task, False, range(6), got.append, workers=2)\n"
            "print(sorted(got))\n"
            "try:\n    run_chunks(task, True, range(6), got.append, workers=2)\n"
            "except WorkerError as exc:\n    print('worker error:', exc)\n")
    out = _run_script(code)
    assert out.stdout.startswith("[0, 1, 2, 3, 4, 5]\nworker error: a worker process"), \
        out.stdout + out.stderr
