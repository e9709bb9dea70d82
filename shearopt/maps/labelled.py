"""Exact stable-set maps of 2-D gain slices, by labelling the regions the exact PDE
boundary cuts.

The D-decomposition curves of :func:`shearopt.boundary.stability_boundary` are where
a root of the closed-loop PDE crosses the imaginary axis; between them the number of
roots in the right half plane is constant. So a slice is classified by

1. cutting the grid graph: two neighbouring grid points are disconnected when a
   boundary curve, line or the k = 0 line passes between them. The curves are traced
   with adaptive refinement in omega until every chord near the grid is shorter than
   half a grid cell (an asymptote, where the 2 x 2 determinant changes sign, is never
   bridged);
2. labelling the connected components of what is left
   (:func:`scipy.sparse.csgraph.connected_components`);
3. one exact verdict (:func:`shearopt.spectrum.verdict.exact_verdict`: the verdict of
   :func:`shearopt.exact_spectrum`, proven complete, with the tail law of the high
   modes; a stable point is decided by one argument-principle count of the half plane
   Re s >= -1e-3 1/s) per region at a random point, and ``verify`` more random
   points per region as a check. If the exact verdicts inside a region disagree (a
   crossing the trace missed, e.g. above ``omega_max``), every point of that region is
   computed exactly, and the region is reported as ``fallback``.

The verdict is that of the untruncated PDE (exponential stability, with the tail law);
its cost is that of the curves plus a few exact spectra per region, almost nothing per
point. Points exactly on a curve are marginal (a root on the imaginary axis): they
carry the verdict of one side; no point of a finite grid is exactly on a curve except
by construction (for example k = 0 on the axis), and those are computed exactly.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import _validate as check
from ..boundary import crossing_points, stability_boundary
from ..params import ArmParams, Gains
from ..spectrum.verdict import exact_verdict

__all__ = ["exact_stable_map"]

Array = NDArray[Any]
_UNITS = {"k": "V m^2", "k1": "V m^-1", "k2": "V m^-1 s^-1"}


def _solve(
    params: ArmParams, fname: str, fval: float, axes: tuple[str, str], om: Array
) -> tuple[Array, Array, Array]:
    """Boundary points (a, b) and the 2 x 2 determinant (NaN where singular) at om."""

    a, b, det, ok, *_ = crossing_points(params, fname, fval, axes, om)
    return a, b, np.where(ok, det, np.nan)


def _index_coords(v: Array, axis: Array) -> Array:
    """Index coordinates, linearly extrapolated outside the axis (piecewise linear)."""
    n = axis.size
    if n == 1:
        return np.zeros_like(v)
    i = np.interp(v, axis, np.arange(n))
    lo, hi = v < axis[0], v > axis[-1]
    i = np.where(lo, (v - axis[0]) / (axis[1] - axis[0]), i)
    i = np.where(hi, n - 1 + (v - axis[-1]) / (axis[-1] - axis[-2]), i)
    return i


def _trace(
    params: ArmParams,
    fname: str,
    fval: float,
    axes: tuple[str, str],
    ax: Array,
    bx: Array,
    omega_max: float,
    n_omega: int,
    max_points: int,
) -> tuple[Array, Array, Array]:
    """Curve samples in index coordinates (x, y) and their frequencies, refined until
    every chord that comes near the grid is shorter than half a cell."""
    om = np.unique(
        np.concatenate(
            [
                np.geomspace(1e-3, omega_max, n_omega // 2),
                np.linspace(1e-3, omega_max, n_omega // 2),
            ]
        )
    )
    a, b, det = _solve(params, fname, fval, axes, om)
    nx, ny = ax.size, bx.size
    for _ in range(40):
        x, y = _index_coords(a, ax), _index_coords(b, bx)
        ok = np.isfinite(x[:-1]) & np.isfinite(x[1:]) & (np.sign(det[:-1]) == np.sign(det[1:]))
        near = (
            (np.minimum(x[:-1], x[1:]) <= nx)
            & (np.maximum(x[:-1], x[1:]) >= -1)
            & (np.minimum(y[:-1], y[1:]) <= ny)
            & (np.maximum(y[:-1], y[1:]) >= -1)
        )
        length = np.hypot(x[1:] - x[:-1], y[1:] - y[:-1])
        long = ok & near & (length > 0.5)
        # asymptotes (det changes sign) near the grid: refine them too, so the gap left
        # unbridged is as narrow as the frequency resolution allows
        pole = (
            np.isfinite(det[:-1]) & np.isfinite(det[1:]) & (np.sign(det[:-1]) != np.sign(det[1:]))
        )
        pole &= (om[1:] - om[:-1]) > 1e-12 * om[1:]
        todo = np.flatnonzero(long | (pole & near))
        if todo.size == 0 or om.size + todo.size > max_points:
            break
        mid = 0.5 * (om[todo] + om[todo + 1])
        am, bm, dm = _solve(params, fname, fval, axes, mid)
        order = np.argsort(np.concatenate([om, mid]))
        om = np.concatenate([om, mid])[order]
        a = np.concatenate([a, am])[order]
        b = np.concatenate([b, bm])[order]
        det = np.concatenate([det, dm])[order]
    x, y = _index_coords(a, ax), _index_coords(b, bx)
    return x, y, det


def _cut_by_segments(x: Array, y: Array, det: Array, nx: int, ny: int) -> tuple[Array, Array]:
    """Edges cut by the chords of one traced curve: h[i, j] joins (i, j)-(i+1, j),
    v[i, j] joins (i, j)-(i, j+1) (index coordinates)."""
    h = np.zeros((max(nx - 1, 0), ny), dtype=bool)
    v = np.zeros((nx, max(ny - 1, 0)), dtype=bool)
    ok = np.isfinite(x[:-1]) & np.isfinite(x[1:]) & (np.sign(det[:-1]) == np.sign(det[1:]))
    p = np.stack([x[:-1][ok], y[:-1][ok]], 1)
    q = np.stack([x[1:][ok], y[1:][ok]], 1)
    # nudge off the grid lines so that a crossing is counted once
    p = p + 1e-9
    q = q + 1e-9
    for lines_dim, edges, n_lines, n_along in ((1, h, ny, nx), (0, v, nx, ny)):
        # lines_dim: the coordinate that is constant on the grid lines crossed
        c0, c1 = p[:, lines_dim], q[:, lines_dim]
        lo = np.clip(np.ceil(np.minimum(c0, c1)), 0, n_lines).astype(np.int64)
        hi = np.clip(np.floor(np.maximum(c0, c1)), -1, n_lines - 1).astype(np.int64)
        cnt = np.maximum(hi - lo + 1, 0)
        if cnt.sum() == 0 or n_along < 2:
            continue
        seg = np.repeat(np.arange(cnt.size), cnt)
        lev = lo[seg] + (np.arange(cnt.sum()) - np.repeat(np.cumsum(cnt) - cnt, cnt))
        t = (lev - c0[seg]) / (c1[seg] - c0[seg])
        other = 1 - lines_dim
        pos = p[seg, other] + t * (q[seg, other] - p[seg, other])
        idx = np.floor(pos).astype(np.int64)
        keep = (idx >= 0) & (idx < n_along - 1)
        if lines_dim == 1:  # horizontal grid lines y = lev: cut h[idx, lev]
            edges[idx[keep], lev[keep]] = True
        else:  # vertical grid lines x = lev: cut v[lev, idx]
            edges[lev[keep], idx[keep]] = True
    return h, v


def _cut_by_function(f: Array) -> tuple[Array, Array]:
    """Edges across which the sign of f (on the nodes, shape (nx, ny)) changes."""
    s = f >= 0
    return s[1:, :] != s[:-1, :], s[:, 1:] != s[:, :-1]


def _verdict(params: ArmParams, g: Gains, omega_max: float) -> bool:
    """Exponential stability of the PDE loop at g: the verdict of the exact spectrum,
    decided by one argument-principle count where the loop is stable
    (:func:`shearopt.spectrum.verdict.exact_verdict`)."""

    return exact_verdict(params, g, omega_max=omega_max) == "exponentially stable"


def exact_stable_map(
    params: ArmParams,
    k: Any,
    k1: Any,
    k2: Any,
    omega_max: float = 2.0e4,
    n_omega: int = 4000,
    verify: int = 2,
    seed: int = 0,
    spectrum_omega_max: float = 1.0e4,
    fallback_limit: int = 2000,
) -> Any:
    """Exponential stability of the closed-loop PDE on a 2-D gain slice, exactly.

    Parameters
    ----------
    params : ArmParams
        The arm and loop, as :func:`shearopt.exact_spectrum` takes it (no modal damping).
    k, k1, k2 : float or 1-D array
        Two of them are axes, the third a scalar (the fixed gain). [V m^2], [V/m],
        [V/(m s)]
    omega_max : float
        Highest crossing frequency traced. [rad/s]
    n_omega : int
        Initial frequency samples (refined adaptively). [-]
    verify : int
        Exact spectra at extra random points per region, checking the labelling. [-]
    seed : int
        Seed of the random points. [-]
    spectrum_omega_max : float
        The strip of each exact spectrum (the tail law covers the rest). [rad/s]
    fallback_limit : int
        Largest region computed point by point when its verdicts disagree. [-]

    Returns
    -------
    xarray.Dataset over the two axes with ``stable`` (bool), ``region`` (int) and
    ``exact_points`` (bool: computed by an exact spectrum rather than labelled);
    attrs: regions, exact spectra used, seconds, method.
    """
    import xarray as xr
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    t0 = time.perf_counter()
    check.instance("params", params, ArmParams)
    if params.damping_ratio != 0:
        raise ValueError(
            "damping_ratio must be 0 [-] for the exact map (modal damping has no characteristic "
            "function); use viscous_damping [1/s] or kelvin_voigt [s]"
        )
    omega_max = check.real("omega_max", omega_max, "rad s^-1", positive=True)
    n_omega = check.integer("n_omega", n_omega, lo=16, hi=10_000_000)
    verify = check.integer("verify", verify, lo=0, hi=100)
    seed = check.integer("seed", seed, lo=0)
    spectrum_omega_max = check.real(
        "spectrum_omega_max", spectrum_omega_max, "rad s^-1", positive=True
    )
    fallback_limit = check.integer("fallback_limit", fallback_limit, lo=0)
    vals = {"k": k, "k1": k1, "k2": k2}
    arrays = {n: check.axis(n, v, _UNITS[n], max_size=4000) for n, v in vals.items()}
    free = [n for n in ("k", "k1", "k2") if np.ndim(vals[n]) > 0 and arrays[n].size > 1]
    if len(free) != 2:
        raise ValueError("exactly two of k, k1, k2 must be axes (1-D arrays) and one a scalar")
    fname = next(n for n in ("k", "k1", "k2") if n not in free)
    fval = float(arrays[fname][0])
    axes = (free[0], free[1])
    ax, bx = np.sort(arrays[axes[0]]), np.sort(arrays[axes[1]])
    nx, ny = ax.size, bx.size
    A, B = np.meshgrid(ax, bx, indexing="ij")

    bd = stability_boundary(
        params, {fname: fval}, axes, omega_max=omega_max, n_omega=max(n_omega, 20000)
    )
    x, y, det = _trace(params, fname, fval, axes, ax, bx, omega_max, n_omega, 4_000_000)
    h, v = _cut_by_segments(x, y, det, nx, ny)
    on_line = np.zeros((nx, ny), dtype=bool)
    for name, val in bd.lines:
        f = (A if name == axes[0] else B) - val
        hh, vv = _cut_by_function(f)
        h |= hh
        v |= vv
        on_line |= f == 0
    for ca, cb, c0, _w in bd.general_lines:
        f = ca * A + cb * B - c0
        hh, vv = _cut_by_function(f)
        h |= hh
        v |= vv
        on_line |= np.abs(f) <= 1e-12 * (abs(ca * A) + abs(cb * B) + abs(c0))
    # the graph of uncut edges
    node = np.arange(nx * ny).reshape(nx, ny)
    rows = np.concatenate([node[:-1, :][~h], node[:, :-1][~v]])
    cols = np.concatenate([node[1:, :][~h], node[:, 1:][~v]])
    graph = coo_matrix((np.ones(rows.size, dtype=np.int8), (rows, cols)), shape=(nx * ny, nx * ny))
    n_reg, labels = connected_components(graph, directed=False)
    labels = labels.reshape(nx, ny)
    rng = np.random.default_rng(seed)
    stable = np.zeros((nx, ny), dtype=bool)
    exact_pt = np.zeros((nx, ny), dtype=bool)
    n_exact = 0
    fallback = []

    def gains_at(i: int, j: int) -> Gains:
        d = {fname: fval, axes[0]: float(ax[i]), axes[1]: float(bx[j])}
        return Gains(d["k"], d["k1"], d["k2"])

    def point(i: int, j: int) -> bool:
        nonlocal n_exact
        n_exact += 1
        exact_pt[i, j] = True
        try:
            return _verdict(params, gains_at(i, j), spectrum_omega_max)
        except (ValueError, RuntimeError, ArithmeticError):
            return False  # no exact spectrum (e.g. k = 0: the fast root is at infinity)

    order = np.argsort(labels, axis=None, kind="stable")
    bounds = np.searchsorted(labels.ravel()[order], np.arange(n_reg + 1))
    for r in range(n_reg):
        members = order[bounds[r] : bounds[r + 1]]
        members = members[~on_line.ravel()[members]]
        if members.size == 0:
            continue
        pick = rng.choice(members, size=min(members.size, 1 + verify), replace=False)
        verdicts = [point(*divmod(int(m), ny)) for m in pick]
        if all(vv == verdicts[0] for vv in verdicts):
            stable.ravel()[members] = verdicts[0]
            continue
        if members.size > fallback_limit:
            raise RuntimeError(
                f"exact_stable_map: region {r} ({members.size} points) has disagreeing exact "
                "verdicts (a crossing the trace missed); raise omega_max [rad/s] or n_omega"
            )
        fallback.append(r)
        for m in members:
            i, j = divmod(int(m), ny)
            stable[i, j] = point(i, j)
    for i, j in zip(*np.nonzero(on_line)):
        stable[i, j] = point(int(i), int(j))
    ds = xr.Dataset(
        {
            "stable": ((axes[0], axes[1]), stable),
            "region": ((axes[0], axes[1]), labels.astype(np.int32)),
            "exact_points": ((axes[0], axes[1]), exact_pt),
        },
        coords={axes[0]: ax, axes[1]: bx, fname: fval},
        attrs={
            "method": "regions of the exact D-decomposition boundary, one exact spectrum per "
            "region plus verification points (shearopt.maps.labelled)",
            "regions": int(n_reg),
            "exact_spectra": int(n_exact),
            "fallback_regions": repr(fallback),
            "curve_points": int(x.size),
            "omega_max": omega_max,
            "seconds": time.perf_counter() - t0,
            "params": __import__("json").dumps(params.to_dict()),
        },
    )
    for n in (axes[0], axes[1], fname):
        ds[n].attrs["units"] = _UNITS[n]
    return ds
