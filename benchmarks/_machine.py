"""The machine a benchmark ran on, and its results file (shared by every ``benchmarks/*.py``).

Usage from a benchmark script (run as ``python benchmarks/bench_x.py``, so this folder is on
``sys.path``)::

    from _machine import Results
    out = Results(__file__, "What it measures")   # at the start: the machine and its load
    ...                                          # measure
    out.write(lines)                             # results/x.md: title, machine, note, lines

Nothing here is imported by the package or the tests.
"""

from __future__ import annotations

import datetime
import os
import platform
import subprocess
from pathlib import Path

#: where each benchmark writes its Markdown results file
RESULTS = Path(__file__).resolve().parent / "results"
#: a 1-minute load average above this (at the start or the end of a run) marks the
#: figures as a loaded machine's: on 2 cores, another job had a core part of the time
LOADED = 1.0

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
        ``- load average (1, 5, 15 min): ...`` and ``- started: ... UTC`` (when this is
        called: call it at the start of the run), ``- OS: ...`` and ``- Python ...,
        <library> <version>, ...``.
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
        f"- started: {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC",
        f"- OS: {platform.platform()}",
        f"- Python {platform.python_version()}, {versions}",
    ]


class Results:
    """A benchmark's results file ``benchmarks/results/NAME.md``.

    Made at the start of the run, it holds the machine lines of that moment (so their load
    average is the run's); :meth:`write` puts the title, the machine, the loaded-machine
    note (when the load was above :data:`LOADED` at the start or at the end) and the
    script's own lines in the file, and prints them.

    Parameters
    ----------
    script : str
        The script's path (``__file__``).
    title : str
        What the benchmark measures (the file's heading, followed by the script's name).
    name : str, optional
        The results file's name without ``.md``; default the script's, less ``bench_``.
    libraries : sequence of (str, str)
        As :func:`machine_lines`.
    """

    def __init__(self, script, title, name=None, libraries=LIBRARIES):
        script = Path(script)
        self.script, self.title = script.name, title
        self.path = RESULTS / f"{name or script.stem.removeprefix('bench_')}.md"
        self.machine = machine_lines(libraries)
        self.load = os.getloadavg()[0]

    def text(self, lines) -> str:
        """The file's text: heading, machine, loaded-machine note, then ``lines``."""
        end = os.getloadavg()[0]
        note = ([f"**Loaded machine**: other processes shared the cores (1-minute load average "
                 f"{self.load:.2f} at the start, {end:.2f} at the end), so these are not "
                 "quiet-machine figures.", ""] if max(self.load, end) > LOADED else [])
        head = [f"# {self.title} (benchmarks/{self.script})", "", "Machine:", "",
                *self.machine, "", *note]
        return "\n".join(head + list(lines)).rstrip("\n") + "\n"

    def write(self, lines) -> Path:
        """Write the results file (replaced whole, never half-written) and print it."""
        text = self.text(lines)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        tmp = self.path.with_suffix(".md.tmp")
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, self.path)
        print(text, end="")
        return self.path


if __name__ == "__main__":
    print("\n".join(machine_lines()))
