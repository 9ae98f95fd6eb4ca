"""File output shared by the library and the CLI: whole files or nothing."""

from __future__ import annotations

__all__ = ["write_atomic", "check_output", "check_outputs", "PLOT_EXTENSIONS"]

#: the file types a plot is written as (matplotlib reads the type from the name)
PLOT_EXTENSIONS = (".png", ".pdf", ".svg")


def write_atomic(path, writer) -> str:
    """Write the file ``path`` all at once: ``writer(tmp)`` writes a temporary file beside it,
    which then replaces ``path`` (``os.replace``), so a reader or an error never sees half a
    file. The temporary file keeps the extension of ``path`` (for writers that read the
    format from it) and is removed if ``writer`` raises. Returns ``str(path)``.
    """
    import os

    path = os.fspath(path)
    directory, name = os.path.split(os.path.abspath(path))
    tmp = os.path.join(directory, f".{name}.tmp{os.getpid()}{os.path.splitext(name)[1]}")
    try:
        writer(tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return str(path)


def check_output(option: str, path, extensions=None) -> str:
    """``path`` if the file can be written there: in an existing folder that this process
    can write, not a folder itself, and named with one of ``extensions`` if given.
    Otherwise a ProblemError naming ``option``, so that an output is refused before the
    work whose result it is, not after it.
    """
    import os
    import tempfile

    from recopt.errors import ProblemError

    path = os.fspath(path)
    directory = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(directory):
        what = "is not a directory" if os.path.exists(directory) else "does not exist"
        raise ProblemError(option, path, f"a file in an existing directory ({directory} "
                                         f"{what})")
    if os.path.isdir(path):
        raise ProblemError(option, path, "a file name, not a directory")
    if extensions is not None and os.path.splitext(path)[1].lower() not in extensions:
        raise ProblemError(option, path, f"a {' or '.join(extensions)} file name")
    try:  # permissions, read-only file systems and quotas all show here
        fd, probe = tempfile.mkstemp(dir=directory, prefix=".recopt-probe-")
    except OSError as exc:
        raise ProblemError(option, path, f"a file in a directory this process can write "
                           f"({directory}: {exc.strerror})") from None
    os.close(fd)
    os.unlink(probe)
    return path


def check_outputs(outputs, inputs=()) -> None:
    """Check every output of one command before its work: each ``(option, path,
    extensions)`` of ``outputs`` whose path is not None by :func:`check_output`, then a
    ProblemError naming the option of an output that is one of ``inputs`` (the files the
    command reads; None entries are skipped) or the same file as an earlier output.
    """
    import os

    from recopt.errors import ProblemError

    given = [(option, path, ext) for option, path, ext in outputs if path is not None]
    for option, path, extensions in given:
        check_output(option, path, extensions)
    read = {os.path.realpath(f) for f in inputs if f is not None}
    seen = {}
    for option, path, _ in given:
        real = os.path.realpath(path)
        if real in read:
            raise ProblemError(option, path, "a new file, not one of the command's inputs")
        if real in seen:
            raise ProblemError(option, path, f"a file other than {seen[real]}")
        seen[real] = option
