"""Per-process state of the jobs a worker runs: what a job needs that is costly to build (a grid's policy,
scenes and grasp sets), built once per key in each process and reused by the jobs that follow.

One key is current; the :data:`KEEP` most recently left ones are kept aside (a sweep runs one grid per point
through one pool, and comes back to earlier points rung after rung). The state is a cache only: a job's
result never depends on whether its state was built for it or reused.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable
from typing import Any

#: States kept aside besides the current one.
KEEP = 8

_CURRENT: dict = {}
_ASIDE: dict = {}


def process_state(key: Hashable, build: Callable[[], Any]) -> Any:
    """This process's state for ``key``: the current one, one kept aside, or ``build()`` (then current)."""
    if _CURRENT and _CURRENT["key"] == key:
        return _CURRENT["value"]
    if _CURRENT:
        _ASIDE.pop(_CURRENT["key"], None)
        _ASIDE[_CURRENT["key"]] = _CURRENT["value"]
        while len(_ASIDE) > KEEP:
            _ASIDE.pop(next(iter(_ASIDE)))
    _CURRENT.clear()
    value = _ASIDE.pop(key) if key in _ASIDE else build()
    _CURRENT.update(key=key, value=value)
    return value
