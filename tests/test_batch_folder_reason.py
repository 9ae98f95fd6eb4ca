"""A folder batch's file that cannot be parsed: its row says why, as `recopt design` would."""

import csv
import shutil

from helpers import cli, problem_path


def test_unparsable_file_row_names_the_reason(tmp_path):
    folder = tmp_path / "cases"
    folder.mkdir()
    shutil.copy(problem_path("low_g"), folder / "a.toml")
    (folder / "b.toml").write_text("weight = = 3\n")
    out = tmp_path / "rows.csv"
    run = cli("batch", folder, "--out", out)
    assert run.returncode == 0, run.stderr
    rows = {r["case_id"]: r for r in csv.DictReader(out.open())}
    bad = [r for r in rows.values() if r["status"] == "bad_input"]
    assert len(bad) == 1 and "b.toml" in bad[0]["reason"]
    # the parser's own reason, not only that the file cannot be read
    assert "is not valid TOML" in bad[0]["reason"], bad[0]["reason"]
    assert cli("design", folder / "b.toml").stderr.count("is not valid TOML") == 1
