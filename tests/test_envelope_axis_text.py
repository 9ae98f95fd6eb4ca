"""The envelope's text table writes each grid point as given: 1,000,000 ft, not 1e+06.

Found by the walkthrough: ``recopt envelope problems/rpv_class1.toml --over
altitude=5000:1e6:3`` wrote its first column as 5,000, 502,500 and 1e+06 (six significant
figures), one column in two notations.
"""

from helpers import cli, problem_path


def test_the_grid_column_reads_as_the_grid_was_given():
    done = cli("envelope", str(problem_path("rpv_class1")), "--over", "weight=4500:1000000:3",
               "--no-optimal")
    assert done.returncode in (0, 1), done.stderr
    lines = done.stdout.splitlines()
    rule = next(i for i, line in enumerate(lines) if line.startswith("---"))
    column = [line.split()[0] for line in lines[rule + 1:rule + 4]]
    # numpy.linspace(4500, 1e6, 3): 4,500, 502,250, 1,000,000 lbf
    assert column == ["4,500", "502,250", "1,000,000"]
