"""mvreach._recent.Recent: the bounded memo of the hot paths."""

from __future__ import annotations

import pytest

from mvreach._recent import Recent


def test_a_full_memo_is_emptied_before_a_new_key_is_kept() -> None:
    memo: Recent[int, str] = Recent(3)
    for key in range(3):
        assert memo.keep(key, str(key)) == str(key)
    assert len(memo) == 3 and [memo.get(key) for key in range(3)] == ["0", "1", "2"]
    memo.keep(1, "one")  # a kept key again: replaced, nothing forgotten
    assert len(memo) == 3 and memo.get(1) == "one"
    memo.keep(3, "3")  # a fourth key: the three forgotten
    assert len(memo) == 1 and memo.get(0) is None and memo.get(3) == "3"


def test_drop_where_and_clear_forget() -> None:
    memo: Recent[str, int] = Recent(8)
    for key, value in (("a", 1), ("b", 2), ("c", 3)):
        memo.keep(key, value)
    memo.drop_where(lambda value: value % 2 == 1)
    assert len(memo) == 1 and memo.get("b") == 2 and memo.get("a") is None
    memo.clear()
    assert len(memo) == 0 and memo.get("b") is None


def test_a_memo_holds_at_least_one_value() -> None:
    with pytest.raises(ValueError, match="size must be >= 1"):
        Recent(0)
