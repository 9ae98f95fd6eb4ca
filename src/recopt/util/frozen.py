"""The hash of a frozen dataclass that keys caches many times: computed once, not pickled.

A frozen object's fields cannot change, so neither can the hash of them; the object keeps
it after the first call. A ``str``'s hash differs between processes, so the kept hash is
left out of the pickled state: a copy or an unpickled object hashes anew.
"""

from __future__ import annotations

__all__ = ["hash_once", "state_without_hash"]


def hash_once(obj, key) -> int:
    """``hash(key(obj))``, kept on ``obj`` (a frozen dataclass) after the first call."""
    cached = obj.__dict__.get("_hash")
    if cached is None:
        cached = hash(key(obj))
        object.__setattr__(obj, "_hash", cached)
    return cached


def state_without_hash(obj) -> dict:
    """``obj``'s state to pickle: its fields, without the hash :func:`hash_once` kept."""
    state = dict(obj.__dict__)
    state.pop("_hash", None)
    return state
