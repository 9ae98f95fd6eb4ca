"""Walkthrough: ``recopt simulate --design FILE.json`` refuses a file no design is.

Found editing the JSON of ``recopt design problems/rpv_class1.toml --json``: a file with
no stages stopped with "internal error (ValueError: max() arg is an empty sequence)",
and a q0 that is not a number with "internal error (ValueError: could not convert
string to float: 'abc')", both exit 3; a negative q0 was flown.
"""

import json

import pytest

from helpers import cli, problem_path

RPV = problem_path("rpv_class1.toml")


@pytest.fixture(scope="module")
def rpv_design_json():
    done = cli("design", RPV, "--json")
    return json.loads(done.stdout)


@pytest.mark.parametrize("edit,why", [
    (lambda d: d.update(stages=[]), "at least one stage"),
    (lambda d: d.update(q0="abc"), "a number q0 and stages"),
    (lambda d: d.update(q0=-5.0), "q0 = -5: a positive dynamic pressure"),
])
def test_a_file_that_is_no_design_is_bad_input(tmp_path, rpv_design_json, edit, why):
    data = json.loads(json.dumps(rpv_design_json))
    edit(data)
    path = tmp_path / "design.json"
    path.write_text(json.dumps(data))
    done = cli("simulate", RPV, "--design", path)
    assert done.returncode == 2 and done.stdout == ""
    line, = done.stderr.strip().splitlines()
    assert line.startswith("recopt: error: --design = ") and why in line


def test_a_design_that_cannot_be_flown_is_still_an_answer(tmp_path, rpv_design_json):
    # an alpha out of [0, 1) is a design recopt design can print: "cannot be flown", exit 1
    data = json.loads(json.dumps(rpv_design_json))
    data["stages"][0]["alpha"] = 1.5
    path = tmp_path / "design.json"
    path.write_text(json.dumps(data))
    done = cli("simulate", RPV, "--design", path)
    assert done.returncode == 1 and "cannot be flown" in done.stdout
