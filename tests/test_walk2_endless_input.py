"""An input file that never ends is refused after MAX_FILE_BYTES, not read whole.

``recopt design /dev/zero`` read the device until the machine ran out of memory (the
kernel killed it); the size check came after the whole read. Here the bound is lowered so
that the refusal costs a few kilobytes.
"""

from __future__ import annotations

import os

import pytest

import recopt.problem
from helpers import cli, problem_path

ENDLESS = "/dev/zero"


@pytest.fixture
def small_bound(monkeypatch):
    monkeypatch.setattr(recopt.problem, "MAX_FILE_BYTES", 4096)


def _sweep_of(tmp_path, base):
    sweep = tmp_path / "s.toml"
    sweep.write_text(f'[base]\nfile = "{base}"\n[sweep]\nmethod = "grid"\n'
                     '"deployment.weight" = [4000.0, 5000.0]\n')
    return sweep


@pytest.mark.skipif(not os.path.exists(ENDLESS), reason="needs /dev/zero")
@pytest.mark.parametrize("command", ["design", "sweep base"])
def test_an_endless_file_is_too_large(small_bound, tmp_path, command):
    if command == "design":
        run = cli("design", ENDLESS)
    else:
        run = cli("batch", _sweep_of(tmp_path, ENDLESS), "--out", tmp_path / "o.csv",
                  "--no-progress")
    lines = run.stderr.strip().splitlines()
    assert run.returncode == 2 and run.stdout == "" and len(lines) == 1, run.stderr
    assert ENDLESS in lines[0] and "larger than 4,096 bytes" in lines[0], lines[0]


@pytest.mark.skipif(not os.path.exists(ENDLESS), reason="needs /dev/zero")
def test_an_endless_file_in_a_folder_is_a_bad_input_row(small_bound, tmp_path):
    # was: the folder's fingerprint read the device whole before any case ran
    import pandas as pd

    folder = tmp_path / "cases"
    folder.mkdir()
    (folder / "a.toml").write_bytes(problem_path("rpv_class1.toml").read_bytes())
    (folder / "b.toml").symlink_to(ENDLESS)
    run = cli("batch", folder, "--out", tmp_path / "o.csv", "--workers", "0", "--no-progress")
    assert run.returncode == 0, run.stderr
    rows = pd.read_csv(tmp_path / "o.csv").set_index("case")
    bad = rows.loc[[c for c in rows.index if c.endswith("b.toml")][0]]
    assert bad["status"] == "bad_input" and "b.toml" in bad["reason"], bad
    assert rows.loc["a.toml", "status"] == "infeasible"  # the report's 7,369 ft > 7,000 ft
