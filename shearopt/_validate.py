"""Validation at the door: every public function checks its inputs here, so that a bad
value gets one clear message naming the argument and its unit, never a NaN or a
traceback from deep inside.

Numbers may be Python or numpy scalars (``np.float32``, ``np.int64``, a 0-d array);
booleans, strings and None are refused where a number is expected.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["real", "integer", "choice", "axis", "flag"]


def _as_number(name: str, value: Any, unit: str) -> float:
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ValueError(
            f"{name} must be a real number [{unit}], got {value!r} ({type(value).__name__})"
        )
    out = float(value)
    if not math.isfinite(out):
        raise ValueError(f"{name} must be finite [{unit}], got {value!r}")
    return out


def real(
    name: str,
    value: Any,
    unit: str,
    *,
    lo: float | None = None,
    lo_open: bool = False,
    hi: float | None = None,
    hi_open: bool = False,
) -> float:
    """``value`` as a finite float in the given range, else ValueError naming it.

    Examples
    --------
    >>> real("alpha", np.float32(2.5), "N m^3 kg^-1", lo=0, lo_open=True)
    2.5
    """
    out = _as_number(name, value, unit)
    if lo is not None and (out < lo or (lo_open and out == lo)):
        rel = ">" if lo_open else ">="
        raise ValueError(f"{name} must be {rel} {lo:g} [{unit}], got {value!r}")
    if hi is not None and (out > hi or (hi_open and out == hi)):
        rel = "<" if hi_open else "<="
        raise ValueError(f"{name} must be {rel} {hi:g} [{unit}], got {value!r}")
    return out


def integer(
    name: str, value: Any, unit: str = "-", *, lo: int | None = 1, hi: int | None = None
) -> int:
    """``value`` as an int (numpy integers and integral floats accepted) in [lo, hi]."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ValueError(
            f"{name} must be an integer [{unit}], got {value!r} ({type(value).__name__})"
        )
    if not math.isfinite(float(value)) or int(value) != value:  # type: ignore[call-overload]
        raise ValueError(f"{name} must be an integer [{unit}], got {value!r}")
    out = int(value)  # type: ignore[call-overload]
    if lo is not None and out < lo:
        raise ValueError(f"{name} must be an integer >= {lo} [{unit}], got {value!r}")
    if hi is not None and out > hi:
        raise ValueError(f"{name} must be an integer <= {hi} [{unit}], got {value!r}")
    return out


def choice(name: str, value: Any, choices: Iterable[str]) -> str:
    """``value`` if it is one of ``choices`` (strings), else ValueError listing them."""
    opts = tuple(choices)
    if not isinstance(value, str) or value not in opts:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, opts))}, got {value!r}")
    return value


def flag(name: str, value: Any) -> bool:
    """A boolean argument (Python or numpy bool)."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be True or False, got {value!r}")
    return bool(value)


def axis(
    name: str,
    values: Any,
    unit: str,
    *,
    positive: bool = False,
    lo: float | None = None,
    hi: float | None = None,
    hi_open: bool = False,
    max_size: int | None = None,
) -> NDArray[Any]:
    """A 1-D axis of finite, distinct numbers (a scalar is a length-1 axis)."""
    if isinstance(values, (str, bytes)) or values is None:
        raise ValueError(f"{name} must be a number or a 1-D array of numbers [{unit}]")
    try:
        arr = np.atleast_1d(np.asarray(values, dtype=float))
    except (TypeError, ValueError):
        raise ValueError(
            f"{name} must be a number or a 1-D array of numbers [{unit}], got {values!r}"
        ) from None
    if arr.ndim != 1 or arr.size == 0:
        raise ValueError(f"{name} must be a non-empty 1-D array [{unit}]")
    if max_size is not None and arr.size > max_size:
        raise ValueError(f"{name} has {arr.size} values; at most {max_size} are allowed [{unit}]")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite [{unit}]")
    if positive and np.any(arr <= 0):
        raise ValueError(f"{name} must be > 0 [{unit}]")
    if lo is not None and np.any(arr < lo):
        raise ValueError(f"{name} must be >= {lo:g} [{unit}]")
    if hi is not None and (np.any(arr > hi) or (hi_open and np.any(arr == hi))):
        raise ValueError(f"{name} must be {'<' if hi_open else '<='} {hi:g} [{unit}]")
    if np.unique(arr).size != arr.size:
        raise ValueError(f"{name} has repeated values [{unit}]")
    return arr
