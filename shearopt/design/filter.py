"""The digital shear filter: V uses F(z) applied to the sampled shear signal before k.

F(z) = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2) (scipy.signal's (b, a) in
powers of z^-1). The design parametrizes it by a pole pair (radius r_p < 1, angle
theta_p) and a zero pair (r_z <= 1, theta_z) with unit DC gain, so that k keeps its
meaning at low frequency: a low-pass has real or slow poles and zeros at z = -1; a
notch puts its zeros near the aliased second mode e^{+-i omega_2 T}.

The closed loop with the filter is the sampled loop augmented with the filter's two
states (transposed direct form II): f_j = b0 s_j + w1, w1' = b1 s_j - a1 f_j + w2,
w2' = b2 s_j - a2 f_j; its matrix is still affine in (k, k1, k2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import _validate as check
from ..params import Gains
from ..sampled import SampledLoop

__all__ = [
    "ShearFilter",
    "filtered_closed_loop",
    "filtered_closed_loops",
    "filtered_spectral_radius",
]

Array = NDArray[Any]


@dataclass(frozen=True)
class ShearFilter:
    """A second-order digital filter (b, a) in powers of z^-1, a[0] = 1, stable."""

    b: tuple[float, float, float]
    a: tuple[float, float, float]

    def __post_init__(self) -> None:
        b = tuple(float(v) for v in check.array("ShearFilter b", self.b, "-"))
        a = tuple(float(v) for v in check.array("ShearFilter a", self.a, "-"))
        if len(b) != 3 or len(a) != 3:
            raise ValueError(
                f"ShearFilter b and a must be three numbers each [-], got {len(b)} and {len(a)}"
            )
        if a[0] != 1.0:
            raise ValueError(f"ShearFilter: a[0] must be 1 [-], got {a[0]!r}")
        # Jury's test for z^2 + a1 z + a2: both roots inside the unit circle iff
        # |a2| < 1 and |a1| < 1 + a2 (closed form: np.roots costs an eigensolver call)
        if not (abs(a[2]) < 1.0 and abs(a[1]) < 1.0 + a[2]):
            raise ValueError("ShearFilter: the poles must lie inside the unit circle [-]")
        object.__setattr__(self, "b", b)
        object.__setattr__(self, "a", a)

    @classmethod
    def from_poles_zeros(
        cls, r_pole: float, th_pole: float, r_zero: float, th_zero: float
    ) -> ShearFilter:
        """Poles r_p e^{+-i th_p}, zeros r_z e^{+-i th_z}, unit gain at z = 1. [-, rad]"""
        r_pole = check.real("r_pole", r_pole, "-", lo=0.0)
        th_pole = check.real("th_pole", th_pole, "rad")
        r_zero = check.real("r_zero", r_zero, "-", lo=0.0)
        th_zero = check.real("th_zero", th_zero, "rad")
        a = (1.0, -2.0 * r_pole * math.cos(th_pole), r_pole**2)
        bz = (1.0, -2.0 * r_zero * math.cos(th_zero), r_zero**2)
        dc = sum(a) / sum(bz) if abs(sum(bz)) > 1e-12 else 1.0
        return cls(tuple(dc * v for v in bz), a)  # type: ignore[arg-type]

    @classmethod
    def identity(cls) -> ShearFilter:
        return cls((1.0, 0.0, 0.0), (1.0, 0.0, 0.0))

    @property
    def coefficients(self) -> Array:
        """(b0, b1, b2, a1, a2), the batched simulator's layout."""
        return np.array([*self.b, self.a[1], self.a[2]])

    def response(self, w: Any, sample_time: float) -> Array:
        """F(e^{i w T}). [-]"""
        z1 = np.exp(-1j * np.asarray(w, dtype=float) * sample_time)
        b, a = self.b, self.a
        return np.asarray((b[0] + b[1] * z1 + b[2] * z1 * z1) / (1 + a[1] * z1 + a[2] * z1 * z1))

    def to_dict(self) -> dict[str, list[float]]:
        return {"b": list(self.b), "a": list(self.a)}


def filtered_closed_loop(
    loop: SampledLoop, gains: Gains | Array, filt: ShearFilter | None
) -> Array:
    """The closed-loop transition with the filter states appended (affine in the gains)."""
    g = np.asarray(gains.as_array() if isinstance(gains, Gains) else gains, dtype=float)
    if filt is None:
        return loop.closed_loop(g)
    k, k1, k2 = g
    Ad, Bd, Cy = loop.Ad, loop.Bd, loop.Cy
    n = Ad.shape[0]
    b0, b1, b2 = filt.b
    _, a1, a2 = filt.a
    # f_j = b0 s + w1, s = Cy[2] z; V = -k1 x - k2 I - k f_j
    srow = np.concatenate([Cy[2], [0.0, 0.0]])
    frow = b0 * srow
    frow[n] += 1.0
    vrow = np.concatenate([-k1 * Cy[0] - k2 * Cy[1], [0.0, 0.0]]) - k * frow
    A = np.zeros((n + 2, n + 2))
    A[:n, :n] = Ad
    A[:n] += np.outer(Bd, vrow)
    A[n] = b1 * srow - a1 * frow
    A[n, n + 1] += 1.0
    A[n + 1] = b2 * srow - a2 * frow
    return A


def filtered_closed_loops(loop: SampledLoop, gains: Array, filters: Array) -> Array:
    """:func:`filtered_closed_loop` for P candidates at once: gains (P, 3), filters
    (P, 5) in the layout of :attr:`ShearFilter.coefficients` (not re-validated)."""
    g = np.atleast_2d(np.asarray(gains, dtype=float))
    f = np.atleast_2d(np.asarray(filters, dtype=float))
    k, k1, k2 = g[:, 0], g[:, 1], g[:, 2]
    b0, b1, b2, a1, a2 = f.T
    Ad, Bd, Cy = loop.Ad, loop.Bd, loop.Cy
    n, P = Ad.shape[0], g.shape[0]
    srow = np.concatenate([Cy[2], [0.0, 0.0]])
    frow = b0[:, None] * srow[None, :]
    frow[:, n] += 1.0
    base = np.concatenate([Cy[0], [0.0, 0.0]]), np.concatenate([Cy[1], [0.0, 0.0]])
    vrow = -k1[:, None] * base[0] - k2[:, None] * base[1] - k[:, None] * frow
    A = np.zeros((P, n + 2, n + 2))
    A[:, :n, :n] = Ad
    A[:, :n] += Bd[None, :, None] * vrow[:, None, :]
    A[:, n] = b1[:, None] * srow - a1[:, None] * frow
    A[:, n, n + 1] += 1.0
    A[:, n + 1] = b2[:, None] * srow - a2[:, None] * frow
    return A


def filtered_spectral_radius(
    loop: SampledLoop, gains: Gains | Array, filt: ShearFilter | None
) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(filtered_closed_loop(loop, gains, filt)))))
