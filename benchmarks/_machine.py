"""The machine a benchmark ran on, as Markdown lines (shared by every ``benchmarks/*.py``).

Usage from a benchmark script (run as ``python benchmarks/bench_x.py``, so this folder is on
``sys.path``)::

    from _machine import machine_lines
    lines += ["## Machine", "", *machine_lines(), ""]

Nothing here is imported by the package or the tests.
"""

from __future__ import annotations

import os
import platform
import subprocess

#: (distribution name on PyPI, name printed) of the libraries whose versions are reported.
LIBRARIES = (("numpy", "numpy"), ("scipy", "SciPy"), ("casadi", "CasADi"), ("pandas", "pandas"),
             ("pyarrow", "pyarrow"), ("dask", "dask"))


def _run(cmd) -> str:
    try:
        return subprocess.run(cmd, capture_output=True, text=True, timeout=10).stdout
    except (OSError, subprocess.SubprocessError):
        return ""


def _version(dist: str) -> str:
    # the installed distribution's metadata: no import, so casadi or dask cost nothing here
    from importlib import metadata

    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return "not installed"


def machine_lines(libraries=LIBRARIES) -> list:
    """The machine, as Markdown list items (one string per line, no trailing newline).

    Parameters
    ----------
    libraries : sequence of (str, str)
        (distribution name, printed name) of the libraries whose versions are listed.

    Returns
    -------
    list of str
        ``- nproc: ...``, ``- CPU: ...`` (``lscpu`` Model name), ``- memory: ... GiB``,
        ``- load average (1, 5, 15 min): ...`` (when this is called: call it at the start of
        the run), ``- OS: ...`` and ``- Python ..., <library> <version>, ...``.
    """
    nproc = _run(["nproc"]).strip() or str(os.cpu_count())
    model = next((line.split(":", 1)[1].strip() for line in _run(["lscpu"]).splitlines()
                  if line.startswith("Model name")), "") or platform.processor() or "?"
    mem = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    versions = ", ".join(f"{shown} {_version(dist)}" for dist, shown in libraries)
    return [
        f"- nproc: {nproc}",
        f"- CPU: {model}",
        f"- memory: {mem:.1f} GiB",
        f"- load average (1, 5, 15 min): {load} (other processes may share the cores)",
        f"- OS: {platform.platform()}",
        f"- Python {platform.python_version()}, {versions}",
    ]


if __name__ == "__main__":
    print("\n".join(machine_lines()))
