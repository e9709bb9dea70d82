"""The timer the benchmarks share (imported by the scripts in this folder)."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any


def best(fn: Callable[[], Any], repeat: int = 3) -> float:
    """The shortest of ``repeat`` wall times of fn(). [s]"""
    out = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return min(out)


def control_poles_rate(mats: Any, n: int) -> float:
    """Points/s of python-control's ``ss(A, 0, 0, 0).poles()`` over the first ``n`` of a
    stack of prebuilt closed-loop matrices (what a user would otherwise write)."""
    import control
    import numpy as np

    sub = mats[:n]
    b = np.zeros((mats.shape[1], 1))
    c = np.zeros((1, mats.shape[1]))
    t = time.perf_counter()
    for a in sub:
        control.ss(a, b, c, 0).poles()
    return sub.shape[0] / (time.perf_counter() - t)
