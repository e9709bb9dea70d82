"""Reference trajectories x_d(t) for one axis, with their first two derivatives.

Every reference is a callable ``ref(t) -> (xd [m], xd_t [m/s], xd_tt [m/s^2])`` on
an array of times [s]. The tracking law (19) uses xd_t / c as feedforward; the
ideal servo's cart acceleration also needs xd_tt.
"""

from __future__ import annotations

import numbers
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import _validate as check

__all__ = [
    "SetPoint",
    "Circle",
    "Astroid",
    "FunctionReference",
    "SampledReference",
    "DiscreteReference",
    "as_reference",
    "reference_samples",
]

Triple = tuple[NDArray[Any], NDArray[Any], NDArray[Any]]


@dataclass(frozen=True)
class SetPoint:
    """A constant desired position from t = 0 on (the set-point experiment: 0.1 m).

    Parameters
    ----------
    value : float
        Desired position x_d. [m]
    """

    value: float = 0.1

    def __post_init__(self) -> None:
        object.__setattr__(self, "value", check.real("SetPoint value", self.value, "m"))

    def __call__(self, t: Any) -> Triple:
        t = np.asarray(t, dtype=float)
        z = np.zeros_like(t)
        return z + self.value, z, z


@dataclass(frozen=True)
class Circle:
    """The paper's circle: x_d = r cos(2 pi t / P), y_d = r sin(2 pi t / P), with
    r = 70 mm and P = 1.5 s (4 turns in 6 s). ``axis`` picks the component.

    Parameters
    ----------
    radius : float
        Circle radius r. [m]
    period : float
        Time per turn P. [s]
    axis : {'x', 'y'}
        Which coordinate this reference is.
    """

    radius: float = 0.070
    period: float = 1.5
    axis: str = "x"

    def __post_init__(self) -> None:
        _path_checks(self, "Circle")

    def __call__(self, t: Any) -> Triple:
        t = np.asarray(t, dtype=float)
        w = 2 * np.pi / self.period
        r = self.radius
        if self.axis == "x":
            return r * np.cos(w * t), -r * w * np.sin(w * t), -r * w * w * np.cos(w * t)
        return r * np.sin(w * t), r * w * np.cos(w * t), -r * w * w * np.sin(w * t)


@dataclass(frozen=True)
class Astroid:
    """A trigonometric path with corners, for Fig. 10 (the paper gives no formula).

    x_d = r cos^3(2 pi t / P), y_d = r sin^3(2 pi t / P): an astroid, whose four
    cusps make the cart stop and reverse with a sharp change of acceleration, as at
    the corners where the paper sees the arm ring. Default r = 70 mm (the circle's
    radius) and P = 3 s (two loops in 6 s).

    Parameters
    ----------
    radius : float
        Half-width r. [m]
    period : float
        Time per loop P. [s]
    axis : {'x', 'y'}
    """

    radius: float = 0.070
    period: float = 3.0
    axis: str = "x"

    def __post_init__(self) -> None:
        _path_checks(self, "Astroid")

    def __call__(self, t: Any) -> Triple:
        t = np.asarray(t, dtype=float)
        w = 2 * np.pi / self.period
        r = self.radius
        th = w * t
        if self.axis == "x":
            c, s = np.cos(th), np.sin(th)
            return r * c**3, -3 * r * w * c**2 * s, r * w * w * (6 * c * s * s - 3 * c**3)
        c, s = np.cos(th), np.sin(th)
        return r * s**3, 3 * r * w * s**2 * c, r * w * w * (6 * s * c * c - 3 * s**3)


@dataclass(frozen=True)
class FunctionReference:
    """Any callable x_d(t) [m]; derivatives given, or by central differences (h = 1e-5 s)."""

    fun: Callable[[NDArray[Any]], Any]
    dfun: Callable[[NDArray[Any]], Any] | None = None
    ddfun: Callable[[NDArray[Any]], Any] | None = None

    def __post_init__(self) -> None:
        check.function("FunctionReference fun", self.fun)
        check.function("FunctionReference dfun", self.dfun, optional=True)
        check.function("FunctionReference ddfun", self.ddfun, optional=True)

    def __call__(self, t: Any) -> Triple:
        t = np.asarray(t, dtype=float)
        h = 1e-5
        x = np.asarray(self.fun(t), dtype=float) + 0 * t
        if self.dfun is not None:
            v = np.asarray(self.dfun(t), dtype=float) + 0 * t
        else:
            v = (np.asarray(self.fun(t + h)) - np.asarray(self.fun(t - h))) / (2 * h)
        if self.ddfun is not None:
            a = np.asarray(self.ddfun(t), dtype=float) + 0 * t
        else:
            a = (np.asarray(self.fun(t + h)) - 2 * x + np.asarray(self.fun(t - h))) / (h * h)
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(v)) and np.all(np.isfinite(a))):
            raise ValueError("reference function returned non-finite values [m]")
        return x, v, a


