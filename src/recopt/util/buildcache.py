"""A disk cache of built CasADi Functions (and what is built beside them), for the CLI.

Building a solver or a compiled program (its expressions, its derivatives, the solver's
set-up) costs several times loading the same Function from its serialized form, and a
command line process builds each anew. :func:`built` returns what a build function
returns, read from the cache where a valid entry exists, else built and stored.

Off unless turned on (:func:`enable`, or :func:`turned_on` for a block: the CLI turns it
on while a command runs; a library user may), and off whatever
is asked while the environment variable ``RECOPT_NO_CACHE`` is set (to anything but ""
or "0"). The entries live in ``RECOPT_CACHE_DIR`` if it is set, else
``$XDG_CACHE_HOME/recopt`` (``~/.cache/recopt``); deleting the directory clears the cache.

An entry is trusted only if everything it was built from is the same: its key names the
object (the kind and the repr of the structure it was built for), the CasADi, numpy and
Python versions, the machine, and the size and modification time of every source file
of the package (the fingerprint by which Python itself trusts its compiled bytecode).
A file that cannot be read, that is not the current user's, that another version wrote,
whose checksum fails or that does not load is a miss: the object is built again (and the
entry replaced). Entries are written to a temporary file first and renamed into place,
so a reader never sees half an entry; a directory that cannot be written only means no
entry is stored. The directory is kept below :data:`MAX_BYTES` (least recently used
entries removed first).
"""

from __future__ import annotations

import contextlib
import os

__all__ = ["MAX_BYTES", "built", "cache_dir", "enable", "enabled", "fingerprint", "disable",
           "prune", "turned_on"]

#: most bytes the directory holds (entries of 0.1-0.5 MB: a few hundred structures)
MAX_BYTES = 64 * 1024 * 1024
#: the first bytes of every entry (a file without them is not an entry)
_MAGIC = b"recopt build cache 1\n"
#: the suffix of an entry's file name (any other file of the directory is left alone)
_SUFFIX = ".fn"
#: the suffix of an entry being written (renamed to its entry's name when complete)
_PART = ".part"
#: CasADi's files the built objects depend on beyond its version: its Python module, its
#: core library and the solvers' plugins (Linux names; elsewhere they count as missing)
_CASADI_FILES = ("casadi.py", "_casadi.so", "libcasadi.so", "libcasadi_nlpsol_ipopt.so",
                 "libcasadi_nlpsol_fatrop.so", "libipopt.so", "libfatrop.so")
_STATE = {"enabled": False, "fingerprint": None}
#: modules whose classes an entry may hold (an entry is a pickle: nothing else is loaded)
_MODULES = ("recopt.",)
_CLASSES = {("casadi.casadi", "Function")}


def enable() -> None:
    """Use the disk cache in this process (unless ``RECOPT_NO_CACHE`` is set)."""
    _STATE["enabled"] = True


def disable() -> None:
    """Stop using the disk cache in this process."""
    _STATE["enabled"] = False


@contextlib.contextmanager
def turned_on():
    """The disk cache used inside the ``with`` block (unless ``RECOPT_NO_CACHE`` is set),
    as before it after (a CLI command run in a Python process leaves it as it was)."""
    before = _STATE["enabled"]
    _STATE["enabled"] = True
    try:
        yield
    finally:
        _STATE["enabled"] = before


def enabled() -> bool:
    """Whether :func:`built` reads and writes the disk cache now."""
    return _STATE["enabled"] and os.environ.get("RECOPT_NO_CACHE", "") in ("", "0")


def cache_dir() -> str:
    """The cache's directory: ``RECOPT_CACHE_DIR``, else ``$XDG_CACHE_HOME/recopt``, else
    ``~/.cache/recopt``."""
    own = os.environ.get("RECOPT_CACHE_DIR")
    if own:
        return own
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "recopt")


def fingerprint() -> str:
    """What every entry depends on beyond its own key (versions, machine, source files)."""
    if _STATE["fingerprint"] is None:
        import platform
        import sys

        import casadi
        import numpy

        h = _Digest()
        h.update(f"{casadi.__version__} {numpy.__version__} {sys.version} "
                 f"{platform.machine()}".encode())
        _stat_sources(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), h)
        home = os.path.dirname(os.path.abspath(casadi.__file__))
        for name in _CASADI_FILES:
            try:
                st = os.stat(os.path.join(home, name))
                h.update(f"{name} {st.st_size} {st.st_mtime_ns}\n".encode())
            except OSError:  # not on this platform (another library suffix)
                h.update(f"{name} -\n".encode())
        _STATE["fingerprint"] = h.hexdigest()
    return _STATE["fingerprint"]


def _stat_sources(root: str, h) -> None:
    """Add the name, size and modification time of every Python source file under
    ``root`` to the hash ``h``, in a fixed order (names relative to ``root``)."""
    pending = [("", root)]
    while pending:
        rel, here = pending.pop()
        with os.scandir(here) as it:
            entries = sorted(it, key=lambda e: e.name)
        folders = []
        for entry in entries:
            if entry.is_dir(follow_symlinks=False):
                if entry.name != "__pycache__":
                    folders.append((rel + entry.name + os.sep, entry.path))
            elif entry.name.endswith(".py"):
                st = entry.stat()
                h.update(f"{rel}{entry.name} {st.st_size} {st.st_mtime_ns}\n".encode())
        pending.extend(reversed(folders))


