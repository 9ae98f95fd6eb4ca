"""``recopt report`` on a path that is there but is not a file says so; it said the
folder or device "does not exist"."""

from __future__ import annotations

from helpers import cli


def _one_line(run):
    lines = run.stderr.strip().splitlines()
    assert run.returncode == 2 and run.stdout == "" and len(lines) == 1, run.stderr
    return lines[0]


def test_a_folder_is_not_a_file(tmp_path):
    line = _one_line(cli("report", tmp_path, "-o", tmp_path / "r.html"))
    assert str(tmp_path) in line and "is not a file" in line, line


def test_a_missing_file_does_not_exist(tmp_path):
    line = _one_line(cli("report", tmp_path / "none.toml", "-o", tmp_path / "r.html"))
    assert "none.toml" in line and "does not exist" in line, line
