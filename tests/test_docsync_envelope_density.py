"""`recopt envelope --density problem` says which density it keeps, in the output's units.

docs/batch-runs.md: `--density problem` keeps the file's density. problems/rpv_class1.toml
fixes rho = 0.001967 slug/ft^3, or with `--set atmosphere.density=mean` gives the "mean"
rule. The header named them by the problem's internal model names, "(value)" and "(mean)".
"""

from helpers import cli


def _density_note(path, *options):
    run = cli("envelope", path, "--over", "altitude=8000:12000:2", "--density", "problem",
              "--no-optimal", *options)
    assert run.returncode == 0, run.stderr
    return next(x for x in run.stdout.splitlines() if "design density" in x).strip()


def test_a_fixed_density_is_given_with_its_value():
    note = _density_note("problems/rpv_class1.toml")
    assert note == "design density: the problem file's fixed 0.001967 slug/ft^3 at every point"


def test_a_fixed_density_in_si():
    note = _density_note("problems/rpv_class1.toml", "--units", "si")
    # 0.001967 slug/ft^3 = 1.01375 kg/m^3 (1 slug/ft^3 = 515.379 kg/m^3)
    assert note == "design density: the problem file's fixed 1.01375 kg/m^3 at every point"


def test_the_mean_rule_is_named():
    note = _density_note("problems/rpv_class1.toml", "--set", "atmosphere.density=mean")
    assert note == ("design density: the problem file's rule, the mean of the 1976 "
                    "standard-atmosphere densities at ALT_0 and ALT_F")
