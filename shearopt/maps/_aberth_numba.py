"""The numba backend of :mod:`shearopt.maps.aberth`: the Aberth-Ehrlich sweeps of
all points in one compiled kernel (cached on disk by numba: compiled once per
machine). Plain Python until :func:`numba_kernel` compiles it; never called
uncompiled. Units and conventions as in :mod:`shearopt.maps.aberth`."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

Array = NDArray[Any]


#: a root's last Newton correction must be below this, relative (with x_floor). [-]
NEWTON_TOL = 1e-10


def _loop_arrays(lp: Any) -> tuple[Any, ...]:
    """The loop's structure as the kernels take it (continuous: modes, drag, drive;
    sampled: the rigid block and the modal coefficients, and which rigid states drive
    modes), in the order of the kernels' parameters after their own."""
    coupled = np.any(lp.modal[0] != 0, axis=(0, 1)) | np.any(lp.modal[2] != 0, axis=(0, 1))
    return (
        lp.om, lp.b, lp.w, lp.d, lp.rate, lp.drive, lp.tau, lp.c,
        lp.rpoles, lp.R, lp.b_r, lp.c_r, *lp.modal, coupled,
    )  # fmt: skip


def run_numba(
    nb: Any,
    lp: Any,  # aberth._Loop
    g: Array,
    z0: Array,
    prev: Array,
    iterations: int,
    rtol: float,
    sep: float,
) -> tuple[Array, Array, Array]:
    P, n = z0.shape
    z_in = np.ascontiguousarray(z0, dtype=np.complex128)
    z = np.empty_like(z_in)
    conv = np.zeros(P, dtype=np.bool_)
    its = np.zeros(P, dtype=np.int64)
    nb(
        lp.kind,
        g,
        z_in,
        z,
        prev,
        iterations,
        rtol,
        rtol * lp.floor,
        lp.floor,
        sep,
        lp.floor if lp.kind == 0 else 0.0,
        NEWTON_TOL,
        *_loop_arrays(lp),
        conv,
        its,
    )
    return z, conv, its


_NB: list[Any] = []


def numba_kernel() -> Any:
    """The compiled kernel, or None without numba (built once per process)."""
    if _NB:
        return _NB[0]
    try:
        import numba
    except ImportError:
        _NB.append(None)
        return None
    _NB.append(_compile(numba))
    return _NB[0]


def _compile(numba: Any) -> Any:
    """Compile the kernel functions below in place (module globals, so that numba's
    on-disk cache finds them: compiled once per machine, not per process)."""
    opts = dict(error_model="numpy", fastmath={"contract", "reassoc", "arcp", "nsz"})
    g = globals()
    # helpers inlined into the kernel (a call would pass and reference-count ~15 arrays)
    for name in ("_rcp", "_contract", "_newton_cont", "_newton_samp"):
        g[name] = numba.njit(inline="always", **opts)(g[name])
    g["_kernel"] = numba.njit(cache=True, **opts)(g["_kernel"])
    g["_newton_roots"] = numba.njit(cache=True, **opts)(g["_newton_roots"])
    return g["_kernel"]


def newton_roots(lp: Any, g: Array, rows: Array, x0: Array, iterations: int, rtol: float) -> Any:
    """Newton on f = prod_j (x - p_j) D(x) of loop ``lp`` (an ``aberth._Loop``) from each
    start x0[i] at the gains of point rows[i]: (roots, |last step|, inf where a step was
    not finite), the semantics of :func:`shearopt.structure.newton_batch` (a root stops
    once its step is <= rtol |x|), compiled; None without numba."""
    if numba_kernel() is None:
        return None
    x = np.ascontiguousarray(x0, dtype=np.complex128).copy()
    last = np.full(x.size, np.inf)
    order = np.argsort(rows, kind="stable")  # one gain contraction per point (sampled)
    xs = np.ascontiguousarray(x[order])
    # mypy cannot count *lp.modal (6 arrays)
    _newton_roots(  # type: ignore[call-arg]
        lp.kind,
        np.ascontiguousarray(g, dtype=float),
        np.ascontiguousarray(rows[order], dtype=np.int64),
        xs,
        last,
        int(iterations),
        float(rtol),
        *_loop_arrays(lp),
    )
    out = np.empty_like(x)
    out[order] = xs
    lst = np.empty_like(last)
    lst[order] = last
    return out, lst


