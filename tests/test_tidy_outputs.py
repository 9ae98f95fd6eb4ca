"""Every command's output files go through one check before any work.

``recopt.output.files.check_outputs``: each output's folder exists and takes files, the name
is a file name of the right type, and no output is one of the command's inputs or another of
its outputs. A refusal is bad input: exit 2, nothing on stdout, one stderr line naming the
option and its value; nothing is written or created.
"""

from __future__ import annotations

import pytest

from helpers import cli, problem, problem_path, refused

RPV = problem_path("rpv_class1.toml")
AFFDL = problem_path("rpv_class1_affdl.toml")
DISPERSIONS = problem_path("dispersions/generic.toml")
ENVELOPE_SWEEP = problem_path("sweeps/rpv_envelope_10k.toml")

_MC = ("montecarlo", AFFDL, "--dispersions", DISPERSIONS, "--samples", "100", "--workers",
       "0", "--no-progress")
_ENVELOPE = ("envelope", RPV, "--over", "altitude=5000:9000:2", "--no-optimal",
             "--no-progress")

#: (the command before its output option, the option, a file name it takes)
OUTPUTS = [
    (("design", RPV), "--plot-loads", "l.png"),
    (("simulate", RPV), "--plot", "s.png"),
    (("simulate", RPV), "--csv", "h.csv"),
    (_ENVELOPE, "--csv", "e.csv"),
    (_ENVELOPE, "--plot", "e.png"),
    (_MC, "--out", "m.parquet"),
    (_MC, "--out", "m.csv"),
    (_MC, "--plot", "m.png"),
    (("report", RPV, "--no-progress"), "-o", "r.html"),
    (("report", RPV, "--no-progress"), "--pdf", "r.pdf"),
]
#: the same of recopt batch, whose inputs are its sweep and problem files
BATCH_OUTPUTS = [
    (("batch", ENVELOPE_SWEEP, "--workers", "0", "--no-progress"), "--out", "b.csv"),
    (("batch", ENVELOPE_SWEEP, "--workers", "0", "--no-progress"), "--parquet", "b.parquet"),
    (("batch", ENVELOPE_SWEEP, "--workers", "0", "--no-progress"), "--plot", "b.png"),
]


@pytest.mark.parametrize("command, option, name", OUTPUTS + BATCH_OUTPUTS)
def test_an_output_in_a_missing_folder_is_refused_and_no_folder_made(tmp_path, command,
                                                                     option, name):
    # recopt montecarlo --out made the missing folder, where every other output refuses it
    missing = tmp_path / "missing"
    run = cli(*command, option, missing / name)
    refused(run, option, "does not exist")
    assert not missing.exists()


@pytest.mark.parametrize("command, option, name", OUTPUTS)
def test_an_output_that_is_the_problem_file_is_refused(tmp_path, monkeypatch, command, option,
                                                       name):
    # was: recopt envelope --csv PROBLEM.toml wrote its table over the problem file (exit
    # 0), and so did recopt simulate --csv with a problem file named .csv; the problem file
    # here has the output's name, so no file-type check can be what refuses it
    monkeypatch.chdir(tmp_path)  # recopt report's default -o is written here
    source = RPV if command[0] != "montecarlo" else AFFDL
    path = tmp_path / name
    path.write_bytes(source.read_bytes())
    argv = [path if a == source else a for a in command]
    run = cli(*argv, option, path)
    refused(run, option, "inputs")
    assert path.read_bytes() == source.read_bytes()


def test_a_batch_output_that_is_one_of_its_problem_files_is_refused(tmp_path):
    # a folder of problems: each file is an input, whatever its name
    folder = tmp_path / "cases"
    folder.mkdir()
    (folder / "a.toml").write_bytes(RPV.read_bytes())
    # (a problem file is .toml, so the table's type refuses it before the inputs are read)
    run = cli("batch", folder, "--out", folder / "a.toml", "--workers", "0", "--no-progress")
    refused(run, "--out", "a .csv file name")
    assert (folder / "a.toml").read_bytes() == RPV.read_bytes()


