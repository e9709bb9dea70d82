"""One chunk of a stability map: eigenvalues at N modes, resolution check against 2N,
the PDE's high-mode law, and the per-point verdict.

Per point (gains g):

1. all eigenvalues of the N-mode loop (dense ``eigvals`` of the batched
   closed-loop matrices built from the gain polynomial, or roots supplied by the
   caller), polished by Newton steps on the N-mode secular function D_N
   (:mod:`shearopt.structure`), which restores the digits a dense solver loses on
   the slow PI root;
2. each is followed by Newton steps on the 2N-mode secular function D_2N: a value
   is *resolved* when it moves by less than ``drift_tol`` relative (the drift
   ratio of eigentools' CriticalFinder);
3. ``rate`` = max Re over the resolved values (sampled: ln of the largest |z| over
   T); ``converged`` = the deciding value is resolved and no unresolved value lies
   above it;
4. ``decay_rate`` = min(-rate, -tail), the tail being the PDE's law of the modes
   that no truncation holds (:func:`shearopt.spectrum.asymptotics.tail_law`, per
   shear gain; k1, k2 enter the high modes only at lower order), so a loop whose
   high modes lose their damping (drive lag, no damping) reads 0: not
   exponentially stable. Sampled loops use the open-loop decay of the modes
   beyond N, exp(-b_n T / 2), to leading order (b_n: the modal damping
   coefficient), and rely on ``converged`` (the ideal servo without damping does
   not converge in N: the held voltage steps the cart velocity);
5. ``stable`` = decay_rate > max(tolerance, the deciding value's drift), with
   tolerance 1e-9 1/s;
6. ``reason``: 0 ok, 1 not converged in N, 2 non-finite intermediate result (the
   point's matrices or eigenvalues overflowed: a huge gain), 3 the decay rate is
   set by the high-mode law, not by a resolved value, 4 the verdict is sound but no
   oscillatory eigenvalue is resolved (to 1e-3), so ``zeta_min``, ``omega_least`` and
   ``rate_vibration`` are NaN, 5 the verdict is sound but an oscillatory value that is
   not resolved is less damped than ``zeta_min`` (which then holds the least damped
   resolved value, a bound the truth may undercut: raise ``n_modes``). A NaN variable
   never comes with reason 0.

An eigenvalue that is an open-loop pole the loop does not see (every arm mode at
k = 0) is no zero of the secular function, so Newton leaves it: it is taken as that
pole and resolved against the 2N loop's poles (:func:`_decoupled`).
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..params import ArmParams, Gains
from ..spectrum.asymptotics import tail_sups
from ..spectrum.characteristic import Loop
from ..spectrum.discrete import pde_tail
from ..structure import newton_batch
from .aberth import newton_structured, structured_roots
from .config import (
    MapConfig,
    _eigvals,
    _Prepared,
    prepare,
)

__all__ = ["MapConfig", "compute_chunk", "map_point", "VARIABLES", "REASONS"]

#: Absolute decay-rate tolerance of ``stable``. [s^-1]
TOLERANCE = 1e-9

REASONS = {
    0: "ok",
    1: "not converged in N (the deciding eigenvalue moves between N and 2N modes)",
    2: "non-finite intermediate result (overflow of the point's matrices or eigenvalues)",
    3: "decay rate set by the high-mode law of the PDE, not by a resolved eigenvalue",
    4: "no resolved oscillatory eigenvalue: zeta_min, omega_least, rate_vibration undefined",
    5: "zeta_min undecided: an oscillatory eigenvalue not resolved in N is less damped",
}

#: name -> (dtype, fill value)
VARIABLES: dict[str, tuple[str, Any]] = {
    "rate": ("f8", np.nan),
    "decay_rate": ("f8", np.nan),
    "rate_vibration": ("f8", np.nan),
    "stable": ("bool", False),
    "converged": ("bool", False),
    "zeta_min": ("f8", np.nan),
    "omega_least": ("f8", np.nan),
    "reason": ("i1", 2),
}


#: bins per decade of |k| for the tail law of many distinct shear gains (3.7 % apart)
TAIL_BINS = 64


def _tails(params: ArmParams, ks: NDArray[Any], n_from: int, rate: NDArray[Any]) -> NDArray[Any]:
    """sup Re of the high modes at every shear gain in ``ks``. [s^-1]

    With few distinct gains (a map axis), each is evaluated (cached). With many (random
    points), the law is evaluated at the edges of bins 10^(1/64) apart in |k| (3.7 %),
    and a point takes the larger edge value only where both edges lie more than 10 %
    (and 1e-6 1/s) below the point's decisive resolved rate ``rate``: there the tail
    cannot decide the decay rate, assuming it varies monotonically across one bin.
    Every other point gets its own exact evaluation."""
    ks = np.asarray(ks, dtype=float)
    uniq, inv = np.unique(ks, return_inverse=True)
    if uniq.size <= 2 * TAIL_BINS:
        return _screened(params, uniq, n_from, inv, rate)
    out = np.full(ks.size, np.nan)
    with np.errstate(divide="ignore"):
        lk = np.log10(np.abs(ks))
    ok = np.isfinite(lk) & (ks != 0)
    lo_i = np.floor(np.where(ok, lk, 0.0) * TAIL_BINS).astype(np.int64)
    sign = np.sign(ks)
    cand = np.flatnonzero(ok & np.isfinite(rate))
    keys = sorted({(float(sign[j]), int(lo_i[j]) + d) for j in cand for d in (0, 1)})
    kv = np.array([sg * 10.0 ** (i / TAIL_BINS) for sg, i in keys])
    edge = dict(zip(keys, _tail_sup_many(params, kv, n_from).tolist()))

    def at(sg: float, i: int) -> float:
        return float(edge[(sg, i)])

    for j in cand:
        a, b = at(float(sign[j]), int(lo_i[j])), at(float(sign[j]), int(lo_i[j]) + 1)
        hi = max(a, b)
        margin = max(0.1 * abs(rate[j]), 1e-6)
        if np.isfinite(hi) and hi < rate[j] - margin:
            out[j] = hi
    rest = np.flatnonzero(np.isnan(out))
    if rest.size:
        out[rest] = _tail_sup_many(params, ks[rest], n_from)
    return out


#: the screen skips the full tail law of a gain only where its estimate lies below
#: every point's rate by more than this share of |rate| (and 1e-3 1/s)
SCREEN_MARGIN = 0.5


def _screened(
    params: ArmParams, uniq: NDArray[Any], n_from: int, inv: NDArray[Any], rate: NDArray[Any]
) -> NDArray[Any]:
    """The tail at each point (gain uniq[inv[j]]): the full law where it could decide
    the point's decay rate, else the screen's estimate (read from 36 of the chain's
    500 indices: :func:`~shearopt.spectrum.asymptotics.tail_sups` with ``screen``).
    A gain's full law is skipped only when the estimate lies below every one of its
    points' rates by SCREEN_MARGIN |rate| and 1e-3 1/s; a point without a resolved
    rate always gets it. Where the estimate is below the rate, decay_rate = -rate and
    the reason are what the full law gives, so the map's variables are the same as
    with the full law at every point (``tests/test_maps.py`` compares, over every
    drive, sensor and damping model) unless the chain between the screened indices
    rises by more than that margin above all of them."""
    thr = np.where(
        np.isfinite(rate), rate - np.maximum(SCREEN_MARGIN * np.abs(rate), 1e-3), -np.inf
    )
    low = np.full(uniq.size, np.inf)
    np.minimum.at(low, inv, thr)
    est = _tail_screen(params, uniq, n_from)
    need = ~(est < low)  # NaN (no screen for this loop) included
    vals = est.copy()
    if np.any(need):
        vals[need] = _tail_sup_many(params, uniq[need], n_from)
    return vals[inv]  # type: ignore[no-any-return]


def _tail_screen(params: ArmParams, ks: NDArray[Any], n_from: int) -> NDArray[Any]:
    """The screen's estimate of the tail at every k of ``ks`` (NaN where the loop has
    no batched chain: input delay, modal damping). [s^-1]"""
    out = np.full(ks.size, np.nan)
    p = params.replace(voltage_limit=None)
    if not (p.input_delay == 0 and p.damping_ratio == 0) or ks.size == 0:
        return out
    todo = [j for j, k in enumerate(ks.tolist()) if (p, k, n_from) not in _SCREEN_CACHE]
    if todo:
        loop = Loop.of(p, Gains(1.0, 0.0, 0.0))
        vals = tail_sups(loop, ks[todo], max(3, n_from), screen=True)
        if len(_SCREEN_CACHE) > 65536:
            _SCREEN_CACHE.clear()
        for j, v in zip(todo, vals.tolist()):
            _SCREEN_CACHE[(p, float(ks[j]), n_from)] = float(v)
    return np.array([_SCREEN_CACHE[(p, float(k), n_from)] for k in ks.tolist()])


_SCREEN_CACHE: dict[tuple[ArmParams, float, int], float] = {}


def _tail_sup_many(params: ArmParams, ks: NDArray[Any], n_from: int) -> NDArray[Any]:
    """_tail_sup at every k of ``ks``: cached values reused, the others computed in one
    batch of chains (:func:`~shearopt.spectrum.asymptotics.tail_sups`, the same
    numbers as one call per gain). [s^-1]"""
    ks = np.asarray(ks, dtype=float)
    out = np.full(ks.size, np.nan)
    todo: list[int] = []
    for j, k in enumerate(ks.tolist()):
        key = (params, k, n_from)
        if key in _TAIL_CACHE:
            out[j] = _TAIL_CACHE[key]
        else:
            todo.append(j)
    if not todo:
        return out
    p = params.replace(voltage_limit=None)
    simple = p.input_delay == 0 and p.damping_ratio == 0
    if simple:
        loop = Loop.of(p, Gains(1.0, 0.0, 0.0))
        vals = tail_sups(loop, ks[todo], max(3, n_from))
    else:
        vals = np.array([_tail_sup(params, float(ks[j]), n_from) for j in todo])
    for j, v in zip(todo, vals.tolist()):
        if len(_TAIL_CACHE) > 65536:
            _TAIL_CACHE.clear()
        _TAIL_CACHE[(params, float(ks[j]), n_from)] = float(v)
        out[j] = v
    return out


_TAIL_CACHE: dict[tuple[ArmParams, float, int], float] = {}


@lru_cache(maxsize=4096)
def _tail_sup(params: ArmParams, k: float, n_from: int) -> float:
    """sup Re of the PDE's high modes beyond n_from at shear gain k. [s^-1]"""
    t = pde_tail(params.replace(voltage_limit=None), Gains(k, 0.0, 0.0), n_from)
    return float("nan") if t is None else float(t.sup_beyond)


