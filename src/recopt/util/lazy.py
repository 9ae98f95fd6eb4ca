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
        Public name -> dotted name of the module that defines it; a name whose home is
        its own module (``"optimizer": "recopt.optimizer"``) is that module, so that
        ``recopt.optimizer.optimize_many`` works after ``import recopt`` alone.
    namespace : dict
        The package's ``globals()``: a name is kept there once loaded, so each loads once.
    """

    def __getattr__(name):
        module = homes.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        imported = importlib.import_module(module)
        value = imported if module == f"{package}.{name}" else getattr(imported, name)
        namespace[name] = value
        return value

    def __dir__():
        return sorted(set(namespace) | set(homes))

    return __getattr__, __dir__