@dataclass(frozen=True)
class SampledReference:
    """A reference given as samples (t_i [s], x_i [m]), interpolated by a cubic spline
    (derivatives from the spline); held at the last value after t_i[-1]."""

    t: NDArray[Any]
    x: NDArray[Any]
    _spline: Any = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        from scipy.interpolate import CubicSpline

        t = check.array("SampledReference t", self.t, "s", min_size=2, increasing=True)
        x = check.array("SampledReference x", self.x, "m")
        if t.shape != x.shape:
            raise ValueError(
                f"SampledReference x [m] must have the shape of t {t.shape} [s], got {x.shape}"
            )
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "x", x)
        object.__setattr__(self, "_spline", CubicSpline(t, x))

    def __call__(self, tt: Any) -> Triple:
        tt = np.asarray(tt, dtype=float)
        tc = np.clip(tt, self.t[0], self.t[-1])
        sp = self._spline
        inside = (tt >= self.t[0]) & (tt <= self.t[-1])
        return sp(tc), np.where(inside, sp(tc, 1), 0.0), np.where(inside, sp(tc, 2), 0.0)


def _path_checks(ref: Any, kind: str) -> None:
    """radius > 0 [m], period > 0 [s] and axis 'x' or 'y' of a Circle or an Astroid."""
    object.__setattr__(ref, "radius", check.real(f"{kind} radius", ref.radius, "m", positive=True))
    object.__setattr__(ref, "period", check.real(f"{kind} period", ref.period, "s", positive=True))
    check.choice(f"{kind} axis", ref.axis, ("x", "y"))


def as_reference(ref: Any) -> Any:
    """The reference object of ``ref``: a reference object as it is, any real number
    (Python or numpy scalar, or a 0-d array) as a :class:`SetPoint` [m], a callable
    t -> x_d(t) as a :class:`FunctionReference`. Non-finite numbers raise ValueError;
    strings, bools, complex numbers, None, arrays and other types raise
    :class:`~shearopt._validate.InputTypeError` (a TypeError and a ValueError); every
    message names the reference.

    Examples
    --------
    >>> as_reference(np.float32(0.25))
    SetPoint(value=0.25)
    """
    if isinstance(ref, _REFERENCES):
        return ref
    if isinstance(ref, np.ndarray) and ref.ndim == 0:
        ref = ref[()]
    if isinstance(ref, numbers.Real) and not isinstance(ref, (bool, np.bool_)):
        return SetPoint(check.real("reference (a set point)", ref, "m"))
    if isinstance(ref, np.ndarray):
        raise check.InputTypeError(
            f"reference must be a number [m], a reference object or a callable, got an array "
            f"of shape {ref.shape} (use SampledReference(t, x) for samples)"
        )
    if callable(ref):
        return FunctionReference(ref)
    raise check.InputTypeError(
        f"unknown reference {ref!r} ({type(ref).__name__}): use SetPoint, Circle, Astroid, "
        "SampledReference, DiscreteReference, a real number [m] or a callable x_d(t)"
    )


def reference_samples(ref: Any, t: NDArray[Any]) -> tuple[NDArray[Any], ...]:
    """(x_d [m], x_d_t [m/s], x_d_tt [m/s^2]) of a reference object (any callable
    t -> (x_d, x_d_t, x_d_tt)) on ``t`` [s], checked finite (a callable may return
    anything)."""
    out = tuple(np.asarray(v, dtype=float) + np.zeros_like(t) for v in ref(t))
    for name, v in zip(("x_d", "x_d_t", "x_d_tt"), out, strict=True):
        if not np.all(np.isfinite(v)):
            i = int(np.argmax(~np.isfinite(v)))
            raise ValueError(
                f"reference: {name} is not finite at t = {t[i]:.4g} s, got {v[i]!r} [SI]"
            )
    return out


@dataclass(frozen=True)
class DiscreteReference:
    """A reference given to the digital controller as samples r_j at t_j = j T, held
    in between, with the feedforward velocity (r_{j+1} - r_j) / T; the last sample is
    held for ever. This is what a trajectory planner sends; a shaped reference
    designed on the sampling grid is reproduced exactly by the sampled simulation.

    Parameters
    ----------
    sample_time : float
        T. [s]
    values : array
        r_0, r_1, ... [m]
    """

    sample_time: float
    values: NDArray[Any]

    def __post_init__(self) -> None:
        v = check.array("DiscreteReference values", self.values, "m")
        T = check.real("DiscreteReference sample_time", self.sample_time, "s", positive=True)
        object.__setattr__(self, "values", v)
        object.__setattr__(self, "sample_time", T)

    def __call__(self, t: Any) -> Triple:
        t = np.asarray(t, dtype=float)
        v = self.values
        j = np.clip(np.floor(t / self.sample_time + 1e-9).astype(int), 0, v.size - 1)
        nxt = np.minimum(j + 1, v.size - 1)
        return v[j], (v[nxt] - v[j]) / self.sample_time, np.zeros_like(t)


_REFERENCES = (SetPoint, Circle, Astroid, FunctionReference, SampledReference, DiscreteReference)
