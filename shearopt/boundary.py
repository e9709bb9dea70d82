"""Exact stability boundaries of the closed-loop PDE in a 2-D slice of gain space.

D-decomposition (parameter-space method): the characteristic function of
:mod:`shearopt.exact` is affine in the gains,

    F(s; k, k1, k2) = F0(s) + k Fk(s) + k1 Fk1(s) + k2 Fk2(s),

so a root can cross the imaginary axis at s = i omega only where the two
real equations Re F = Im F = 0 hold: for two free gains (a, b) that is a
2 x 2 linear system for every omega, whose solutions trace the boundary
curves (a(omega), b(omega)). Real roots cross at s = 0 (F(0) = 0, a straight
line) or through infinity (the fast real root, at k = 0). No modal
truncation is involved. The curves split the plane into regions of constant
root count in the right half plane; which region is stable is read from a
test point (see :func:`classify`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from . import _validate as check
from .params import ArmParams, Gains
from .resources import check_memory, check_work
from .spectrum.characteristic import F_scaled as _F_scaled
from .spectrum.characteristic import Loop as _Loop

__all__ = ["stability_boundary", "Boundary"]

_NAMES = ("k", "k1", "k2")
_UNITS = {"k": "V m^2", "k1": "V m^-1", "k2": "V m^-1 s^-1"}


@dataclass(frozen=True)
class Boundary:
    """Boundary curves in the (axes[0], axes[1]) plane.

    Attributes
    ----------
    axes : tuple of str
        The two free gains.
    fixed : dict
        The held gain. [its unit]
    omega : ndarray
        Crossing frequency of each curve point. [rad s^-1]
    a, b : ndarray
        The curve points; NaN separates branches (singular frequencies). [gain units]
    lines : list of (str, float)
        Axis-parallel boundaries: ('k', 0.0) for the root through infinity, and
        the line where F(0) = 0 when it involves one free gain.
    general_lines : list of (ca, cb, c0, omega)
        Boundaries ca a + cb b = c0 from degenerate slices, where Fa and Fb are
        parallel at every s = i omega (e.g. (k, k1) with the ideal servo: both
        are purely imaginary), so a crossing needs a consistency condition that
        holds only at isolated omega; each such omega gives a straight line.
    """

    axes: tuple[str, str]
    fixed: dict[str, float]
    omega: NDArray[Any]
    a: NDArray[Any]
    b: NDArray[Any]
    lines: list[tuple[str, float]] = field(default_factory=list)
    general_lines: list[tuple[float, float, float, float]] = field(default_factory=list)

    def segments_in(
        self, a_range: tuple[float, float], b_range: tuple[float, float]
    ) -> NDArray[Any]:
        """Curve points inside a window, as an (n, 2) array."""
        m = (
            (self.a >= a_range[0])
            & (self.a <= a_range[1])
            & (self.b >= b_range[0])
            & (self.b <= b_range[1])
        )
        return np.stack([self.a[m], self.b[m]], axis=1)


#: Fewest frequency samples of a boundary (half geometric, half linear): fewer cannot
#: trace even the first resonance. [-]
MIN_OMEGA = 16


def _check_size(n_omega: int, omega_max: float = 2e4) -> None:
    """Refuse a frequency grid beyond the memory or work budget, before allocating it.

    Measured with tracemalloc (paper's arm, ('k', 'k1') at k2 = 0.5, omega_max = 2e4
    rad/s): the peak is 684 B per frequency sample at n_omega = 1e5, 1e6 and 4e6 (the
    grid, F0 and the three gain pieces at complex s and their temporaries, the 2 x 2
    solves), and the time 13-14 us per sample there (55 s at 4e6; 1e7, the most that
    ``exact_stable_map`` asks, is about 140 s and 6.4 GiB). A sample costs more at
    larger |s| (the characteristic function's series): measured at the default grid,
    0.18 s at omega_max = 2e4, 0.44 s at 1e6, 3.7 s at 1e8, 45 s at 1e10 and 81 s at
    1e15 rad/s, bounded by the factor max(1, (omega_max / 2e4)^0.4)."""
    hint = f"use fewer frequency samples (n_omega = {n_omega} [-]) or a smaller omega_max [rad/s]"
    what = f"stability_boundary with n_omega = {n_omega} [-] up to omega_max = {omega_max:g} rad/s"
    check_memory(700.0 * n_omega, what, hint)
    check_work(14e-6 * n_omega * max(1.0, (omega_max / 2e4) ** 0.4), what, hint)


def _pieces(params: ArmParams, s: NDArray[Any]) -> dict[str, NDArray[Any]]:
    """F0 and the three gain coefficients at s, all with the same scaling exp(m(s))."""
    loop = _Loop.of(params, Gains(0.0, 0.0, 0.0))
    return {part: _F_scaled(loop, s, part)[0] for part in ("0", *_NAMES)}


def stability_boundary(
    params: ArmParams,
    fixed: dict[str, float],
    axes: tuple[str, str] = ("k", "k1"),
    omega_max: float = 2.0e4,
    n_omega: int = 20000,
) -> Boundary:
    """Trace the exact stability boundary in a 2-D slice of (k, k1, k2).

    Parameters
    ----------
    params : ArmParams
        Arm and loop (damping_ratio must be 0: the exact function is undamped).
    fixed : dict
        The third gain, e.g. ``{"k2": 0.5}``. [its unit]
    axes : (str, str)
        The two free gains, from 'k', 'k1', 'k2'.
    omega_max : float
        Highest crossing frequency traced. [rad s^-1]
    n_omega : int
        Frequency samples (half geometric from 1e-3 rad/s, half linear), at least
        :data:`MIN_OMEGA` = 16; refused beyond the memory or work budget
        (:mod:`shearopt.resources`; about 700 B and 14 us per sample). [-]

    Examples
    --------
    >>> bd = stability_boundary(ArmParams.paper(), {"k2": 0.5}, ("k", "k1"), omega_max=500.0, n_omega=200)
    >>> ("k", 0.0) in bd.lines
    True
    """
    if (
        not isinstance(fixed, dict)
        or not isinstance(axes, (tuple, list))
        or len(axes) != 2
        or set(axes) | set(fixed) != set(_NAMES)
        or len(fixed) != 1
    ):
        raise ValueError(
            "axes must be two of 'k', 'k1', 'k2' and fixed the third, e.g. {'k2': 0.5}"
        )
    fixed = {name: check.real(name, val, _UNITS[name]) for name, val in fixed.items()}
    omega_max = check.real("omega_max", omega_max, "rad s^-1", lo=0.0, lo_open=True)
    n_omega = check.integer("n_omega", n_omega, lo=MIN_OMEGA)
    _check_size(n_omega, omega_max)
    fname, fval = next(iter(fixed.items()))
    om = np.unique(
        np.concatenate(
            [
                np.geomspace(1e-3, omega_max, n_omega // 2),
                np.linspace(1e-3, omega_max, n_omega // 2),
            ]
        )
    )
    a, b, det, ok, fa, fb, rhs = crossing_points(params, fname, fval, axes, om)
    general = _degenerate_lines(params, fname, fval, axes, om, ok, fa, fb, rhs)
    lines: list[tuple[str, float]] = []
    if "k" in axes:
        lines.append(("k", 0.0))
    # s = 0: F(0) = F0 + g . F_g at 0; a line in the plane if one free gain appears.
    p0 = _pieces(params, np.array([0.0 + 0j]))
    coeff = {n: complex(p0[n][0]).real for n in _NAMES}
    const = complex(p0["0"][0]).real + fval * coeff[fname]
    for name in axes:
        other = axes[1] if name == axes[0] else axes[0]
        if abs(coeff[name]) > 0 and abs(coeff[other]) <= 1e-12 * abs(coeff[name]):
            lines.append((name, -const / coeff[name]))
    return Boundary((axes[0], axes[1]), {fname: float(fval)}, om, a, b, lines, general)


def crossing_points(
    params: ArmParams, fname: str, fval: float, axes: tuple[str, str], om: NDArray[Any]
) -> tuple[NDArray[Any], ...]:
    """Solve Re F = Im F = 0 at s = i om for the two free gains: (a, b) [gain units]
    (NaN where the 2 x 2 system is singular), its determinant det, the mask ok of the
    regular frequencies, and the pieces fa, fb, rhs of the system."""
    pc = _pieces(params, 1j * om)
    rhs = -(pc["0"] + fval * pc[fname])
    fa, fb = pc[axes[0]], pc[axes[1]]
    det = fa.real * fb.imag - fb.real * fa.imag
    scale = np.abs(fa) * np.abs(fb)
    ok = np.abs(det) > 1e-10 * np.where(scale == 0, 1.0, scale)
    with np.errstate(invalid="ignore", divide="ignore"):
        a = (rhs.real * fb.imag - fb.real * rhs.imag) / det
        b = (fa.real * rhs.imag - rhs.real * fa.imag) / det
    return np.where(ok, a, np.nan), np.where(ok, b, np.nan), det, ok, fa, fb, rhs


def _direction(fa: NDArray[Any], fb: NDArray[Any]) -> NDArray[Any]:
    """Unit complex direction shared by parallel fa, fb, oriented into Im > 0 (or +1)."""
    dom = np.where(np.abs(fa) >= np.abs(fb), fa, fb)
    u = dom / np.where(np.abs(dom) == 0, 1.0, np.abs(dom))
    flip = (u.imag < 0) | ((u.imag == 0) & (u.real < 0))
    return np.where(flip, -u, u)


def _degenerate_lines(
    params: ArmParams,
    fname: str,
    fval: float,
    axes: tuple[str, str],
    om: NDArray[Any],
    ok: NDArray[Any],
    fa: NDArray[Any],
    fb: NDArray[Any],
    rhs: NDArray[Any],
) -> list[tuple[float, float, float, float]]:
    """Lines from frequencies where the rank-one system is consistent (bisection)."""

    def consistency(w: NDArray[Any]) -> tuple[NDArray[Any], ...]:
        pc = _pieces(params, 1j * w)
        r = -(pc["0"] + fval * pc[fname])
        xa, xb = pc[axes[0]], pc[axes[1]]
        u = _direction(xa, xb)
        g = (r * np.conj(u)).imag
        return g, xa, xb, r, u

    deg = ~ok
    if not np.any(deg):
        return []
    g = (rhs * np.conj(_direction(fa, fb))).imag
    out: list[tuple[float, float, float, float]] = []
    idx = np.flatnonzero(deg[:-1] & deg[1:] & (np.sign(g[:-1]) != np.sign(g[1:])))

    def g_at(x: float) -> float:
        return float(consistency(np.array([x]))[0][0])

    for i in idx:
        lo, hi = float(om[i]), float(om[i + 1])
        if g_at(lo) * g_at(hi) < 0:
            # Brent's method keeps a bracket, so it also ends at a jump of the direction
            # (rejected below); about 10 evaluations where a bisection to the same
            # round-off took 60
            w = float(brentq(g_at, lo, hi, xtol=1e-15 * hi, rtol=4 * np.finfo(float).eps))
        else:
            w = lo if abs(g[i]) <= abs(g[i + 1]) else hi
        gw, xa, xb, r, u = consistency(np.array([w]))
        if abs(gw[0]) > 1e-6 * max(abs(g[i]), abs(g[i + 1])):
            continue  # a jump of the direction, not a continuous crossing
        ca_, cb_ = float((xa * np.conj(u)).real[0]), float((xb * np.conj(u)).real[0])
        c0 = float((r * np.conj(u)).real[0])
        nrm = max(abs(ca_), abs(cb_))
        if nrm > 0:
            line = (ca_ / nrm, cb_ / nrm, c0 / nrm, float(w))
            if not any(np.allclose(line[:3], o[:3], atol=1e-9) for o in out):
                out.append(line)
    return out
