"""A study's memory (softbot.studies.engines.memo): each result computed once per key in the Memo its caller
holds, nothing kept between callers, and what it returns is read-only all the way down."""

from __future__ import annotations

import numpy as np
import pytest

from softbot.studies.engines.memo import Memo, frozen, once


def test_a_memo_computes_each_key_once_and_nothing_is_kept_without_one():
    calls: list[int] = []

    def study() -> dict:
        calls.append(1)
        return {"speed": np.arange(3.0), "curves": [{"f": np.ones(2)}], "name": "x"}

    memo = Memo()
    a, b = memo(("s", 1), study), memo(("s", 1), study)
    assert a is b and len(calls) == 1
    memo(("s", 2), study)
    assert len(calls) == 2
    once(None, ("s", 1), study)
    once(None, ("s", 1), study)  # no memo: computed afresh each time
    assert len(calls) == 4


def test_results_are_frozen_all_the_way_down():
    r = frozen({"speed": np.arange(3.0), "curves": [{"f": np.ones(2)}], "pair": (1, [2])})
    with pytest.raises(TypeError):
        r["speed"] = 0  # type: ignore[index]
    with pytest.raises(ValueError):
        r["speed"][0] = 1.0
    with pytest.raises(ValueError):
        r["curves"][0]["f"][0] = 0.0
    assert isinstance(r["curves"], tuple) and r["pair"] == (1, (2,))
    src = np.zeros(2)
    frozen(src)
    src[0] = 1.0  # the caller's own array stays writable: the frozen one is a copy


def test_no_study_is_cached_at_module_level():
    """The paper studies keep no results between callers (issue 20): no functools cache on them."""
    import importlib

    for name in ("crawler_studies", "crawler_identify", "bristle_walk", "bristle_inputs", "reproduce.bristle_robot",
                 "reproduce.piezo_crawler", "bristle_studies"):
        mod = importlib.import_module(f"softbot.studies.papers.{name}")
        cached = [k for k, v in vars(mod).items() if callable(v) and hasattr(v, "cache_clear")]
        assert not cached, f"{name}: {cached}"
