"""A study's memory, held by whoever runs the study (nothing global): ``Memo`` keeps each result
computed once per key, frozen (``frozen``: mappings read-only, lists as tuples, arrays read-only), so
a report and a reproduction that need the same minute-long study share one run by sharing one
``Memo``, and no caller can change what another gets."""

from __future__ import annotations

from collections.abc import Callable, Hashable, Mapping
from types import MappingProxyType
from typing import Any

import numpy as np


def frozen(x: Any) -> Any:
    """``x`` made read-only all the way down: dicts become read-only mappings, lists tuples, NumPy
    arrays read-only copies; other values (frozen dataclasses, numbers, strings) as they are."""
    if isinstance(x, np.ndarray):
        y = x.copy()
        y.setflags(write=False)
        return y
    if isinstance(x, Mapping):
        return MappingProxyType({k: frozen(v) for k, v in x.items()})
    if type(x) in (list, tuple):  # not a named tuple: its fields stay its own
        return tuple(frozen(v) for v in x)
    return x


class Memo:
    """Results computed once per key (a study's name and its arguments, which include what the
    results depend on) and returned frozen."""

    def __init__(self) -> None:
        self._done: dict[Hashable, Any] = {}

    def __call__(self, key: Hashable, compute: Callable[[], Any]) -> Any:
        """``frozen(compute())``, computed on the first call with ``key`` (its type is the frozen form's)."""
        if key not in self._done:
            self._done[key] = frozen(compute())
        return self._done[key]


def once(memo: Memo | None, key: Hashable, compute: Callable[[], Any]) -> Any:
    """``compute()`` kept in ``memo`` under ``key`` (frozen), or computed afresh (frozen) without one."""
    return (memo or Memo())(key, compute)