def _rates(v: NDArray[Any], sampled: bool, T: float) -> NDArray[Any]:
    """Continuous-time values of roots v: v itself, or ln(z) / T (sampled). [s^-1]"""
    if not sampled:
        return v
    z = np.where(np.abs(v) == 0, 1e-300, v).astype(complex)
    # a real negative z (the Nyquist oscillation, z^j alternating) is on the branch cut:
    # rounding its imaginary part to -0 or -1e-18 would give -i pi / T and drop it from
    # the upper half plane. Every such z is taken with Im = +0 (ln z = ln|z| + i pi).
    cut = (z.real < 0) & (np.abs(z.imag) <= 1e-12 * np.abs(z))
    z = np.where(cut, z.real + 0j, z)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.log(z) / T  # type: ignore[no-any-return]


def _newton(
    cfg: MapConfig, fine: bool, x0: NDArray[Any], g: NDArray[Any], iterations: int
) -> NDArray[Any]:
    """Newton on the N-mode (``fine``: 2N-mode) loop from x0, row i at gains g[i]: the
    compiled steps on f = prod (x - p_j) D where the loop has that form and numba is
    installed (:func:`shearopt.maps.aberth.newton_structured`, 5-10x faster), else
    numpy's on D (:func:`shearopt.structure.newton_batch`). The same roots, to the
    steps' rtol of 1e-14; the two differ only where D has a pole of zero residue (a
    decoupled mode, k = 0): f's Newton stays on it, D's leaves it (:func:`_decoupled`
    restores it)."""
    out = newton_structured(cfg, fine, x0, g, iterations)
    if out is None:
        pr = prepare(cfg)
        out = newton_batch(pr.fn2 if fine else pr.fn, x0, g, iterations=iterations)
    return out[0]


