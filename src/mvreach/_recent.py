"""Recent: the one bounded memo of the hot paths (a control loop's, a preset's settings remembered).

A replanning loop gives the same settings again and again (the same sigma, weights and lag; the same preset and
arm), and each check or lookup of them costs microseconds of a call that should cost tens. Every such memo of
mvreach is a :class:`Recent`: a dict of at most ``size`` entries, emptied whole when full, so that a loop's few
settings stay remembered and a stream of new ones costs one ``clear`` every ``size`` calls (no ordering kept per
call, as an LRU would). Its values are what the checks or lookups returned: they must not depend on anything
that the key does not hold.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable
from typing import Generic, TypeVar

__all__ = ["Recent"]

K = TypeVar("K", bound=Hashable)
V = TypeVar("V")


class Recent(Generic[K, V]):
    """At most ``size`` remembered values by key, emptied when full (module docstring).

    Examples
    --------
    >>> from mvreach._recent import Recent
    >>> memo: Recent[str, int] = Recent(2)
    >>> memo.keep("a", 1), memo.get("a"), memo.get("b")
    (1, 1, None)
    >>> _ = memo.keep("b", 2); _ = memo.keep("c", 3)  # full: emptied, then "c" kept
    >>> len(memo), memo.get("a"), memo.get("c")
    (1, None, 3)
    """

    __slots__ = ("_size", "_values", "get")

    def __init__(self, size: int) -> None:
        if size < 1:
            raise ValueError(f"size must be >= 1, got {size}")
        self._size = size
        self._values: dict[K, V] = {}
        #: The value kept for a key, or None: the dict's own ``get`` (no call of Python code on the hot paths).
        self.get: Callable[[K], V | None] = self._values.get

    def keep(self, key: K, value: V) -> V:
        """Remember ``value`` for ``key`` (emptying the memo first when it is full) and return it."""
        values = self._values
        if len(values) >= self._size and key not in values:
            values.clear()
        values[key] = value
        return value

    def drop_where(self, stale: Callable[[V], bool]) -> None:
        """Forget every value for which ``stale(value)`` is true."""
        for key in [key for key, value in self._values.items() if stale(value)]:
            del self._values[key]

    def clear(self) -> None:
        """Forget everything."""
        self._values.clear()

    def __len__(self) -> int:
        return len(self._values)
