"""Memoising a function of one immutable object by the object's identity.

For values computed on every evaluation from an object that itself is reused
(a frozen config's JSON, a primitive set's lookup tables), where hashing or
serialising the object costs more than the work it keys.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import TypeVar

__all__ = ["by_identity"]

K = TypeVar("K")
V = TypeVar("V")


def by_identity(maxsize: int = 64) -> Callable[[Callable[[K], V]], Callable[[K], V]]:
    """Decorator: cache ``fn(obj)`` per object (``obj`` must not change). The cache
    holds the objects it keys, so an id is never reused while stored; it is emptied
    when full."""

    def decorate(fn: Callable[[K], V]) -> Callable[[K], V]:
        memo: dict[int, tuple[K, V]] = {}

        @functools.wraps(fn)
        def cached(obj: K) -> V:
            hit = memo.get(id(obj))
            if hit is not None and hit[0] is obj:
                return hit[1]
            value = fn(obj)
            if len(memo) >= maxsize:
                memo.clear()
            memo[id(obj)] = (obj, value)
            return value

        return cached

    return decorate
