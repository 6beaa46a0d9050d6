"""Every cache of the library, in one place: bounded, counted, and switchable off.

The MPC reuses what depends on the structure of its preview only: horizon
skeletons, condensed matrices, Hessians, selection matrices, the substep
matrices of the clearance audit. Each such cache is a :class:`Memo`
created here by :func:`memo`; a memo holds at most ``size`` entries (it is
emptied when full: turning walks with ever-new yaws never grow it) and
counts its hits and misses.

``set_enabled(False)`` (or ``with disabled():``) turns every memo off:
values are then rebuilt on every call, which is what a test uses to prove
that cached and uncached runs are identical. Per-object memos (a horizon's
derived matrices) live and die with their object and need no bound.
"""

from __future__ import annotations

import contextlib
import dataclasses
from collections.abc import Callable, Hashable, Iterator
from typing import Any

__all__ = [
    "Memo",
    "memo",
    "set_enabled",
    "enabled",
    "disabled",
    "clear_all",
    "stats",
    "hash_once",
    "state_without_hash",
    "DEFAULT_SIZE",
]

#: entries per memo: steady walking needs a few dozen; the bound keeps a long training run with
#: ever-new yaws at a few tens of MB per process
DEFAULT_SIZE = 512

_ENABLED = [True]
_MEMOS: dict[str, Memo] = {}


class Memo:
    """A bounded mapping from hashable keys to built values (see the module docstring)."""

    __slots__ = ("name", "size", "data", "hits", "misses")

    def __init__(self, name: str, size: int = DEFAULT_SIZE) -> None:
        self.name = name
        self.size = int(size)
        self.data: dict[Hashable, Any] = {}
        self.hits = 0
        self.misses = 0

    def get(self, key: Hashable, build: Callable[[], Any]) -> Any:
        """The value for key, built (and kept, while caching is on) on a miss."""
        if not _ENABLED[0]:
            return build()
        v = self.data.get(key, _MISSING)
        if v is not _MISSING:
            self.hits += 1
            return v
        self.misses += 1
        v = build()
        if len(self.data) >= self.size:
            self.data.clear()
        self.data[key] = v
        return v

    def lookup(self, key: Hashable) -> Any:
        """The value kept for key, or None (always None while caching is off)."""
        if not _ENABLED[0]:
            return None
        v = self.data.get(key)
        if v is None:
            self.misses += 1
        else:
            self.hits += 1
        return v

    def put(self, key: Hashable, value: Any) -> None:
        """Keep a value built elsewhere (nothing while caching is off)."""
        if _ENABLED[0]:
            if len(self.data) >= self.size:
                self.data.clear()
            self.data[key] = value

    def clear(self) -> None:
        self.data.clear()

    def __len__(self) -> int:
        return len(self.data)


_MISSING = object()


def memo(name: str, size: int = DEFAULT_SIZE) -> Memo:
    """The process-wide memo of that name (created on first use)."""
    m = _MEMOS.get(name)
    if m is None:
        m = _MEMOS[name] = Memo(name, size)
    return m


def set_enabled(on: bool) -> None:
    """Turn every memo on or off (off also empties them)."""
    _ENABLED[0] = bool(on)
    if not on:
        clear_all()


def enabled() -> bool:
    return _ENABLED[0]


@contextlib.contextmanager
def disabled() -> Iterator[None]:
    """Run a block with every memo off; the previous state is restored afterwards."""
    before = _ENABLED[0]
    set_enabled(False)
    try:
        yield
    finally:
        set_enabled(before)


def clear_all() -> None:
    for m in _MEMOS.values():
        m.clear()


def stats() -> dict[str, tuple[int, int, int]]:
    """(entries, hits, misses) per memo."""
    return {name: (len(m), m.hits, m.misses) for name, m in _MEMOS.items()}


def hash_once(self) -> int:
    """A frozen dataclass's hash, computed once and kept on the instance (for objects in memo keys).

    Use as ``__hash__ = hash_once`` in the class body (so that @dataclass keeps it); equality stays the
    dataclass's, by fields.
    """
    h = self.__dict__.get("_hash")
    if h is None:
        h = hash(tuple(getattr(self, f.name) for f in dataclasses.fields(self)))
        object.__setattr__(self, "_hash", h)
    return h


def state_without_hash(self) -> dict:
    """Pickled state of a :func:`hash_once` class: without the kept hash (a str hash differs per process)."""
    return {k: v for k, v in self.__dict__.items() if k != "_hash"}