# The numba kernels (plain Python until _compile; never called uncompiled). Units as in
# the module docstring; x is s [1/s] or z [-].


def _rcp(a):
    # 1 / a with one real division (NaN for a = 0; numba's complex division raises)
    m = a.real * a.real + a.imag * a.imag
    if 1e-280 < m < 1e280:
        t = 1.0 / m
        return complex(a.real * t, -a.imag * t)
    if a == 0:
        return complex(np.nan, np.nan)
    return 1.0 / a


def _contract(k, k1, k2, c_r, sa, sa0, sb, sb0, kc, A, A0, B, B0):
    # the gains of one point contracted into the sampled loop's coefficients (in place)
    nr = kc.size
    for r in range(nr):
        kc[r] = k1 * c_r[0, r] + k2 * c_r[1, r] + k * c_r[2, r]
    for j in range(A0.size):
        A0[j] = k1 * sa0[0, j] + k2 * sa0[1, j] + k * sa0[2, j]
        B0[j] = k1 * sb0[0, j] + k2 * sb0[1, j] + k * sb0[2, j]
        for r in range(nr):
            A[r, j] = k1 * sa[0, j, r] + k2 * sa[1, j, r] + k * sa[2, j, r]
            B[r, j] = k1 * sb[0, j, r] + k2 * sb[1, j, r] + k * sb[2, j, r]


def _newton_cont(x, k, k1, k2, om, b, w, d, rate, drive, tau, c):
    x2 = x * x
    psum = 0j
    zs = 0j
    dzs = 0j
    rig = x2 + d * x
    drig = 2.0 * x + d
    for i in range(om.size):
        inv = _rcp(x2 + b[i] * x + om[i] * om[i])
        dden = 2.0 * x + b[i]
        psum += dden * inv
        zs -= w[i] * rig * inv
        dzs -= w[i] * (drig - rig * dden * inv) * inv
    if rate:
        gs = x2
        dgs = 2.0 * x
    else:
        gs = x
        dgs = 1.0 + 0j
    if drive == 0:
        pd = x2
        dpd = 2.0 * x
    elif drive == 1:
        pd = (tau * x + 1.0) * x2
        dpd = 3.0 * tau * x2 + 2.0 * x
    else:
        pd = tau * x2 * x
        dpd = 3.0 * tau * x2
    D = pd + c * ((k1 * x + k2) + k * gs * zs)
    dD = dpd + c * (k1 + k * (dgs * zs + gs * dzs))
    return D * _rcp(D * psum + dD)


def _newton_samp(x, kc, A, A0, B, B0, trj, dtj, rpoles, R, b_r, coupled, S, u, du):
    # D = 1 + sum_r u_r (kc_r + x S_r + T_r) + x S0 + T0, with u = (x I - R)^-1 b_r and
    # S_r, T_r = sum_j (A_rj, B_rj) / det_j(x) (see _sampled_coefficients); R is
    # lower triangular (the rigid states in dependency order), rpoles its diagonal
    nr = R.shape[0]
    for r in range(nr):  # forward substitution: u, then du = -(x I - R)^-1 u
        t = b_r[r] + 0j
        for q in range(r):
            t += R[r, q] * u[q]
        u[r] = t * _rcp(x - rpoles[r])
    for r in range(nr):
        t = -u[r]
        for q in range(r):
            t += R[r, q] * du[q]
        du[r] = t * _rcp(x - rpoles[r])
    psum = 0j
    for r in range(rpoles.size):
        psum += _rcp(x - rpoles[r])
    # per mode 1 / det_j and its derivative, then the contractions with A, B (nr, m)
    x2 = x * x
    s0 = 0j
    s0d = 0j
    t0 = 0j
    t0d = 0j
    for j in range(trj.size):
        tj = 2.0 * x - trj[j]
        e = _rcp(x2 - trj[j] * x + dtj[j])
        ed = -tj * e * e
        psum += tj * e
        S[j] = e
        S[trj.size + j] = ed
        s0 += A0[j] * e
        s0d += A0[j] * ed
        t0 += B0[j] * e
        t0d += B0[j] * ed
    D = 1.0 + x * s0 + t0
    dD = s0 + x * s0d + t0d
    m = trj.size
    for r in range(nr):
        if not coupled[r]:  # no modal coupling (x and I: only v and the buffers drive modes)
            D += u[r] * kc[r]
            dD += du[r] * kc[r]
            continue
        sr = 0j
        srd = 0j
        tr = 0j
        trd = 0j
        for j in range(m):
            e = S[j]
            ed = S[m + j]
            sr += A[r, j] * e
            srd += A[r, j] * ed
            tr += B[r, j] * e
            trd += B[r, j] * ed
        gr = kc[r] + x * sr + tr
        D += u[r] * gr
        dD += du[r] * gr + u[r] * (sr + x * srd + trd)
    return D * _rcp(D * psum + dD)


