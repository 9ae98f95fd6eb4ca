"""The README's Python API reaches recopt.optimizer.optimize_many after `import recopt`
alone; that worked only once something had imported recopt.optimizer (the snippet's
recopt.optimize did), else AttributeError. The package's lazy __getattr__ now gives its
packages too (called here directly: in this process they may be imported already)."""

import importlib

import pytest

import recopt

MODULES = ["optimizer", "montecarlo", "core", "simulator", "batch", "units", "procedure"]


@pytest.mark.parametrize("name", MODULES)
def test_a_package_is_reached_through_the_lazy_api(name):
    assert recopt.__getattr__(name) is importlib.import_module(f"recopt.{name}")
    assert name in dir(recopt)


def test_a_package_is_no_name_of_the_star_import():
    assert not set(MODULES) & set(recopt.__all__)