def test_a_batch_output_that_is_its_sweeps_base_problem_is_refused(tmp_path):
    # was: recopt batch SWEEP --out BASE.toml wrote the table over the problem file the
    # sweep's [base] names (exit 0); only the sweep file itself was refused
    # (a base problem named .csv: any other name is refused by the table's type first)
    base = tmp_path / "base.csv"
    base.write_bytes(RPV.read_bytes())
    sweep = tmp_path / "s.toml"
    sweep.write_text('[base]\nfile = "base.csv"\n\n[sweep]\n'
                     '"deployment.weight" = [4500.0, 6000.0]\n')
    run = cli("batch", sweep, "--out", base, "--workers", "0", "--no-progress")
    refused(run, "--out", "inputs")
    assert base.read_bytes() == RPV.read_bytes()


def test_a_montecarlo_output_that_is_its_dispersions_file_is_refused(tmp_path):
    path = tmp_path / "d.csv"
    path.write_bytes(DISPERSIONS.read_bytes())
    run = cli("montecarlo", AFFDL, "--dispersions", path, "--samples", "100", "--workers",
              "0", "--no-progress", "--out", path)
    refused(run, "--out", "inputs")
    assert path.read_bytes() == DISPERSIONS.read_bytes()


def test_envelope_outputs_are_two_files(tmp_path):
    # was: --csv e.png --plot e.png wrote the table, then the plot over it (exit 0); the
    # table must now be a .csv and the plot an image, so no name serves both
    run = cli(*_ENVELOPE, "--csv", tmp_path / "e.png", "--plot", tmp_path / "e.png")
    refused(run, "--csv", "a .csv file name")
    assert not (tmp_path / "e.png").exists()


def test_montecarlo_outputs_are_checked_before_the_design_is_made(tmp_path, monkeypatch):
    # --design optimal runs the optimizer before any sample: --out was checked only after
    # it, when run_montecarlo started; a design that is never made shows the order
    import recopt.montecarlo

    def nominal_design(*args, **kwargs):
        raise AssertionError("the design was made before the outputs were checked")

    monkeypatch.setattr(recopt.montecarlo, "nominal_design", nominal_design)
    run = cli("montecarlo", AFFDL, "--design", "optimal", "--samples", "100", "--workers",
              "0", "--no-progress", "--out", tmp_path / "missing" / "m.parquet")
    refused(run, "--out", "does not exist")


def test_run_montecarlo_refuses_an_out_in_a_missing_folder(tmp_path):
    # the library as the command: no folder is made for the sample table
    from recopt import design
    from recopt.errors import ProblemError
    from recopt.montecarlo import run_montecarlo

    out = tmp_path / "missing" / "m.parquet"
    with pytest.raises(ProblemError, match="does not exist"):
        run_montecarlo(design(problem("rpv_class1_affdl")), samples=10, workers=0, out=out)
    assert not out.parent.exists()


def test_design_plot_loads_with_every_stage_count_is_refused(tmp_path):
    # was: recopt design --stages all --plot-loads FILE printed the table, wrote no chart
    # and exited 0
    run = cli("design", RPV, "--stages", "all", "--plot-loads", tmp_path / "l.png")
    refused(run, "--plot-loads", "--stages all")
    assert not (tmp_path / "l.png").exists()


@pytest.mark.parametrize("command, option, wrong, allowed", [
    (("batch", ENVELOPE_SWEEP, "--workers", "0", "--no-progress"), "--out", "b.parquet", ".csv"),
    (("batch", ENVELOPE_SWEEP, "--workers", "0", "--no-progress"), "--parquet", "b.csv",
     ".parquet"),
    (_ENVELOPE, "--csv", "e.parquet", ".csv"),
])
def test_a_table_named_for_another_file_type_is_refused(tmp_path, command, option, wrong,
                                                        allowed):
    # batch --out b.parquet wrote CSV text into it, --parquet b.csv a Parquet file, and
    # envelope --csv e.parquet CSV, where simulate --csv and montecarlo --out refuse the name
    run = cli(*command, option, tmp_path / wrong)
    refused(run, option, f"a {allowed} file name")
    assert list(tmp_path.iterdir()) == []