def _kernel(
    kind,
    g,
    z_in,
    z,
    prev,
    maxit,
    rtol,
    atol,
    floor,
    sep,
    sep_floor,
    ntol,
    om,
    b,
    w,
    d,
    rate,
    drive,
    tau,
    c,
    rpoles,
    R,
    b_r,
    c_r,
    sa,
    sa0,
    sb,
    sb0,
    trj,
    dtj,
    coupled,
    conv,
    its,
):
    P, n = z_in.shape
    nr = R.shape[0]
    m = trj.size
    u = np.empty(nr, np.complex128)
    du = np.empty(nr, np.complex128)
    S = np.empty(2 * m, np.complex128)
    kc = np.empty(nr)
    A = np.empty((nr, m))
    B = np.empty((nr, m))
    A0 = np.empty(m)
    B0 = np.empty(m)
    done = np.empty(n, np.bool_)
    last = np.empty(n)
    srep = np.empty(n)  # sum_j |1/(x_i - x_j)|_1 at the last Aberth step of root i
    mag2 = np.empty(n)  # |x_i|^2 (the separation check)
    x = np.empty(n, np.complex128)
    top = np.empty(P, np.int64)
    srcs = np.full(P, -1, np.int64)  # the point each one started from (-1: dense seed)
    for pt in range(P):
        top[pt] = pt if prev[pt] < 0 else top[prev[pt]]
    for pt in range(P):
        k = g[pt, 0]
        k1 = g[pt, 1]
        k2 = g[pt, 2]
        if kind == 1:  # the point's gains contracted into the modal coefficients
            _contract(k, k1, k2, c_r, sa, sa0, sb, sb0, kc, A, A0, B, B0)
        # start from the nearest ancestor that passed; the seed's dense values if none
        src = prev[pt]
        while src >= 0 and not conv[src]:
            src = prev[src]
        # secant predictor: when src itself started from pp and the two gain steps are
        # collinear, extrapolate root by root (same order along the chain): the start
        # error drops from O(h) to O(h^2), one sweep fewer
        t = 0.0
        pp = srcs[src] if src >= 0 else -1
        if pp >= 0:
            num = 0.0
            den = 0.0
            for q in range(3):
                num += (g[pt, q] - g[src, q]) * (g[src, q] - g[pp, q])
                den += (g[src, q] - g[pp, q]) ** 2
            if den > 0.0:
                t = num / den
                res = 0.0
                big = 0.0
                for q in range(3):
                    dq = g[pt, q] - g[src, q]
                    res += (dq - t * (g[src, q] - g[pp, q])) ** 2
                    big += dq * dq
                if not (res <= 1e-20 * big and 0.0 < t <= 2.0):
                    t = 0.0
        srcs[pt] = src
        for i in range(n):
            if src < 0:
                x[i] = z_in[top[pt], i]
            elif t > 0.0:
                x[i] = z[src, i] + t * (z[src, i] - z[pp, i])
            else:
                x[i] = z[src, i]
            done[i] = False
            last[i] = np.inf
            srep[i] = np.inf
        ok = True
        for i in range(n):
            if not (np.isfinite(x[i].real) and np.isfinite(x[i].imag)):
                ok = False
        if not (np.isfinite(k) and np.isfinite(k1) and np.isfinite(k2)):
            ok = False
        used = 0
        if ok:
            nudges = 0
            for _ in range(maxit):
                used += 1
                active = 0
                for i in range(n):
                    if done[i]:
                        continue
                    xi = x[i]
                    if kind == 0:
                        N = _newton_cont(xi, k, k1, k2, om, b, w, d, rate, drive, tau, c)
                    else:
                        N = _newton_samp(
                            xi, kc, A, A0, B, B0, trj, dtj, rpoles, R, b_r, coupled, S, u, du
                        )
                    if (abs(N.real) + abs(N.imag)) * srep[i] < 1e-6:
                        # the Aberth term changes this step by < 1e-6 relative (bound from
                        # the last sum, roots moving by far less than their spacing):
                        # a Newton step, within 1e-6 |N| of the Aberth one
                        step = N
                        srep[i] *= 2.0  # recompute it now and then
                    else:
                        s = 0j
                        s_abs = 0.0
                        for j in range(n):
                            if j != i:
                                rj = _rcp(xi - x[j])
                                s += rj
                                s_abs += abs(rj.real) + abs(rj.imag)
                        srep[i] = s_abs
                        step = N * _rcp(1.0 - N * s)
                    if not (np.isfinite(step.real) and np.isfinite(step.imag)):
                        # on a pole or an overflow: nudge and go on (a few times)
                        nudges += 1
                        x[i] = xi + floor * 1e-3 * (1.0 + 1.0j)
                        active += 1
                        continue
                    xn = xi - step
                    x[i] = xn
                    last[i] = abs(N)
                    a = abs(step)
                    if a <= rtol * abs(xn) or a <= atol:
                        done[i] = True
                    else:
                        active += 1
                if active == 0 or nudges > 4 * n:
                    break
            for i in range(n):
                if not done[i]:
                    ok = False
                elif not (last[i] <= ntol * max(abs(x[i]), floor)):
                    ok = False
            if ok:
                # |x_i - x_j| <= sep max(|x_i|, |x_j|, sep_floor), squared (no square
                # roots: this O(n^2) check cost a sixth of the kernel at n = 69) where
                # the squares are normal numbers (|x| in about [1e-130, 1e140])
                sep2 = sep * sep
                f2 = sep_floor * sep_floor
                for i in range(n):
                    mag2[i] = x[i].real * x[i].real + x[i].imag * x[i].imag
                for i in range(n):
                    if not ok:
                        break
                    xi = x[i]
                    ai = max(mag2[i], f2)
                    for j in range(i + 1, n):
                        big = max(ai, mag2[j])
                        if 1e-260 < big < 1e280:
                            dr = xi.real - x[j].real
                            di = xi.imag - x[j].imag
                            close = dr * dr + di * di <= sep2 * big
                        else:  # the squares would underflow or overflow: as before
                            close = abs(xi - x[j]) <= sep * max(abs(xi), abs(x[j]), sep_floor)
                        if close:
                            ok = False
                            break
        for i in range(n):
            z[pt, i] = x[i]
        conv[pt] = ok
        its[pt] = used


