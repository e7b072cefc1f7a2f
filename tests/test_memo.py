"""common._memo.by_identity: one computation per object, never a stale or shared value."""

from __future__ import annotations

from common._memo import by_identity


def test_by_identity_computes_once_per_object_and_keeps_equal_objects_apart() -> None:
    calls: list[object] = []

    @by_identity(maxsize=3)
    def length(obj: tuple[int, ...]) -> int:
        calls.append(obj)
        return len(obj)

    a, b = (1, 2), tuple([1, 2])  # equal, distinct objects
    assert a == b and a is not b
    assert [length(a), length(a), length(b), length(a)] == [2, 2, 2, 2]
    assert len(calls) == 2 and calls[0] is a and calls[1] is b
    for k in range(4):  # fills the cache past maxsize: it is emptied, then refilled
        assert length(tuple(range(k))) == k
    assert length(a) == 2
    assert len(calls) == 7  # a computed again after the cache was emptied