def _polish_and_drift(
    cfg: MapConfig, pr: _Prepared, g: NDArray[Any], v: NDArray[Any], trivial: NDArray[Any]
) -> tuple[NDArray[Any], NDArray[Any]]:
    """Newton on D_N from the N-mode roots (kept where it moves them by more than 1e-3),
    then on D_2N from there: (polished roots, |2N value - N value|, inf where Newton
    failed). Roots of one row belong to the point of that row of g."""
    v1 = _newton(cfg, False, v, g, 8)
    moved = np.abs(v1 - v) > 1e-3 * np.maximum(np.abs(v), pr.omega1 * 1e-6)
    failed = moved | ~np.isfinite(v1)
    v1 = np.where(failed | trivial, v, v1)
    v2 = _newton(cfg, True, v1, g, 10)
    drift = np.where(np.isfinite(v2), np.abs(v2 - v1), np.inf)
    return _decoupled(pr, v1, drift, failed & ~trivial)


#: a root this close (relative) to an open-loop pole, where Newton on D fails, is that
#: pole: a mode the loop does not see (k = 0, or a zero of the sensor's row)
POLE_MATCH = 1e-9


def _decoupled(
    pr: _Prepared, v: NDArray[Any], drift: NDArray[Any], failed: NDArray[Any]
) -> tuple[NDArray[Any], NDArray[Any]]:
    """Roots that are open-loop poles of the N-mode loop with zero residue in D (a mode
    decoupled from the loop: every arm mode at k = 0) are no zeros of D, so Newton on D
    leaves them and their 2N drift reads as unresolved. They are eigenvalues of both
    loops exactly when the 2N loop has the same pole (the cantilever modes 1..N are the
    same in both; the residual mode is not): such a root takes the pole's value and, as
    its drift, the distance to the nearest pole of D_2N. Other roots are unchanged."""
    idx = np.flatnonzero(failed)
    if idx.size == 0 or pr.poles.size == 0:
        return v, drift
    flat_v, flat_d = v.reshape(-1).copy(), drift.reshape(-1).copy()
    r = flat_v[idx]
    tol = POLE_MATCH * np.maximum(np.abs(r), 1e-12)
    d1 = np.abs(r[:, None] - pr.poles[None, :])
    near = d1.min(axis=1) <= tol
    if np.any(near):
        p1 = pr.poles[np.argmin(d1[near], axis=1)]
        d2 = np.abs(p1[:, None] - pr.poles2[None, :]).min(axis=1)
        j = idx[near]
        flat_v[j] = p1
        flat_d[j] = np.minimum(flat_d[j], d2)
    return flat_v.reshape(v.shape), flat_d.reshape(drift.shape)


