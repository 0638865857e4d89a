"""``known``: an optional value a test's setup makes certain, asserted and narrowed."""

from __future__ import annotations

from typing import TypeVar

_T = TypeVar("_T")


def known(value: _T | None) -> _T:
    """``value``, asserted not None (for mypy as much as for the test)."""
    assert value is not None
    return value
