"""The exact spectrum of the closed-loop PDE, complete in a proven region.

Formulation: the zeros of the characteristic function F(s) of
:mod:`shearopt.spectrum.characteristic` (entire without Kelvin-Voigt damping).

Completeness, without a guessed window:

1. :func:`~shearopt.spectrum.asymptotics.far_field_radius` derives, from the
   dominant balance of the semi-infinite arm's loop function and a bound on the
   tip reflections, a radius R beyond which no zero lies in the strip
   |Im s| <= omega_max, on either side of the imaginary axis, for the actual
   parameters and gains (every sensor, drive, payload, controller, damping model
   and delay). With Kelvin-Voigt damping the left strip holds a real chain going
   to -infinity and the accumulation point -1/eta; there the default window stops
   0.1 % right of -1/eta (with an explicit real_min further left, the band
   |Re s + 1/eta| <= 0.05/eta is excluded instead; info['excluded_band']).
2. The zeros inside the rectangle [re_min, re_max] x [-omega_max, omega_max] (minus
   the band) are counted by the argument principle on its boundary (sampled so that
   beta(s) l moves by at most 0.25 between samples, then adaptively until every
   phase increment is below 0.6 rad, and checked on a grid with every interval
   halved).
3. Starting points (the modal model, the chain of high modes, a sign-change scan
   of F along the real axis over the whole window and, with Kelvin-Voigt damping
   and a window reaching past -1/eta, the two real chains there) are refined by
   Newton steps
   on F to ``rtol``; if fewer zeros are found than counted, the rectangle is
   subdivided and each box counted again, until every missing zero is isolated
   and refined. The count and the zeros found must agree, else RuntimeError.

The result is a :class:`~shearopt.spectrum.result.Spectrum` with method 'exact',
every value resolved, the region proven complete, and the asymptotic law of the
high modes beyond omega_max (its ``decay_rate`` is that of the whole PDE loop).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import _validate as check
from ..model import ModalModel
from ..params import ArmParams, Gains
from ..resources import check_work
from .asymptotics import FarField, Tail, chain, far_field_radius, tail_law
from .characteristic import F_scaled, Loop, _first_quadrant_root
from .loop_gain import high_frequency_gain
from .result import DEFAULT_TOLERANCE, Spectrum

__all__ = ["exact_spectrum"]

ComplexArray = NDArray[Any]

#: Half-side of the square around s = 0 whose zeros are taken as exact zeros
#: (the cart position and integral states of the pure shear loop). [s^-1]
ZERO_BOX = 1e-9


# ----------------------------------------------------------------------------- Newton
def _newton_step(loop: Loop, s: ComplexArray) -> ComplexArray:
    """F(s) / F'(s), with F' by a central difference of F itself (smooth at its zeros)."""
    h = 1e-6 * np.maximum(np.abs(s), 1e-3)
    g0, m0 = F_scaled(loop, s)
    gp, mp = F_scaled(loop, s + h)
    gm, mm = F_scaled(loop, s - h)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        dF = (gp * np.exp(mp - m0) - gm * np.exp(mm - m0)) / (2 * h)
        step = g0 / dF
    return np.asarray(step)


def _newton(
    loop: Loop, s0: ComplexArray, rtol: float, max_iter: int = 60
) -> tuple[ComplexArray, NDArray[Any]]:
    """Newton on F, vectorised over starting points. Returns the roots and |last step|
    (inf where it did not settle)."""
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
        if np.any(bad):
            act[idx[bad]] = False
            idx, step = idx[~bad], step[~bad]
        mag = np.abs(step)
        big = mag > cap[idx]
        step = np.where(big, step / np.where(mag == 0, 1, mag) * cap[idx], step)
        s[idx] = s[idx] - step
        rel = np.abs(step) / np.maximum(np.abs(s[idx]), 1e-300)
        act[idx[(rel <= rtol) & ~big]] = False
    fin = np.isfinite(s)
    if np.any(fin):
        st = np.abs(_newton_step(loop, s[fin]))
        last[fin] = np.where(np.isfinite(st), st, np.inf)
    return s, last


# ------------------------------------------------------------------ argument principle
#: Largest change of beta l (any fourth root) between two contour samples. [-]
BETA_STEP = 0.25


def _beta_resolved(loop: Loop, path: Any, t: NDArray[Any]) -> NDArray[Any]:
    """Refine t until the oscillating parts of F move by at most BETA_STEP between
    samples.

    In the exponential form, F = det(M_E) det T e^m carries the explicit phase factor
    e^{i l (Im beta - Re beta)}, and M_E holds the entries e^{-beta l} and e^{i beta l}
    (the other end of each exponential column), of modulus e^{-Re beta l} and
    e^{-Im beta l}, whose phases Im beta l and Re beta l turn fast where |beta| is large.
    Near the Kelvin-Voigt point -1/eta, beta runs off to infinity while its argument
    swings, and a grid chosen by the phase increments alone can alias whole turns in
    both of its halvings. So the samples resolve l (Im beta - Re beta) everywhere, and
    beta l itself where one of those entries is not negligible (min(Re, Im) beta l
    < 40); far out along the real axis (beta's argument pi/4, every entry below e^-40)
    nothing is added. The branch of the fourth root may switch between samples (a
    factor i^k); the closest branch is used."""

    rot = np.array([1.0, 1j, -1.0, -1j])
    for _ in range(40):
        b = _first_quadrant_root(loop.beta4(path(t))) * loop.length
        cand = b[1:, None] - b[:-1, None] * rot[None, :]
        k = np.argmin(np.abs(cand), axis=1)
        db = cand[np.arange(cand.shape[0]), k]
        low = np.minimum(np.minimum(b.real, b.imag)[1:], np.minimum(b.real, b.imag)[:-1]) < 40.0
        need = np.where(low, np.abs(db), np.abs(db.imag - db.real))
        bad = ~(need <= BETA_STEP)  # NaN counts as unresolved
        if not np.any(bad):
            return t
        if t.size > 2_000_000:
            raise RuntimeError("argument principle: beta(s) varies too fast on the contour")
        idx = np.flatnonzero(bad)
        parts = np.ceil(
            np.minimum(np.where(np.isfinite(need[idx]), need[idx], 2.0) / BETA_STEP, 64)
        )
        extra = [
            t[i] + (t[i + 1] - t[i]) * np.arange(1, int(n)) / n
            for i, n in zip(idx, np.maximum(parts, 2))
        ]
        t = np.sort(np.concatenate([t, *extra]))
    raise RuntimeError("argument principle: beta(s) varies too fast on the contour")


def _phase_walk(loop: Loop, path: Any, t: NDArray[Any], max_step: float) -> float:
    """Total change of arg F along z = path(t), t ascending, refined adaptively until
    every increment is below ``max_step``, then verified against a grid with every
    interval halved (an increment close to 2 pi would alias to a small one and lose a
    turn; halving exposes it), until two grids agree."""
    t = _beta_resolved(loop, path, np.unique(np.clip(t, 0.0, 1.0)))

    def values(tt: NDArray[Any]) -> NDArray[Any]:
        g_, _m = F_scaled(loop, path(tt))
        if not np.all(np.isfinite(g_)) or np.any(g_ == 0):
            raise RuntimeError("argument principle: a zero lies on the contour")
        return g_

    def insert(
        t: NDArray[Any], g: NDArray[Any], tn: NDArray[Any]
    ) -> tuple[NDArray[Any], NDArray[Any]]:
        # F only at the new points (F is evaluated element by element, so the values
        # are those of evaluating the whole grid again)
        tt = np.concatenate([t, tn])
        order = np.argsort(tt, kind="stable")
        return tt[order], np.concatenate([g, values(tn)])[order]

    g = values(t)
    total = None
    for outer in range(8):
        for inner in range(60):
            dphi = np.angle(g[1:] / g[:-1])
            bad = np.abs(dphi) > max_step
            if not np.any(bad):
                break
            tn = 0.5 * (t[:-1] + t[1:])[bad]
            if inner == 59 or t.size + tn.size > 4_000_000:
                raise RuntimeError("argument principle: a zero lies on or too near the contour")
            t, g = insert(t, g, tn)
        new = float(np.sum(dphi))
        if total is not None and abs(new - total) < 1e-6:
            return new
        total = new
        if outer < 7:
            t, g = insert(t, g, 0.5 * (t[:-1] + t[1:]))
    raise RuntimeError("argument principle: the phase of F does not settle on the contour")


def _edge_grid(a: float, b: float, scale: float) -> NDArray[Any]:
    """Parameters in [0, 1] for the segment a..b of one coordinate: linear where
    |coordinate| <= scale, geometric beyond (both signs)."""
    lo, hi = min(a, b), max(a, b)
    pts = [np.linspace(max(lo, -scale), min(hi, scale), 2001)] if hi > -scale and lo < scale else []
    if hi > scale:
        pts.append(np.geomspace(max(scale, lo if lo > 0 else scale), hi, 600))
    if lo < -scale:
        pts.append(-np.geomspace(max(scale, -hi if hi < 0 else scale), -lo, 600))
    x = np.unique(np.concatenate(pts + [np.array([a, b])]))
    return np.asarray((x - a) / (b - a))


def _count_box(loop: Loop, box: tuple[float, float, float, float], max_step: float = 0.6) -> float:
    """Winding number of F around [re0, re1] x [im0, im1] (counter-clockwise)."""
    re0, re1, im0, im1 = box
    scale = 4.0 * max(abs(im0), abs(im1), 1.0)
    total = 0.0
    corners = [
        complex(re0, im0),
        complex(re1, im0),
        complex(re1, im1),
        complex(re0, im1),
        complex(re0, im0),
    ]
    for za, zb in zip(corners[:-1], corners[1:]):
        if za.imag == zb.imag:
            t = _edge_grid(za.real, zb.real, scale)
        else:
            t = np.linspace(0.0, 1.0, 401)

        def path(tt: NDArray[Any], za: complex = za, zb: complex = zb) -> ComplexArray:
            return za + (zb - za) * tt

        total += _phase_walk(loop, path, t, max_step)
    return total / (2 * np.pi)


def _count(
    loop: Loop, box: tuple[float, float, float, float], disc: tuple[float, float] | None
) -> int:
    """Zeros of F in ``box`` outside the excluded band |Re s - c| <= r (``disc`` = (c, r):
    the Kelvin-Voigt accumulation point and the half-width kept out of the window)."""
    parts = [box]
    if disc is not None:
        c, r = disc
        b0, b1, i0, i1 = box
        parts = []
        if b0 < c - r:
            parts.append((b0, min(b1, c - r), i0, i1))
        if b1 > c + r:
            parts.append((max(b0, c + r), b1, i0, i1))
    n = sum(_count_box(loop, p) for p in parts if p[1] > p[0])
    out = int(round(n))
    if abs(n - out) > 0.05:
        raise RuntimeError(f"argument principle: winding number {n:.3f} is not an integer")
    return out


# ------------------------------------------------------------------- starting points
def _real_axis_guesses(loop: Loop, re0: float, re1: float) -> ComplexArray:
    """Sign changes of F on the real axis (F is real there), refined by 24 bisection
    steps: the grid's ratio 1.002 becomes 1e-10 relative, where Newton on F takes over
    (the starting points only need to lie in the root's basin)."""
    out = []
    for lo, hi, sign in ((1e-7, -re0, -1.0), (1e-7, re1, 1.0)):
        if hi <= lo:
            continue
        x = sign * np.geomspace(lo, hi, 8000)
        g, _ = F_scaled(loop, x.astype(complex))
        f = np.sign(g.real)
        idx = np.flatnonzero((f[1:] != f[:-1]) & (f[1:] != 0) & (f[:-1] != 0))
        if idx.size == 0:
            continue
        a, b = x[idx].copy(), x[idx + 1].copy()
        fa = g[idx].real.copy()
        for _ in range(24):
            mid = 0.5 * (a + b)
            fm = F_scaled(loop, mid.astype(complex))[0].real
            same = np.sign(fm) == np.sign(fa)
            a, fa, b = np.where(same, mid, a), np.where(same, fm, fa), np.where(same, b, mid)
        out.append(0.5 * (a + b))
    return np.concatenate(out).astype(complex) if out else np.zeros(0, dtype=complex)


def _kelvin_voigt_guesses(loop: Loop, re0: float, disc: tuple[float, float] | None) -> ComplexArray:
    """Starting points for the two real chains left of -1/eta (Kelvin-Voigt damping).

    Mode n of the arm with beta_n^4 = b has s^2 + d s + alpha (1 + eta s) b = 0; once
    eta^2 alpha b > 4 both roots are real, s1 ~ -eta alpha b running to -infinity and
    s2 ~ -1/eta - 1/(eta^3 alpha b) accumulating at -1/eta from the left, too densely
    for a sign scan. beta_n l is taken as (n + f) pi for f in (-1/2, -1/4, 0, 1/4): the
    clamped-free law and its tip-mass and feedback-shifted variants, so that Newton from
    the union reaches every root of the chain in the window (duplicates are merged)."""
    if loop.eta <= 0:
        return np.zeros(0, dtype=complex)
    acc = -1.0 / loop.eta
    if re0 >= acc:
        return np.zeros(0, dtype=complex)
    a, eta, d, ln = loop.alpha, loop.eta, loop.d, loop.length
    gap = disc[1] if disc is not None else 0.0
    # s1 ~ -eta alpha b reaches re0 at b = |re0| / (eta alpha); s2's distance to -1/eta,
    # 1 / (eta^3 alpha b), reaches the band's half-width at b = 1 / (eta^3 alpha gap)
    b_max = max(abs(re0) / (eta * a), 1.0 / (eta**3 * a * gap) if gap > 0 else 0.0)
    n_max = int(math.ceil(b_max**0.25 * ln / math.pi)) + 2
    if n_max > 200_000:
        n_max = 200_000
    n = np.arange(1, n_max + 1, dtype=float)
    out = []
    for f in (-0.5, -0.25, 0.0, 0.25):
        b = ((n + f) * math.pi / ln) ** 4
        # s^2 + (d + eta alpha b) s + alpha b = 0
        p = d + eta * a * b
        disc_ = p * p - 4 * a * b
        real = disc_ > 0
        sq = np.sqrt(np.where(real, disc_, 0.0))
        s1 = -(p + sq) / 2
        s2 = np.where(real, (-2 * a * b) / (p + sq), np.nan)  # the small root, stably
        out += [s1[real], s2[real]]
    g = np.concatenate(out)
    g = g[np.isfinite(g) & (g >= re0) & (g < acc)]
    if disc is not None:
        g = g[np.abs(g - disc[0]) > disc[1]]
    return g.astype(complex)


def _modal_guesses(params: ArmParams, gains: Gains, omega_max: float) -> ComplexArray:

    omega1 = math.sqrt(params.alpha) * (1.875 / params.length) ** 2
    n = int(math.ceil(math.sqrt(1.5 * omega_max / omega1) * 1.875 / math.pi + 1)) + 4
    p = params.replace(voltage_limit=None, input_delay=0.0)
    try:
        ev = ModalModel(p, n_modes=max(n, 4), residual=True).eigenvalues(gains)
    except ValueError:
        return np.zeros(0, dtype=complex)
    return ev[np.abs(ev.imag) <= 1.2 * omega_max]


def _clean(
    roots: ComplexArray, box: tuple[float, float, float, float], disc: tuple[float, float] | None
) -> ComplexArray:
    re0, re1, im0, im1 = box
    inside = (roots.imag >= im0) & (roots.imag <= im1) & (roots.real >= re0) & (roots.real <= re1)
    if disc is not None:
        inside &= np.abs(roots.real - disc[0]) > disc[1]
    roots = roots[inside & np.isfinite(roots)]
    roots = np.where(
        np.abs(roots.imag) <= 1e-9 * np.maximum(np.abs(roots), 1.0), roots.real + 0j, roots
    )
    out: list[complex] = []
    for r in sorted(roots, key=lambda z: (abs(z), z.imag)):
        if all(abs(r - o) > 1e-7 * max(abs(r), 1e-3) for o in out):
            out.append(complex(r))
    arr = np.array(out, dtype=complex)
    miss = [
        np.conj(r)
        for r in arr
        if r.imag != 0 and not np.any(np.abs(arr - np.conj(r)) <= 1e-7 * abs(r))
    ]
    if miss:
        arr = np.concatenate([arr, np.array(miss)])
    return arr


Box = tuple[float, float, float, float]


def _split(box: Box, known: ComplexArray, attempt: int = 0) -> list[Box]:
    """Two halves (in log scale along Re where the box is far from the imaginary axis),
    the cut placed away from the known roots (a zero on a cut breaks the count)."""
    re0, re1, im0, im1 = box
    w_re, w_im = re1 - re0, im1 - im0
    along_re = w_re >= w_im or (re0 > 0 and re1 / re0 > 4.0) or (re1 < 0 and re0 / re1 > 4.0)
    if along_re:
        if re0 > 0 and re1 / re0 > 2.0:
            base, span = math.sqrt(re0 * re1), 0.25 * (math.sqrt(re0 * re1) - re0)
        elif re1 < 0 and re0 / re1 > 2.0:
            base, span = -math.sqrt(re0 * re1), 0.25 * (re1 + math.sqrt(re0 * re1))
        else:
            base, span = 0.5 * (re0 + re1), 0.2 * w_re
        coord = known.real
    else:
        base, span = 0.5 * (im0 + im1), 0.2 * w_im
        coord = known.imag
    cands = base + span * np.array([0.0, 0.11, -0.13, 0.29, -0.31, 0.47, -0.43, 0.61])
    cands = np.roll(cands, -attempt)
    lo, hi = (re0, re1) if along_re else (im0, im1)
    cands = cands[(cands > lo) & (cands < hi)]
    if coord.size:
        dist = np.array([np.min(np.abs(coord - c)) for c in cands])
        cut = float(cands[np.argmax(dist)]) if attempt == 0 else float(cands[0])
    else:
        cut = float(cands[0])
    if along_re:
        return [(re0, cut, im0, im1), (cut, re1, im0, im1)]
    return [(re0, re1, im0, cut), (re0, re1, cut, im1)]


def _inside(z: ComplexArray, box: Box) -> ComplexArray:
    return np.asarray(
        (z.real >= box[0]) & (z.real <= box[1]) & (z.imag >= box[2]) & (z.imag <= box[3])
    )


def _search(
    loop: Loop,
    box: Box,
    disc: tuple[float, float] | None,
    known: ComplexArray,
    rtol: float,
    depth: int = 0,
) -> list[complex]:
    """Zeros in ``box`` that ``known`` lacks: count by the argument principle, try
    Newton from points of the box, else split it (cuts away from known roots)."""
    missing = _count(loop, box, disc) - int(np.sum(_inside(known, box)))
    if missing <= 0:
        return []
    re0, re1, im0, im1 = box
    xs = np.array([0.5, 0.25, 0.75, 0.1, 0.9])
    pts = [complex(re0 + a * (re1 - re0), im0 + b * (im1 - im0)) for a in xs for b in xs]
    roots, last = _newton(loop, np.array(pts), rtol)
    ok = (last <= 1e-8 * np.maximum(np.abs(roots), 1.0)) & np.isfinite(roots) & _inside(roots, box)
    if disc is not None:
        ok &= np.abs(roots.real - disc[0]) > disc[1]
    new: list[complex] = []
    for r, st in zip(roots[ok], last[ok]):
        # the same root when closer than its own Newton uncertainty allows
        tol = max(1e-7 * max(abs(r), 1e-3), 1e3 * st)
        if np.all(np.abs(known - r) > tol) and all(abs(r - o) > tol for o in new):
            new.append(complex(r))
    if len(new) >= missing:
        return new
    if depth > 48:
        raise RuntimeError(f"exact_spectrum: could not isolate the zeros counted in {box}")
    known2 = np.concatenate([known, np.array(new, complex)])
    for attempt in range(4):
        try:
            found = list(new)
            for sub in _split(box, known2, attempt):
                found += _search(
                    loop,
                    sub,
                    disc,
                    np.concatenate([known, np.array(found, complex)]),
                    rtol,
                    depth + 1,
                )
            return found
        except RuntimeError as exc:
            if "contour" not in str(exc) or attempt == 3:
                raise
    return list(new)


# ------------------------------------------------------------------------ the entry
def _expected_count(params: ArmParams, omega_max: float) -> int:
    """About how many zeros lie in the strip |Im s| <= omega_max: two per arm mode
    below omega_max (omega_n ~ sqrt(alpha) (n pi / l)^2), and a few real ones. [-]"""
    n = math.sqrt(omega_max / math.sqrt(params.alpha)) * params.length / math.pi
    return int(2 * n) + 8


def _check_work(params: ArmParams, omega_max: float) -> None:
    """Refuse a strip whose zeros would take longer than the work budget to find.

    The zeros grow like sqrt(omega_max) and each costs Newton steps and its share of
    the argument-principle contour, which lengthens with them. Measured (paper's arm,
    default gains, 2-core reference machine): omega_max = 1e7 rad/s: 407 zeros, 0.9 s;
    1e8: 1285, 8.6 s; 1e9: 4055, 13 s; 1e10: 12819, 191 s. Estimate 3 ms per zero
    times (1 + zeros / 4000) (1.4, 5.1, 25, 160 s for those): with the default budget
    the strip ends near 3e9 rad/s for this arm (every value the suite, the report and
    the CLI use is at most 4e5 rad/s, ~80 zeros)."""

    n = _expected_count(params, omega_max)
    check_work(
        3e-3 * n * (1.0 + n / 4000.0),
        f"exact_spectrum with omega_max = {omega_max:g} [rad/s] (about {n} eigenvalues in "
        "the strip)",
        "lower omega_max [rad/s]",
    )


def exact_spectrum(
    params: ArmParams,
    gains: Gains,
    omega_max: float = 1.0e4,
    real_min: float | None = None,
    real_max: float | None = None,
    rtol: float = 1e-12,
    check_count: bool = True,
    tail: bool = True,
) -> Spectrum:
    """All eigenvalues of the closed-loop PDE with |Im s| <= omega_max, proven complete.

    Parameters
    ----------
    params : ArmParams
        The arm and loop (no modal damping: ``damping_ratio`` must be 0; viscous
        and Kelvin-Voigt damping and an input delay are exact).
    gains : Gains
        The gains (k [V m^2], k1 [V/m], k2 [V/(m s)]).
    omega_max : float
        Half-height of the strip searched. [rad s^-1]
    real_min, real_max : float, optional
        Narrow the window (the result then says it is complete in that window
        only). Default: the proven far-field radius on each side. [s^-1]
    rtol : float
        Newton stopping tolerance on |step| / |s|. [-]
    check_count : bool
        Count by the argument principle and search until the count is met. [-]
    tail : bool
        Compute the asymptotic law of the modes beyond omega_max (needed for
        ``decay_rate``). [-]

    Returns
    -------
    Spectrum
        method 'exact'; ``region`` is the window proven complete.

    Examples
    --------
    >>> from shearopt import ArmParams, Gains
    >>> sp = exact_spectrum(ArmParams.paper(), Gains.paper_set_point(), omega_max=600.0)
    >>> np.round(sp.oscillatory(1).imag, 3)
    array([86.66])
    >>> sp.verdict
    'exponentially stable'
    """
    omega_max = check.real("omega_max", omega_max, "rad s^-1", lo=0.0, lo_open=True)
    check_count = check.boolean("check_count", check_count)
    tail = check.boolean("tail", tail)
    rtol = check.real("rtol", rtol, "-", lo=0.0, lo_open=True)
    if not isinstance(params, ArmParams):
        raise ValueError("params must be an ArmParams")
    _check_work(params, omega_max)
    gains = Gains.of(gains)
    loop = Loop.of(params, gains)
    ff = far_field_radius(loop, omega_max)
    disc = None
    if loop.eta > 0:
        # Kelvin-Voigt: s = -1/eta is an accumulation point, and left of it a chain of
        # real roots goes to -infinity. The default window stops 0.1 % right of it (the
        # roots near it come from the left); a real_min further left keeps a band
        # around it out of the window.
        acc = -1.0 / loop.eta
        default_min = acc * (1.0 - 1e-3)
        if real_min is not None and real_min < acc:
            # a vertical band |Re s + 1/eta| <= 0.05/eta is kept out (the roots there
            # crowd ever closer to -1/eta: closer than any tolerance, whatever the strip)
            disc = (acc, 0.05 / loop.eta)
    else:
        default_min = -ff.radius
    re0 = default_min if real_min is None else check.real("real_min", real_min, "s^-1")
    re1 = ff.radius if real_max is None else check.real("real_max", real_max, "s^-1")
    if not re0 < 0 < re1:
        raise ValueError("real_min must be < 0 < real_max [s^-1]")
    box = (re0, re1, -omega_max, omega_max)
    proven = (re1 >= ff.radius) and (re0 <= (default_min if loop.eta > 0 else -ff.radius))

    guesses = [
        _modal_guesses(params, gains, omega_max),
        _real_axis_guesses(loop, re0, re1),
        _kelvin_voigt_guesses(loop, re0, disc),
    ]
    if tail:
        n_top = (
            int(math.ceil(math.sqrt(omega_max / math.sqrt(loop.alpha)) * loop.length / math.pi)) + 2
        )
        if n_top >= 3:
            ch = chain(loop, np.arange(3, n_top + 1))
            guesses.append(np.concatenate([ch, np.conj(ch)]))
    s0 = np.concatenate(guesses)
    s0 = s0[np.isfinite(s0) & (np.abs(s0) > 10 * ZERO_BOX)]
    roots, last = _newton(loop, s0, rtol)
    ok = last <= 1e-8 * np.maximum(np.abs(roots), 1.0)
    roots = _clean(roots[ok & (np.abs(roots) > ZERO_BOX)], box, disc)
    n_zero = int(round(_count_box(loop, (-ZERO_BOX, ZERO_BOX, -ZERO_BOX, ZERO_BOX))))
    roots = np.concatenate([np.zeros(n_zero, dtype=complex), roots])
    counted: int | None = None
    if check_count:
        counted = _count(loop, box, disc)
        if counted > roots.size:
            extra = _search(loop, box, disc, roots, rtol)
            roots = _clean(np.concatenate([roots[roots != 0], np.array(extra, complex)]), box, disc)
            roots = np.concatenate([np.zeros(n_zero, dtype=complex), roots])
        if counted != roots.size:
            raise RuntimeError(
                f"exact_spectrum: the argument principle counts {counted} zeros in {box} "
                f"but {roots.size} were found"
            )
    _, step = _newton(loop, roots, rtol, max_iter=0)
    step = np.where(roots == 0, ZERO_BOX, step)
    order = np.lexsort((roots.real, np.abs(roots.imag)))
    roots, step = roots[order], step[order]
    tl = _tail(loop, params, omega_max) if tail else None
    info: dict[str, Any] = {
        "far_field": {
            "radius": ff.radius,
            "dominance_radius": ff.dominance_radius,
            "reflection_radius": ff.reflection_radius,
            "balance": ff.balance,
            "left_bounded": ff.left_bounded,
        },
        "proven_complete": bool(proven),
        "excluded_band": disc,
        "zeros_at_origin": n_zero,
    }
    return Spectrum(
        roots,
        np.ones(roots.size, dtype=bool),
        "exact",
        np.abs(step),
        tl,
        (float(re0), float(re1), -float(omega_max), float(omega_max)),
        counted,
        DEFAULT_TOLERANCE,
        info,
    )


def _tail(loop: Loop, params: ArmParams, omega_max: float) -> Tail:
    n_from = max(
        3, int(math.floor(math.sqrt(omega_max / math.sqrt(loop.alpha)) * loop.length / math.pi)) - 1
    )
    if loop.delay > 0:
        hf = high_frequency_gain(params, Gains(loop.k, loop.k1, loop.k2))
        if hf["limsup"] >= 1.0:
            return Tail(
                "delay_unstable",
                float("inf"),
                float("inf"),
                n_from,
                "Re ~ ln|L(i omega)| / tau_d",
                "the input delay destabilises the high modes: the high-frequency loop gain "
                f"limsup |L(i omega)| = {hf['limsup']:.3g} > 1 (Logemann-Rebarber-Weiss), so "
                "Re lambda -> +infinity along a chain of delay roots",
                {},
                {"loop_gain": {k: v for k, v in hf.items() if k != "peaks"}},
            )
    return tail_law(loop, n_from)


def far_field(params: ArmParams, gains: Gains, omega_max: float = 1e4) -> FarField:
    """The proven far-field radius for these parameters (see asymptotics)."""
    return far_field_radius(Loop.of(params, Gains.of(gains)), omega_max)
