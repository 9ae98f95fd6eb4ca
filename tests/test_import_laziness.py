"""`recopt --help` stays quick: no heavy library is imported by the CLI's parser."""

import subprocess
import sys

import pytest

HEAVY = ["casadi", "scipy.integrate", "cvxpy", "matplotlib", "dask", "pandas", "pint"]


def test_cli_parser_imports_no_heavy_library():
    code = (
        "import sys, recopt.cli; recopt.cli.build_parser(); "
        f"print([m for m in {HEAVY!r} if m in sys.modules])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", f"imported at --help time: {out.stdout}"


def test_import_recopt_imports_no_solver_integrator_or_plotting():
    code = (
        "import sys, recopt; "
        f"print([m for m in {HEAVY!r} if m in sys.modules])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", f"imported by `import recopt`: {out.stdout}"


@pytest.mark.slow
def test_api_names_resolve_to_functions_not_modules():
    # the packages are named apart from the functions (optimizer/ vs optimize), so importing a
    # package never replaces the function of the same role on `recopt`
    code = (
        "import recopt, recopt.optimizer, recopt.simulator, recopt.procedure, recopt.batch; "
        "print(all(callable(getattr(recopt, n)) for n in "
        "('design', 'evaluate', 'optimize', 'simulate', 'run_batch', 'envelope', "
        "'load_problem')), recopt.procedure.evaluate.__name__)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["True", "evaluate"], out.stdout + out.stderr


def _modules_after(code):
    out = subprocess.run([sys.executable, "-c", code + "; import sys; print(sorted(m for m in "
                          "('cvxpy', 'scipy.optimize', 'recopt.optimizer.solve', "
                          "'recopt.optimizer.formulation') if m in sys.modules))"],
                         capture_output=True, text=True, check=True)
    return out.stdout.strip().splitlines()[-1]


@pytest.mark.slow
def test_default_certificate_imports_no_cvxpy():
    # where the problem is convex the default check is the duality gap (recopt.optimizer.kkt), so a
    # certified optimum needs neither cvxpy nor scipy.optimize
    code = ("from helpers import problem; "
            "from recopt.optimizer import optimize; "
            "r = optimize(problem('low_g').with_values("
            "final_altitude=None), 'altitude', stages=6, diagnose=False); "
            "assert r.certified_by == 'kkt', r.check")
    loaded = _modules_after("import sys; sys.path.insert(0, 'tests'); " + code)
    assert "cvxpy" not in loaded and "scipy.optimize" not in loaded, loaded


def test_optimizer_constants_import_no_formulation():
    # the CLI's --objective and --free choices come from the constants alone
    loaded = _modules_after("from recopt.optimizer import OBJECTIVES, FREE_VARIABLES")
    assert loaded == "[]", loaded


def test_a_batch_module_imports_no_other_batch_module():
    # the optimizer's watchdog uses recopt.batch.procwatch on every FATROP call; the package's
    # names resolve on first use (PEP 562), so that import loads no sweep, pool or table code
    code = ("import sys, recopt.batch.procwatch; "
            "print(sorted(m for m in sys.modules if m.startswith('recopt.batch')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "['recopt.batch', 'recopt.batch.procwatch']", out.stdout


def test_a_quantity_in_the_reports_own_unit_is_read_without_pint():
    # "10 psf" (a dispersion's width, a problem-file value) is the number itself: reading it
    # pays no pint registry; a quantity in another unit still goes through pint
    from recopt.units import REPORT_UNITS

    cases = [(f"2.5 {unit}", kind) for kind, (unit, _) in REPORT_UNITS.items() if unit]
    code = ("import sys; from recopt.units import parse_quantity as p; "
            f"print([p(text, kind) for text, kind in {cases!r}], 'pint' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    values, pint_loaded = out.stdout.rsplit(" ", 1)
    assert pint_loaded.strip() == "False", out.stdout
    assert eval(values) == [2.5] * len(cases)
    from recopt.units import registry

    ureg = registry()  # what pint itself gives for each: the same number
    assert [ureg.Quantity(2.5, text.split(" ", 1)[1]).to(REPORT_UNITS[kind][0]).magnitude
            for text, kind in cases] == [2.5] * len(cases)