def _newton_roots(
    kind, g, rows, x, last, maxit, rtol, om, b, w, d, rate, drive, tau, c, rpoles, R, b_r,
    c_r, sa, sa0, sb, sb0, trj, dtj, coupled,
):  # fmt: skip
    # Newton steps N = f/f' on every start x[i] (in place; rows sorted by point)
    nr = R.shape[0]
    m = trj.size
    u = np.empty(nr, np.complex128)
    du = np.empty(nr, np.complex128)
    S = np.empty(2 * m, np.complex128)
    kc = np.empty(nr)
    A = np.empty((nr, m))
    B = np.empty((nr, m))
    A0 = np.empty(m)
    B0 = np.empty(m)
    cur = -1
    for i in range(x.size):
        pt = rows[i]
        k = g[pt, 0]
        k1 = g[pt, 1]
        k2 = g[pt, 2]
        if kind == 1 and pt != cur:
            _contract(k, k1, k2, c_r, sa, sa0, sb, sb0, kc, A, A0, B, B0)
            cur = pt
        xi = x[i]
        for _ in range(maxit):
            if kind == 0:
                N = _newton_cont(xi, k, k1, k2, om, b, w, d, rate, drive, tau, c)
            else:
                N = _newton_samp(xi, kc, A, A0, B, B0, trj, dtj, rpoles, R, b_r, coupled, S, u, du)
            if not (np.isfinite(N.real) and np.isfinite(N.imag)):
                last[i] = np.inf
                break
            xi = xi - N
            a = abs(N)
            last[i] = a
            if a <= rtol * abs(xi):
                break
        x[i] = xi