def _resolution(
    cfg: MapConfig, pr: _Prepared, v1: NDArray[Any], drift: NDArray[Any], trivial: NDArray[Any]
) -> tuple[NDArray[Any], NDArray[Any], NDArray[Any]]:
    """(scale, resolved, loose) of roots v1 with their 2N drift: resolved to
    ``cfg.drift_tol`` relative (the verdict), loosely to 1e-3 (the vibration metrics);
    the structural zeros count as resolved."""
    sampled = cfg.sample_time is not None
    scale = np.maximum(
        np.abs(v1), (1e-6 if not sampled else 1e-9) * (pr.omega1 if not sampled else 1.0)
    )
    resolved = (drift <= cfg.drift_tol * scale) | trivial
    loose = (drift <= 1e-3 * scale) | trivial
    return scale, resolved, loose


def _oscillatory(lam: NDArray[Any]) -> NDArray[Any]:
    """Values in the upper half plane (one of each conjugate pair). [-]"""
    return lam.imag > 1e-9 * np.maximum(np.abs(lam), 1.0)  # type: ignore[no-any-return]


#: roots per point checked first at 2N: the largest real parts and the least damped
CHECK_FIRST = 3


def _check_roots(
    cfg: MapConfig,
    pr: _Prepared,
    g: NDArray[Any],
    v: NDArray[Any],
    trivial: NDArray[Any],
    full: bool = False,
) -> tuple[NDArray[Any], NDArray[Any], NDArray[Any]]:
    """Polished roots, their 2N drift and their continuous-time values (:func:`_rates`),
    computed only for the roots that can decide a map variable; the others keep their
    N-mode value and drift inf (unresolved).

    The variables read the polished value of resolved roots only: the rate is the
    largest real part, the verdict also asks that no unresolved root lies at or above
    it, zeta_min is the least damping ratio of the oscillatory ones, rate_vibration
    their largest real part. A root whose N-mode value lies (with a 1e-6 relative
    margin, far above the polish's change) below the rate, above zeta_min and below
    rate_vibration of the roots checked so far changes none of them, resolved or not:
    the checked roots only raise the rate and rate_vibration and lower zeta_min. So
    the largest-real-part and least-damped roots of each point are checked first, then
    every root that could still matter, until none is left; the variables equal those
    of checking every root (``full=True``; ``tests/test_maps.py`` compares)."""
    sampled = cfg.sample_time is not None
    T = float(cfg.sample_time) if sampled else 1.0  # type: ignore[arg-type]
    v1 = v.copy()
    drift = np.full(v.shape, np.inf)
    lam0 = _rates(v, sampled, T)
    lam = lam0.copy()  # kept up to date root by root (the logarithms cost)
    if full:
        todo = np.ones(v.shape, dtype=bool)
    else:
        re0 = np.where(np.isfinite(lam0.real), lam0.real, np.inf)
        mag0 = np.abs(lam0)
        osc0 = _oscillatory(lam0)
        with np.errstate(invalid="ignore", divide="ignore"):
            zeta0 = np.where(osc0, -lam0.real / mag0, np.inf)
        k = min(CHECK_FIRST, v.shape[1])
        todo = np.zeros(v.shape, dtype=bool)
        rows = np.arange(v.shape[0])[:, None]
        todo[rows, np.argsort(-re0, axis=1)[:, :k]] = True
        todo[rows, np.argsort(zeta0, axis=1)[:, :k]] = True
        todo |= ~np.isfinite(lam0)
    checked = np.zeros(v.shape, dtype=bool)
    while np.any(todo):
        r, c = np.nonzero(todo)
        pv, dr = _polish_and_drift(cfg, pr, g[r], v[r, c][:, None], trivial[r, c][:, None])
        v1[r, c], drift[r, c] = pv[:, 0], dr[:, 0]
        lam[r, c] = _rates(pv[:, 0], sampled, T)
        checked |= todo
        if full:
            break
        _, res, loose = _resolution(cfg, pr, v1, drift, trivial)
        res &= checked
        rate = np.where(res, lam.real, -np.inf).max(axis=1, keepdims=True)
        osc = loose & checked & _oscillatory(lam)
        with np.errstate(invalid="ignore", divide="ignore"):
            zmin = np.where(osc, -lam.real / np.abs(lam), np.inf).min(axis=1, keepdims=True)
        rv = np.where(osc, lam.real, -np.inf).max(axis=1, keepdims=True)
        marg = 1e-6 * (np.abs(lam0) + np.abs(rate) + 1e-9)
        marg = np.where(np.isfinite(marg), marg, np.inf)
        relevant = (
            (re0 >= rate - marg)
            | (osc0 & (zeta0 <= zmin + 1e-6 * np.abs(zmin) + 1e-12))
            | (osc0 & (re0 >= rv - marg))
        )
        todo = relevant & ~checked
    return v1, drift, lam


