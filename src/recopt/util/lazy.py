"""A package's public names loaded on first use (PEP 562), so that importing the package
imports none of its modules until one of their names is asked for."""

import importlib


def lazy_api(package: str, homes: dict, namespace: dict):
    """``(__getattr__, __dir__)`` of the package named ``package``.

    Parameters
    ----------
    package : str
        The package's name (its ``__name__``), for the AttributeError of an unknown name.
    homes : dict
        Public name -> dotted name of the module that defines it.
    namespace : dict
        The package's ``globals()``: a name is kept there once loaded, so each loads once.
    """

    def __getattr__(name):
        module = homes.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module), name)
        namespace[name] = value
        return value

    def __dir__():
        return sorted(set(namespace) | set(homes))

    return __getattr__, __dir__
