"""Validation at the door: every public function checks its inputs here, so that a bad
value gets one clear message naming the argument and its unit, never a NaN or a
traceback from deep inside.

The rules, the same at every entry point:

- Numbers may be Python or numpy scalars (``np.float32``, ``np.int64``) or 0-d
  arrays; they are returned as ``float`` / ``int``.
- Booleans are refused where a number is expected (``ArmParams(alpha=True)`` has
  always been an error; the rest of the package follows it), and numbers are
  refused where a boolean is expected (``residual=2`` is a typo, not a choice).
- Strings, bytes and None are refused where a number or an array of numbers is
  expected: ``"12"`` is never read as the digits (1, 2).
- Complex values are refused where a real one is expected (numpy would drop the
  imaginary part with a warning).
- A value of the wrong *type* raises :class:`InputTypeError`, which is both a
  ``TypeError`` and a ``ValueError`` (so ``except ValueError`` around a call keeps
  working); a value of the right type out of its range raises ``ValueError``.
  Either way the message names the argument and its unit.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Iterable
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "InputTypeError",
    "real",
    "optional_real",
    "integer",
    "seed",
    "boolean",
    "flag",
    "pair",
    "array",
    "instance",
    "function",
    "choice",
    "axis",
]


class InputTypeError(TypeError, ValueError):
    """An argument of the wrong type (a string, None, a list, a complex or a bool where
    a real number goes, ...). Both a TypeError and a ValueError."""


def _kind(value: Any) -> str:
    return type(value).__name__


def _scalar(value: Any) -> Any:
    """A 0-d array as its scalar; anything else unchanged."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        return value[()]
    return value


def _is_real(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def _as_number(name: str, value: Any, unit: str, finite: bool = True) -> float:
    value = _scalar(value)
    if not _is_real(value):
        raise InputTypeError(
            f"{name} must be a real number [{unit}], got {value!r} ({_kind(value)})"
        )
    out = float(value)
    if finite and not math.isfinite(out):
        raise ValueError(f"{name} must be finite [{unit}], got {value!r}")
    if math.isnan(out):
        raise ValueError(f"{name} must be a number, not NaN [{unit}]")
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
    positive: bool = False,
    finite: bool = True,
) -> float:
    """``value`` as a float in the given range, else an error naming it and its unit.

    Parameters
    ----------
    name, unit : str
        For the message: the argument's name and unit ("-" for dimensionless).
    lo, hi : float, optional
        Bounds, closed unless ``lo_open`` / ``hi_open``.
    positive : bool
        Shorthand for ``lo=0, lo_open=True``.
    finite : bool
        Refuse +-inf (NaN is always refused).

    Examples
    --------
    >>> real("alpha", np.float32(2.5), "N m^3 kg^-1", positive=True)
    2.5
    """
    if positive:
        lo, lo_open = 0.0, True
    out = _as_number(name, value, unit, finite)
    if lo is not None and (out < lo or (lo_open and out == lo)):
        rel = ">" if lo_open else ">="
        raise ValueError(f"{name} must be {rel} {lo:g} [{unit}], got {value!r}")
    if hi is not None and (out > hi or (hi_open and out == hi)):
        rel = "<" if hi_open else "<="
        raise ValueError(f"{name} must be {rel} {hi:g} [{unit}], got {value!r}")
    return out


def optional_real(name: str, value: Any, unit: str, **bounds: Any) -> float | None:
    """None, or :func:`real` of ``value``."""
    return None if value is None else real(name, value, unit, **bounds)


def integer(
    name: str, value: Any, unit: str = "-", *, lo: int | None = 1, hi: int | None = None
) -> int:
    """``value`` as an int (numpy integers and integral floats accepted) in [lo, hi]."""
    value = _scalar(value)
    if not _is_real(value):
        raise InputTypeError(f"{name} must be an integer [{unit}], got {value!r} ({_kind(value)})")
    if not math.isfinite(float(value)) or int(value) != value:
        raise ValueError(f"{name} must be an integer [{unit}], got {value!r}")
    out = int(value)
    if lo is not None and out < lo:
        raise ValueError(f"{name} must be an integer >= {lo} [{unit}], got {value!r}")
    if hi is not None and out > hi:
        raise ValueError(f"{name} must be an integer <= {hi} [{unit}], got {value!r}")
    return out


def seed(name: str, value: Any) -> int | None:
    """A random seed: None or an integer >= 0."""
    return None if value is None else integer(name, value, "-", lo=0)


def boolean(name: str, value: Any) -> bool:
    """A boolean argument (Python or numpy bool, or a 0-d bool array); 0/1 are refused."""
    value = _scalar(value)
    if not isinstance(value, (bool, np.bool_)):
        raise InputTypeError(f"{name} must be True or False, got {value!r} ({_kind(value)})")
    return bool(value)


flag = boolean  # the name used by the first callers