def compute_chunk(
    cfg: MapConfig, gains: NDArray[Any], roots: Any = None, full_check: bool = False
) -> dict[str, NDArray[Any]]:
    """Evaluate one chunk: gains of shape (n_pts, 3) = (k, k1, k2). ``roots`` may supply
    the N-mode eigenvalues; else ``cfg.kernel`` decides: dense eigvals, or the
    structured kernel (:func:`shearopt.maps.aberth.structured_roots`, continuation
    along the chunk's grid, dense fallback per point). The 2N resolution check runs on
    the roots that can decide a variable (:func:`_check_roots`; ``full_check=True``:
    on every root, the same variables)."""
    gains = np.asarray(gains, dtype=float)
    pr = prepare(cfg)
    if roots is None and cfg.kernel == "structured":
        sr = structured_roots(cfg, gains)
        ev, ok = sr.roots, sr.ok
    elif roots is None:
        ev, ok = _eigvals(cfg, gains)
    else:
        ev = np.asarray(roots, dtype=complex)
        ok = np.all(np.isfinite(ev), axis=1)
    P = gains.shape[0]
    out = {name: np.full(P, fill, dtype=dt) for name, (dt, fill) in VARIABLES.items()}
    if not np.any(ok):
        return out
    g = gains[ok]
    v = ev[ok]
    sampled = cfg.sample_time is not None
    # structural zeros of the sampled loop (the held velocity, the delay state) are exact
    trivial = np.abs(v) < 1e-10 if sampled else np.zeros(v.shape, dtype=bool)
    T = float(cfg.sample_time) if sampled else 1.0  # type: ignore[arg-type]
    v1, drift, lam = _check_roots(cfg, pr, g, v, trivial, full_check)
    _, resolved, loose = _resolution(cfg, pr, v1, drift, trivial)
    # drift in rate units (sampled: d ln|z| / T = d|z| / (|z| T))
    if sampled:
        with np.errstate(over="ignore", divide="ignore"):
            drift_rate = drift / (np.maximum(np.abs(v1), 1e-300) * T)
    else:
        drift_rate = drift
    re = np.where(resolved, lam.real, -np.inf)
    i_dec = np.argmax(re, axis=1)
    rows = np.arange(v.shape[0])
    rate = re[rows, i_dec]
    any_res = np.isfinite(rate)
    # the verdict is converged when no unresolved value lies at or above the deciding one
    # (a spurious value far left, whose drift is meaningless, does not matter)
    above = np.any(~resolved & (lam.real >= rate[:, None] - np.abs(rate[:, None]) * 1e-9), axis=1)
    converged = any_res & ~above
    dec_drift = drift_rate[rows, i_dec]
    # tail of the PDE loop
    if sampled:
        # ln(exp(-T b / 2)) / T without the exp (it underflows to 0 for Kelvin-Voigt modes)
        tail = np.full(v.shape[0], pr.tail_rate)
    else:
        n_from = max(3, cfg.n_modes // 2)
        tail = _tails(cfg.params, g[:, 0], n_from, np.where(any_res, rate, np.nan))
    with np.errstate(invalid="ignore"):
        sup = np.fmax(np.where(any_res, rate, np.nan), tail)
    decay = -sup
    tol = np.maximum(TOLERANCE, np.where(np.isfinite(dec_drift), dec_drift, np.inf))
    stable = converged & (decay > tol)
    # vibration metrics: oscillatory values resolved to 1e-3 (display accuracy)
    osc = loose & _oscillatory(lam)
    with np.errstate(invalid="ignore", divide="ignore"):
        zeta = np.where(osc, -lam.real / np.abs(lam), np.inf)
    j = np.argmin(zeta, axis=1)
    zmin = zeta[rows, j]
    wl = np.where(np.isfinite(zmin), np.abs(lam[rows, j].imag), np.nan)
    # an oscillatory value that is not resolved and less damped than zmin could be the
    # least damped one (a mode the N-mode model misplaces): zmin is then undecided.
    # _check_roots checked every value whose N-mode damping lies at or below zmin.
    with np.errstate(invalid="ignore", divide="ignore"):
        z_un = np.where(~loose & _oscillatory(lam), -lam.real / np.abs(lam), np.inf).min(axis=1)
    z_undecided = z_un < zmin
    zmin = np.where(np.isfinite(zmin), zmin + 0.0, np.nan)  # + 0.0: no -0.0 on the axis
    rv = np.where(osc, lam.real, -np.inf).max(axis=1)
    reason = np.where(converged, 0, 1).astype(np.int8)
    reason = np.where(converged & (tail >= np.where(any_res, rate, -np.inf)), 3, reason)
    reason = np.where((reason == 0) & ~(np.isfinite(zmin) & np.isfinite(rv)), 4, reason)
    reason = np.where((reason == 0) & z_undecided, 5, reason)
    out["rate"][ok] = np.where(any_res, rate, np.nan)
    out["decay_rate"][ok] = decay
    out["rate_vibration"][ok] = np.where(np.isfinite(rv), rv, np.nan)
    out["stable"][ok] = stable
    out["converged"][ok] = converged
    out["zeta_min"][ok] = zmin
    out["omega_least"][ok] = wl
    out["reason"][ok] = reason
    return out


def map_point(
    params: ArmParams,
    gains: Any,
    sample_time: float | None = None,
    n_modes: int = 16,
    residual: bool = True,
    delay: bool = False,
) -> dict[str, float]:
    """One map point, computed the same way as the map (for spot checks)."""
    cfg = MapConfig(params, n_modes, residual, sample_time, delay)
    g = np.asarray(Gains.of(gains).as_array(), dtype=float)
    out = compute_chunk(cfg, g[None, :])
    return {k: (v[0].item() if hasattr(v[0], "item") else v[0]) for k, v in out.items()}