class _Digest:
    """A 64-bit digest of bytes (two CRC-32s): an entry's name and checksum.

    Not cryptographic, and it need not be: an entry holds its whole key and is used only
    where that key is the one asked for, so two keys of one digest only share a file (each
    a miss for the other), and a damaged entry fails its checksum or its load. zlib is
    loaded in microseconds where hashlib loads OpenSSL.
    """

    def __init__(self, data: bytes = b""):
        self.a, self.b = 0, 1
        self.update(data)

    def update(self, data: bytes) -> None:
        import zlib

        self.a = zlib.crc32(data, self.a)
        self.b = zlib.crc32(data, self.b ^ 0x5BD1E995)

    def digest(self) -> bytes:
        return self.a.to_bytes(4, "little") + self.b.to_bytes(4, "little")

    def hexdigest(self) -> str:
        return self.digest().hex()


def built(kind: str, key, build):
    """``build()``, or the object it returned before for the same ``kind`` and ``key``.

    Parameters
    ----------
    kind : str
        What is built (e.g. "nlpsol"), part of the key.
    key : object
        What the object is built from; its ``repr`` must name every input of ``build``
        (a frozen dataclass of the structure).
    build : callable
        Builds the object: CasADi Functions, and recopt's classes, lists, tuples, numbers
        and strings.

    Returns
    -------
    object
        What ``build()`` returns (from the cache: an equal object, loaded).
    """
    if not enabled():
        return build()
    material = f"{kind}\n{key!r}\n{fingerprint()}".encode()
    path = os.path.join(cache_dir(), _Digest(material).hexdigest() + _SUFFIX)
    hit = _read(path, material)
    if hit is not None:
        return hit[0]
    obj = build()
    _write(path, material, obj)
    return obj


def _read(path: str, material: bytes):
    """(the entry's object,) or None for a miss (any failure to read or load it)."""
    try:
        with open(path, "rb") as f:
            if os.fstat(f.fileno()).st_uid != os.getuid():
                return None
            data = f.read()
    except (OSError, AttributeError):  # no such entry, unreadable (AttributeError: no getuid)
        return None
    head = _MAGIC + len(material).to_bytes(8, "little") + material
    if not data.startswith(head) or len(data) < len(head) + 16:
        return None
    size = int.from_bytes(data[len(head):len(head) + 8], "little")
    digest, payload = data[len(head) + 8:len(head) + 16], data[len(head) + 16:]
    if len(payload) != size or _Digest(payload).digest() != digest:
        return None
    try:
        obj = _load(payload)
    except Exception:  # noqa: BLE001 - whatever a damaged entry raises, it is a miss
        return None
    try:
        os.utime(path)  # recently used: removed last
    except OSError:
        pass
    return (obj,)


def _load(payload: bytes):
    """Unpickle an entry, loading no class but CasADi's Function and recopt's own."""
    import io
    import pickle

    class Loader(pickle.Unpickler):
        def find_class(self, module, name):
            if (module, name) in _CLASSES or module.startswith(_MODULES):
                return super().find_class(module, name)
            raise pickle.UnpicklingError(f"{module}.{name} is not allowed in a cache entry")

    return Loader(io.BytesIO(payload)).load()


def _write(path: str, material: bytes, obj) -> None:
    """Store ``obj`` at ``path`` (atomically), then keep the directory below MAX_BYTES; a
    failure (a read-only directory, a full disk, an object that does not pickle) stores
    nothing."""
    import pickle

    try:
        payload = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    except Exception:  # noqa: BLE001 - an object that cannot be stored is simply not cached
        return
    folder = os.path.dirname(path)
    tmp = None
    try:
        os.makedirs(folder, mode=0o700, exist_ok=True)
        tmp = f"{path}.{os.getpid()}.{os.urandom(4).hex()}{_PART}"
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        with os.fdopen(fd, "wb") as f:
            f.write(_MAGIC + len(material).to_bytes(8, "little") + material
                    + len(payload).to_bytes(8, "little") + _Digest(payload).digest()
                    + payload)
        os.replace(tmp, path)
        tmp = None
        prune(folder, _SUFFIX, (_PART,), MAX_BYTES)
    except OSError:
        pass
    finally:
        if tmp is not None:
            try:
                os.unlink(tmp)
            except OSError:
                pass


def prune(folder: str, suffix: str, leftovers: tuple, max_bytes: int) -> None:
    """Remove the least recently used files named ``*suffix`` of ``folder`` until they hold
    at most ``max_bytes``, and the files named ``*leftovers`` older than an hour (what
    writers that ended before renaming their file into place left)."""
    import time

    entries = []
    stale = time.time_ns() - 3600 * 10**9
    for entry in os.scandir(folder):
        if not entry.is_file(follow_symlinks=False):
            continue
        st = entry.stat(follow_symlinks=False)
        if entry.name.endswith(suffix):
            entries.append((st.st_mtime_ns, st.st_size, entry.path))
        elif entry.name.endswith(leftovers) and st.st_mtime_ns < stale:
            entries.append((0, 0, entry.path))
    total = sum(size for _, size, _ in entries)
    for mtime, size, path in sorted(entries):
        if mtime and total <= max_bytes:
            break
        try:
            os.unlink(path)
            total -= size
        except OSError:
            pass