def pair(
    name: str,
    value: Any,
    unit: str,
    *,
    increasing: bool = True,
    lo: float | None = None,
    hi: float | None = None,
) -> tuple[float, float]:
    """Two finite real numbers (lo, hi), with lo < hi unless ``increasing=False``, both
    in [lo, hi] when those are given. Strings and mappings are refused (``"12"`` is
    not (1, 2))."""
    value = _scalar(value)
    if isinstance(value, np.ndarray):
        items: Any = list(value) if value.ndim == 1 else None
    elif isinstance(value, (str, bytes, dict)) or not isinstance(value, Iterable):
        items = None
    else:
        items = list(value)
    if items is None or len(items) != 2:
        raise InputTypeError(f"{name} must be a pair of numbers (lo, hi) [{unit}], got {value!r}")
    a, b = (real(f"{name}[{i}]", v, unit, lo=lo, hi=hi) for i, v in enumerate(items))
    if increasing and not a < b:
        raise ValueError(f"{name} must have lo < hi [{unit}], got {value!r}")
    return a, b


def array(
    name: str,
    value: Any,
    unit: str,
    *,
    ndim: int | None = 1,
    min_size: int = 1,
    finite: bool = True,
    increasing: bool = False,
    complex_ok: bool = False,
) -> NDArray[Any]:
    """``value`` as a float (or complex) array of ``ndim`` dimensions with at least
    ``min_size`` elements; strings, None, bools and (unless ``complex_ok``) complex
    numbers refused; finite unless ``finite=False``; strictly increasing along the
    last axis when ``increasing``."""
    if isinstance(value, (str, bytes)) or value is None:
        raise InputTypeError(f"{name} must be an array of numbers [{unit}], got {value!r}")
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError):  # ragged nesting
        raise InputTypeError(f"{name} must be an array of numbers [{unit}]") from None
    ok = np.issubdtype(raw.dtype, np.integer) or np.issubdtype(raw.dtype, np.floating)
    if complex_ok:
        ok = ok or np.issubdtype(raw.dtype, np.complexfloating)
    if raw.dtype == object:  # a list of numpy/Python numbers of mixed kinds
        flat = raw.ravel().tolist()
        ok = all(_is_real(v) or (complex_ok and isinstance(v, numbers.Complex)) for v in flat)
    elif ok and not isinstance(value, np.ndarray):
        # numpy turns (True, 0, 0) into integers: a bool among numbers is refused too
        if any(isinstance(v, (bool, np.bool_)) for v in _leaves(value)):
            raise InputTypeError(f"{name} must hold numbers, not bools [{unit}], got {value!r}")
    if not ok:
        what = "numbers" if complex_ok else "real numbers"
        raise InputTypeError(
            f"{name} must be an array of {what} [{unit}], got dtype {raw.dtype} ({_kind(value)})"
        )
    arr = np.asarray(raw, dtype=complex if np.iscomplexobj(raw) else float)
    if ndim is not None and arr.ndim != ndim:
        raise ValueError(f"{name} must be a {ndim}-D array [{unit}], got shape {arr.shape}")
    if arr.size < min_size:
        raise ValueError(f"{name} needs at least {min_size} values [{unit}], got {arr.size}")
    if np.any(np.isnan(arr)) or (finite and not np.all(np.isfinite(arr))):
        raise ValueError(f"{name} must be finite [{unit}]")
    if increasing and arr.size > 1 and not np.all(np.diff(arr, axis=-1) > 0):
        raise ValueError(f"{name} must be strictly increasing [{unit}]")
    return arr


def _leaves(value: Any) -> Iterable[Any]:
    """The scalars of a nested list or tuple."""
    if isinstance(value, (list, tuple)):
        for v in value:
            yield from _leaves(v)
    else:
        yield value


def instance(name: str, value: Any, cls: type | tuple[type, ...]) -> Any:
    """``value`` if it is an instance of ``cls``, else InputTypeError naming both."""
    if not isinstance(value, cls):
        want = " or ".join(c.__name__ for c in cls) if isinstance(cls, tuple) else cls.__name__
        raise InputTypeError(f"{name} must be a {want}, got {value!r} ({_kind(value)})")
    return value


def function(name: str, value: Any, optional: bool = False) -> Callable[..., Any] | None:
    """A callable (or None when ``optional``)."""
    if value is None and optional:
        return None
    if not callable(value):
        raise InputTypeError(f"{name} must be callable, got {value!r} ({_kind(value)})")
    return value  # type: ignore[no-any-return]


def choice(name: str, value: Any, choices: Iterable[str]) -> str:
    """``value`` if it is one of ``choices`` (strings), else ValueError listing them."""
    opts = tuple(choices)
    if not isinstance(value, str) or value not in opts:
        err = ValueError if isinstance(value, str) else InputTypeError
        raise err(f"{name} must be one of {', '.join(map(repr, opts))}, got {value!r}")
    return value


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
        raise InputTypeError(f"{name} must be a number or a 1-D array of numbers [{unit}]")
    try:
        arr = np.atleast_1d(np.asarray(values, dtype=float))
    except (TypeError, ValueError):
        raise InputTypeError(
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
