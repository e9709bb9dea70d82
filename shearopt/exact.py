"""The exact spectrum of the closed-loop PDE (16), from its characteristic function.

With the absolute displacement u = w + x and s the eigenvalue, the arm solves
s^2 u + alpha u'''' = 0 (undamped), u(0) = X (cart amplitude), u'(0) = 0,
u''(l) = 0, alpha u'''(l) = m s^2 u(l) (tip mass m = payload_ratio * l per
unit mass-per-length), and the drive and law close the loop:

    P(s) X + c k G(s) S[u] = 0,

    P(s) = s^2 + c k1 s + c k2                  (ideal velocity servo)
         = (tau s + 1) s^2 + c k1 s + c k2      (first-order lag)
         = tau s^3 + c k1 s + c k2              (torque-type drive)
    G(s) = s (shear, strain)  or  s^2 (shear rate)
    S[u] = u'''(0) (point), (u''(eps) - u''(0))/eps (gauges), u''(0) (strain).

Writing u = X K1 + C K3 + D K4 in the Krylov functions of beta r
(beta^4 = -s^2/alpha), which are entire in s, makes the conditions a 3 x 3
linear system whose determinant F(s) is entire in s with no spurious zeros
(s = 0 included). For large |beta l| the Krylov form cancels, so F is
evaluated there as det(M_E) det(T): the same determinant in a bounded
exponential basis times the exact Jacobian of the change of basis.

Zeros are refined by Newton steps on F to 1e-10 relative and counted by the
argument principle on the boundary of the search rectangle, so that none is
missed; the count is checked against the roots found.

Modal damping (a fractional power of the beam operator) has no ODE
characteristic function; damping_ratio > 0 is refused here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .params import ArmParams, Gains

__all__ = ["characteristic_function", "exact_spectrum", "ExactSpectrum", "eigenfunction"]

ComplexArray = NDArray[Any]


def _krylov(br: ComplexArray) -> tuple[ComplexArray, ComplexArray, ComplexArray, ComplexArray]:
    """K1 = (cosh + cos)/2, K2 = (sinh + sin)/2, K3 = (cosh - cos)/2, K4 = (sinh - sin)/2
    of the argument br, each divided by the power of beta that makes them entire
    is applied by the caller. Uses series for small |br| to avoid cancellation."""
    small = np.abs(br) < 1.5
    x = np.where(small, 0.0, br)
    ch, sh, co, si = np.cosh(x), np.sinh(x), np.cos(x), np.sin(x)
    k1 = (ch + co) / 2
    k2 = (sh + si) / 2
    k3 = (ch - co) / 2
    k4 = (sh - si) / 2
    if np.any(small):
        xs = np.where(small, br, 0.0)
        x4 = xs**4
        s1 = np.ones_like(xs)
        s2 = xs.copy()
        s3 = xs**2 / 2
        s4 = xs**3 / 6
        t1, t2, t3, t4 = s1.copy(), s2.copy(), s3.copy(), s4.copy()
        for j in range(1, 12):
            n = 4 * j
            t1 = t1 * x4 / ((n - 3) * (n - 2) * (n - 1) * n)
            t2 = t2 * x4 / ((n - 2) * (n - 1) * n * (n + 1))
            t3 = t3 * x4 / ((n - 1) * n * (n + 1) * (n + 2))
            t4 = t4 * x4 / (n * (n + 1) * (n + 2) * (n + 3))
            s1, s2, s3, s4 = s1 + t1, s2 + t2, s3 + t3, s4 + t4
        k1 = np.where(small, s1, k1)
        k2 = np.where(small, s2, k2)
        k3 = np.where(small, s3, k3)
        k4 = np.where(small, s4, k4)
    return k1, k2, k3, k4


@dataclass(frozen=True)
class _Loop:
    alpha: float
    length: float
    tip_mass: float
    eps: float
    signal: str  # 'shear', 'gauges', 'strain'
    rate: bool
    c: float
    k: float
    k1: float
    k2: float
    motor: str
    tau: float

    @classmethod
    def of(cls, params: ArmParams, gains: Gains) -> _Loop:
        if params.damping_ratio > 0:
            raise ValueError(
                "exact_spectrum: damping_ratio must be 0 [-] (modal damping has no exact "
                "characteristic function; use ModalModel)"
            )
        if params.controller == "strain":
            signal = "strain"
        else:
            signal = "shear" if params.sensor == "point" else "gauges"
        motor = "ideal" if params.ideal_servo else params.motor
        return cls(
            params.alpha,
            params.length,
            params.payload_ratio * params.length,
            params.gauge_spacing,
            signal,
            params.controller == "shear_rate",
            params.servo_gain,
            gains.k,
            gains.k1,
            gains.k2,
            motor,
            params.motor_lag,
        )

    def poly(self, s: ComplexArray) -> ComplexArray:
        c, k1, k2, tau = self.c, self.k1, self.k2, self.tau
        if self.motor == "ideal":
            return s * s + c * k1 * s + c * k2
        if self.motor == "velocity":
            return (tau * s + 1) * s * s + c * k1 * s + c * k2
        return tau * s**3 + c * k1 * s + c * k2

    def gain(self, s: ComplexArray) -> ComplexArray:
        return self.c * self.k * (s * s if self.rate else s)


def _row_coeffs(loop: _Loop, s: ComplexArray, part: str) -> tuple[ComplexArray, ComplexArray]:
    """(P, G) of the control row. F is linear in that row, so F = F0 + k Fk + k1 Fk1 + k2 Fk2
    exactly, with the pieces obtained from the rows of ``part`` in '0', 'k', 'k1', 'k2'."""
    zero = np.zeros_like(s)
    if part == "all":
        return loop.poly(s), loop.gain(s)
    if part == "0":
        return _Loop.poly(replace_gains(loop, 0.0, 0.0, 0.0), s), zero
    if part == "k1":
        return loop.c * s, zero
    if part == "k2":
        return loop.c * np.ones_like(s), zero
    if part == "k":
        return zero, _Loop.gain(replace_gains(loop, 1.0, 0.0, 0.0), s)
    raise ValueError(f"unknown part {part!r}")


def replace_gains(loop: _Loop, k: float, k1: float, k2: float) -> _Loop:
    import dataclasses

    return dataclasses.replace(loop, k=k, k1=k1, k2=k2)


def _beta(s: ComplexArray, alpha: float) -> ComplexArray:
    """A root of beta^4 = -s^2/alpha with arg in (-pi/4, pi/4]... any root works for the
    entire Krylov form; the exponential form picks the root in the first quadrant."""
    b2 = 1j * s / math.sqrt(alpha)  # beta^2 = i s / sqrt(alpha)
    b = np.sqrt(b2)
    # Rotate into arg(beta) in [0, pi/2).
    ang = np.angle(b)
    b = np.where(ang < 0, b * 1j, b)
    return b


def _det3(m: ComplexArray) -> ComplexArray:
    return (
        m[..., 0, 0] * (m[..., 1, 1] * m[..., 2, 2] - m[..., 1, 2] * m[..., 2, 1])
        - m[..., 0, 1] * (m[..., 1, 0] * m[..., 2, 2] - m[..., 1, 2] * m[..., 2, 0])
        + m[..., 0, 2] * (m[..., 1, 0] * m[..., 2, 1] - m[..., 1, 1] * m[..., 2, 0])
    )


def _F_krylov(loop: _Loop, s: ComplexArray, part: str = "all") -> ComplexArray:
    a, length, mt = loop.alpha, loop.length, loop.tip_mass
    b = _beta(s, a)
    b4 = -(s**2) / a
    k1, k2, k3, k4 = _krylov(b * length)
    # Entire normalisations: K2/beta, K3/beta^2, K4/beta^3 (handled via b powers,
    # safe because the series branch is used near beta = 0).
    bs = np.where(b == 0, 1.0, b)
    K1, K2, K3, K4 = k1, k2 / bs, k3 / bs**2, k4 / bs**3
    K2 = np.where(b == 0, length, K2)
    K3 = np.where(b == 0, length**2 / 2, K3)
    K4 = np.where(b == 0, length**3 / 6, K4)
    s2 = s * s
    m = np.empty(s.shape + (3, 3), dtype=complex)
    m[..., 0, :] = np.stack([b4 * K3, K1, K2], axis=-1)
    m[..., 1, :] = np.stack(
        [-s2 * K2 - mt * s2 * K1, -s2 * K4 - mt * s2 * K3, a * K1 - mt * s2 * K4], -1
    )
    m[..., 2, :] = _control_row_krylov(loop, s, b, b4, part)
    return _det3(m)


def _control_row_krylov(
    loop: _Loop, s: ComplexArray, b: ComplexArray, b4: ComplexArray, part: str = "all"
) -> ComplexArray:
    P, G = _row_coeffs(loop, s, part)
    zero = np.zeros_like(s)
    if loop.signal == "shear":
        sig = [zero, zero, np.ones_like(s)]
    elif loop.signal == "strain":
        sig = [zero, np.ones_like(s), zero]
    else:
        eps = loop.eps
        k1, k2, k3, _ = _krylov(b * eps)
        bs = np.where(b == 0, 1.0, b)
        K2 = np.where(b == 0, eps, k2 / bs)
        K3 = np.where(b == 0, eps**2 / 2, k3 / bs**2)
        # K1(eps) - 1 without cancellation: sum_{j>=1} (b eps)^{4j} / (4j)!
        x4 = (b * eps) ** 4
        term = np.ones_like(s)
        km1 = np.zeros_like(s)
        for j in range(1, 10):
            n = 4 * j
            term = term * x4 / ((n - 3) * (n - 2) * (n - 1) * n)
            km1 = km1 + term
        sig = [b4 * K3 / eps, km1 / eps, K2 / eps]
    return np.stack([P + G * sig[0], G * sig[1], G * sig[2]], axis=-1)


def _F_exponential(
    loop: _Loop, s: ComplexArray, part: str = "all"
) -> tuple[ComplexArray, NDArray[Any]]:
    """det(M_E) det(T): the 5 x 5 conditions in the basis e^{rho_j (r - r0_j)},
    rho in (beta, -beta, i beta, -i beta), r0 = l for the growing ones, times
    det T with T_mj = rho_j^{-(m-1)} e^{rho_j r0_j} / 4 (Krylov = T . exponential)."""
    a, length, mt, eps = loop.alpha, loop.length, loop.tip_mass, loop.eps
    b = _beta(s, a)  # first quadrant: Re(beta) >= 0, Re(-i beta) >= 0
    rho = np.stack([b, -b, 1j * b, -1j * b], axis=-1)
    r0 = np.stack([np.full_like(b, length), 0 * b, 0 * b, np.full_like(b, length)], -1).real

    def basis(r: float, der: int) -> ComplexArray:
        return rho**der * np.exp(rho * (r - r0))

    s2 = (s * s)[..., None]
    m = np.zeros(s.shape + (5, 5), dtype=complex)
    m[..., 0, :4] = basis(0.0, 0)
    m[..., 0, 4] = -1.0
    m[..., 1, :4] = basis(0.0, 1)
    m[..., 2, :4] = basis(length, 2)
    m[..., 3, :4] = a * basis(length, 3) - mt * s2 * basis(length, 0)
    P, G = _row_coeffs(loop, s, part)
    if loop.signal == "shear":
        sig = basis(0.0, 3)
    elif loop.signal == "strain":
        sig = basis(0.0, 2)
    else:
        sig = (basis(eps, 2) - basis(0.0, 2)) / eps
    m[..., 4, :4] = G[..., None] * sig
    m[..., 4, 4] = P
    det_m = np.linalg.det(m)
    y = 1.0 / rho
    vand = np.ones(s.shape, dtype=complex)
    for i in range(4):
        for j in range(i + 1, 4):
            vand = vand * (y[..., j] - y[..., i])
    expo = np.sum(rho * r0, axis=-1)
    det_t = vand * np.exp(1j * expo.imag) / 256.0
    return det_m * det_t, expo.real


def _F_scaled(loop: _Loop, s: ComplexArray, part: str = "all") -> tuple[ComplexArray, NDArray[Any]]:
    """(G, m) with F(s) = G exp(m), m real, so that F never overflows. ``part`` selects
    the gain piece (see :func:`_row_coeffs`); m does not depend on it."""
    big = np.abs(_beta(s, loop.alpha)) * loop.length > 4.0
    g = np.empty(s.shape, dtype=complex)
    m = np.zeros(s.shape)
    if np.any(~big):
        g[~big] = _F_krylov(loop, s[~big], part)
    if np.any(big):
        g[big], m[big] = _F_exponential(loop, s[big], part)
    return g, m


def characteristic_function(
    params: ArmParams, gains: Gains, s: complex | NDArray[Any]
) -> ComplexArray:
    """F(s), entire, whose zeros are the closed-loop eigenvalues. [arbitrary units]

    Parameters
    ----------
    params : ArmParams
        Arm and loop (point/gauges sensor, shear/strain/shear_rate controller,
        ideal/lag/torque drive, payload; no damping).
    gains : Gains
        Controller gains.
    s : complex or array
        Laplace variable. [s^-1]
    """
    loop = _Loop.of(params, gains)
    g, m = _F_scaled(loop, np.asarray(s, dtype=complex))
    with np.errstate(over="ignore"):
        return np.asarray(g * np.exp(m))


def _log_ratio(loop: _Loop, a: ComplexArray, b: ComplexArray) -> ComplexArray:
    """log F(a) - log F(b) (branch of the small difference)."""
    ga, ma = _F_scaled(loop, a)
    gb, mb = _F_scaled(loop, b)
    return np.log(ga / gb) + (ma - mb)


def _newton_step(loop: _Loop, s: ComplexArray) -> ComplexArray:
    """F(s) / F'(s), with F' by a central difference of F itself (smooth at its zeros)."""
    h = 1e-6 * np.maximum(np.abs(s), 1e-3)
    g0, m0 = _F_scaled(loop, s)
    gp, mp = _F_scaled(loop, s + h)
    gm, mm = _F_scaled(loop, s - h)
    dF = (gp * np.exp(mp - m0) - gm * np.exp(mm - m0)) / (2 * h)
    with np.errstate(invalid="ignore", divide="ignore"):
        step = g0 / dF
    return np.asarray(step)


def _newton(
    loop: _Loop, s0: ComplexArray, rtol: float, max_iter: int = 60
) -> tuple[ComplexArray, NDArray[Any]]:
    """Newton on F, vectorised over starting points. Returns the roots and the relative
    size |step|/|s| of the last step (inf where it did not settle)."""
    s = np.array(s0, dtype=complex)
    last = np.full(s.shape, np.inf)
    act = np.ones(s.shape, dtype=bool)
    cap = 0.25 * np.maximum(np.abs(s), 1e-3)
    for _ in range(max_iter):
        if not np.any(act):
            break
        idx = np.flatnonzero(act)
        step = _newton_step(loop, s[idx])
        bad = ~np.isfinite(step)
        if np.any(bad):  # F' = 0 or overflow: give this start up
            last[idx[bad]] = np.inf
            act[idx[bad]] = False
            idx, step = idx[~bad], step[~bad]
        mag = np.abs(step)
        big = mag > cap[idx]
        step = np.where(big, step / np.where(mag == 0, 1, mag) * cap[idx], step)
        s[idx] = s[idx] - step
        rel = np.abs(step) / np.maximum(np.abs(s[idx]), 1e-300)
        last[idx] = np.where(big, np.inf, rel)
        act[idx[(rel <= rtol) & ~big]] = False
    # One more step measures how settled each root is.
    fin = np.isfinite(s)
    if np.any(fin):
        rel = np.abs(_newton_step(loop, s[fin])) / np.maximum(np.abs(s[fin]), 1e-300)
        last[fin] = np.where(np.isfinite(rel), rel, np.inf)
    return s, last


def _arg_count(
    loop: _Loop, corners: tuple[float, float, float, float], max_step: float = 0.6
) -> float:
    """Winding number of F around the rectangle [re0, re1] x [im0, im1] (counter-clockwise),
    by adaptive subdivision until each phase increment is below max_step rad."""
    re0, re1, im0, im1 = corners
    pts = [
        complex(re0, im0),
        complex(re1, im0),
        complex(re1, im1),
        complex(re0, im1),
        complex(re0, im0),
    ]
    total = 0.0
    span = 4.0 * max(abs(im0), abs(im1), 1.0)
    for a, b in zip(pts[:-1], pts[1:]):
        if a.imag == b.imag:  # horizontal edge: dense near the imaginary axis, geometric far left
            near = np.linspace(max(re0, -span), re1, 4001)
            far = -np.geomspace(span, -re0, 400) if re0 < -span else np.empty(0)
            xs = np.unique(np.concatenate([near, far]))
            t = (xs - a.real) / (b.real - a.real)
        else:
            t = np.linspace(0.0, 1.0, 4001)
        t = np.unique(np.clip(t, 0.0, 1.0))
        for _ in range(40):
            z = a + (b - a) * t
            g, _m = _F_scaled(loop, z)
            dphi = np.angle(g[1:] / g[:-1])
            bad = np.abs(dphi) > max_step
            if not np.any(bad):
                break
            mids = 0.5 * (t[:-1] + t[1:])[bad]
            t = np.sort(np.concatenate([t, mids]))
            if t.size > 2_000_000:
                raise RuntimeError("argument principle: a root lies on or too near the contour")
        total += float(np.sum(dphi))
    return total / (2 * np.pi)


@dataclass(frozen=True)
class ExactSpectrum:
    """Eigenvalues of the closed-loop PDE inside a rectangle of the s-plane.

    Attributes
    ----------
    eigenvalues : ndarray
        Sorted by |Im| then Re. [s^-1]
    region : tuple
        (re_min, re_max, -omega_max, omega_max) of the search rectangle. [s^-1]
    counted : int
        Zeros of F inside the region by the argument principle.
    residual : ndarray
        |step| / |s| of the last Newton step of each eigenvalue. [-]
    """

    eigenvalues: NDArray[Any]
    region: tuple[float, float, float, float]
    counted: int
    residual: NDArray[Any] = field(repr=False)

    def oscillatory(self, n: int | None = None) -> NDArray[Any]:
        """Eigenvalues with Im > 0, by increasing frequency (the first n). [s^-1]"""
        ev = self.eigenvalues[self.eigenvalues.imag > 0]
        ev = ev[np.argsort(ev.imag)]
        return ev if n is None else ev[:n]

    def real(self) -> NDArray[Any]:
        """The real eigenvalues, ascending. [s^-1]"""
        ev = self.eigenvalues[self.eigenvalues.imag == 0]
        return np.sort(ev.real)

    @property
    def abscissa(self) -> float:
        """Largest real part. [s^-1]"""
        return float(np.max(self.eigenvalues.real))


#: Half-side of the square around s = 0 whose zeros are taken as exact zeros
#: (the cart position and integral states of the pure shear loop). [s^-1]
_ZERO_BOX = 1e-9


def _fast_real_estimate(loop: _Loop) -> float:
    """Large-|s| asymptote of the fast real eigenvalue for point shear feedback with a
    velocity drive: -alpha^(3/2) / (2 c^2 k^2) (semi-infinite beam impedance). [s^-1]"""
    ck = loop.c * loop.k
    if ck == 0:
        return 0.0
    return -(loop.alpha**1.5) / (2.0 * ck * ck)


def exact_spectrum(
    params: ArmParams,
    gains: Gains,
    omega_max: float = 1.0e4,
    real_min: float | None = None,
    real_max: float | None = None,
    rtol: float = 1e-12,
    check_count: bool = True,
) -> ExactSpectrum:
    """All eigenvalues of the closed-loop PDE with |Im s| <= omega_max.

    Starting points come from a fine modal model and a scan of F along the
    real axis; each is refined by Newton steps on log F to ``rtol`` relative.
    The zeros in the rectangle [real_min, real_max] x [-omega_max, omega_max]
    are then counted by the argument principle and the count must equal the
    number found (``check_count``), else RuntimeError.

    Parameters
    ----------
    params : ArmParams
        The arm and loop; damping_ratio must be 0.
    gains : Gains
        The gains.
    omega_max : float
        Half-height of the search rectangle. [rad s^-1]
    real_min : float, optional
        Left edge; default below both -10 omega_max and three times the
        asymptotic fast real eigenvalue. [s^-1]
    real_max : float, optional
        Right edge; default 0.1 omega_max + 10. [s^-1]
    rtol : float
        Newton stopping tolerance on |step| / |s|. [-]
    check_count : bool
        Verify the count by the argument principle. [-]

    Examples
    --------
    >>> sp = exact_spectrum(ArmParams.paper(), Gains.paper_set_point(), omega_max=600.0)
    >>> np.round(sp.oscillatory(1).imag, 3)
    array([86.66])
    """
    if not (np.isfinite(omega_max) and omega_max > 0):
        raise ValueError(f"omega_max must be finite and > 0 [rad s^-1], got {omega_max!r}")
    loop = _Loop.of(params, gains)
    fast = _fast_real_estimate(loop)
    if real_min is None:
        real_min = min(-10.0 * omega_max, 3.0 * fast, -1.0)
        if fast == 0.0 or 3.0 * fast < -1e9:
            real_min = min(-10.0 * omega_max, -1e9) if fast != 0.0 else -10.0 * omega_max
    if real_max is None:
        real_max = 0.1 * omega_max + 10.0
    if not (real_min < 0 < real_max):
        raise ValueError("real_min must be < 0 < real_max [s^-1]")
    guesses = [_modal_guesses(params, gains, omega_max)]
    guesses.append(_real_axis_guesses(loop, real_min, real_max))
    s0 = np.concatenate(guesses)
    s0 = s0[np.abs(s0) > 10 * _ZERO_BOX]  # zeros at s = 0 are counted, not refined
    roots, last = _newton(loop, s0, rtol)
    roots = roots[(last <= 1e-10) & (np.abs(roots) > _ZERO_BOX)]
    roots = _clean(roots, omega_max, real_min, real_max)
    n_zero = int(round(_arg_count(loop, (-_ZERO_BOX, _ZERO_BOX, -_ZERO_BOX, _ZERO_BOX))))
    roots = np.concatenate([np.zeros(n_zero, dtype=complex), roots])
    _, res = _newton(loop, roots, rtol, max_iter=0)
    region = (float(real_min), float(real_max), -float(omega_max), float(omega_max))
    counted = -1
    if check_count:
        counted = int(round(_arg_count(loop, region)))
        if counted != roots.size:
            raise RuntimeError(
                f"exact_spectrum: the argument principle counts {counted} zeros in "
                f"{region} but {roots.size} were found; widen or move the region"
            )
    order = np.lexsort((roots.real, np.abs(roots.imag)))
    return ExactSpectrum(roots[order], region, counted, res[order])


def _clean(roots: ComplexArray, omega_max: float, re0: float, re1: float) -> ComplexArray:
    inside = (np.abs(roots.imag) <= omega_max) & (roots.real >= re0) & (roots.real <= re1)
    roots = roots[inside]
    # Snap near-real roots onto the axis (F is real there) and dedupe.
    tol = 1e-9
    roots = np.where(
        np.abs(roots.imag) <= tol * np.maximum(np.abs(roots), 1.0), roots.real + 0j, roots
    )
    out: list[complex] = []
    for r in sorted(roots, key=lambda z: (abs(z), z.imag)):
        if all(abs(r - o) > 1e-7 * max(abs(r), 1e-3) for o in out):
            out.append(complex(r))
    arr = np.array(out, dtype=complex)
    # Complete conjugate pairs (F(conj s) = conj F(s)).
    miss = [
        np.conj(r)
        for r in arr
        if r.imag != 0 and not np.any(np.abs(arr - np.conj(r)) <= 1e-7 * abs(r))
    ]
    if miss:
        arr = np.concatenate([arr, np.array(miss)])
    return arr


def _modal_guesses(params: ArmParams, gains: Gains, omega_max: float) -> ComplexArray:
    from .model import ModalModel

    omega1 = math.sqrt(params.alpha) * (1.875 / params.length) ** 2
    # beta_n l ~ (n - 1/2) pi: enough modes to pass 1.5 omega_max.
    n = int(math.ceil(math.sqrt(1.5 * omega_max / omega1) * 1.875 / math.pi + 1)) + 4
    p = params.replace(voltage_limit=None)
    ev = ModalModel(p, n_modes=max(n, 4), residual=True).eigenvalues(gains)
    return ev[np.abs(ev.imag) <= 1.2 * omega_max]


def _real_axis_guesses(loop: _Loop, re0: float, re1: float) -> ComplexArray:
    """Brackets of sign changes of F on the real axis (F is real there)."""
    out = []
    for lo, hi, sign in ((1e-6, -re0, -1.0), (1e-6, re1, 1.0)):
        x = sign * np.geomspace(lo, hi, 6000)
        g, _ = _F_scaled(loop, x.astype(complex))
        f = np.sign(g.real)
        idx = np.flatnonzero(f[1:] != f[:-1])
        for i in idx:
            a, b = x[i], x[i + 1]
            fa = g[i].real
            for _ in range(80):
                mid = 0.5 * (a + b)
                fm = _F_scaled(loop, np.array([mid], dtype=complex))[0][0].real
                if np.sign(fm) == np.sign(fa):
                    a, fa = mid, fm
                else:
                    b = mid
            out.append(0.5 * (a + b))
    return np.array(out, dtype=complex)


def eigenfunction(params: ArmParams, gains: Gains, s: complex) -> tuple[complex, Any]:
    """The cart amplitude X and the absolute displacement u(r) of the eigenmode at s.

    Returns ``(X, u)`` where ``u(r, derivative=0)`` evaluates d^j u/dr^j; the
    relative deflection is w = u - X. Normalised so that X = 1 when X != 0.
    Uses the Krylov form (accurate for |beta l| up to ~ 20). [m, m^(1-j)]
    """
    loop = _Loop.of(params, gains)
    s_arr = np.array([complex(s)])
    a = loop.alpha
    b = _beta(s_arr, a)
    b4 = -(s_arr**2) / a
    k1, k2, k3, k4 = _krylov(b * loop.length)
    bs = b[0]
    K1, K2, K3, K4 = k1[0], k2[0] / bs, k3[0] / bs**2, k4[0] / bs**3
    s2 = complex(s) ** 2
    mt = loop.tip_mass
    m = np.array(
        [
            [b4[0] * K3, K1, K2],
            [-s2 * K2 - mt * s2 * K1, -s2 * K4 - mt * s2 * K3, a * K1 - mt * s2 * K4],
            _control_row_krylov(loop, s_arr, b, b4)[0],
        ]
    )
    _, _, vh = np.linalg.svd(m)
    coef = np.conj(vh[-1])
    if abs(coef[0]) > 1e-12 * np.linalg.norm(coef):
        coef = coef / coef[0]
    X, C, D = coef

    def u(r: object, derivative: int = 0) -> NDArray[Any]:
        rr = np.asarray(r, dtype=float)
        kk = _krylov(bs * rr.astype(complex))
        Ks = [kk[0], kk[1] / bs, kk[2] / bs**2, kk[3] / bs**3]  # K1..K4
        # d/dr: K1 -> beta^4 K4, K2 -> K1, K3 -> K2, K4 -> K3
        cur = {1: X, 2: 0j, 3: C, 4: D}
        for _ in range(derivative):
            cur = {4: cur[1] * bs**4, 1: cur[2], 2: cur[3], 3: cur[4]}
        return np.asarray(cur[1] * Ks[0] + cur[2] * Ks[1] + cur[3] * Ks[2] + cur[4] * Ks[3])

    return complex(X), u
