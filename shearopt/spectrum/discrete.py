"""Spectra of the discretized loops (modal model, FEM) as :class:`Spectrum` objects.

Resolution check (the drift ratio of eigentools' ``CriticalFinder``, Dedalus
project): the eigenvalues are computed at two resolutions (N and 2N modes, or h
and h/2), and a value counts as resolved only when the other resolution has one
within ``drift_tol`` relative (|lambda_N - lambda_2N| / |lambda_N|). Spurious
values (the modal model's residual-mode real root, the FEM's top mesh pairs) move
between resolutions and are reported unresolved.

Slow roots (|lambda| below half the first modal frequency: the PI and drive
poles) are refined by Newton steps on the loop function D(s) of the model
(``ModalModel.loop_function``, ``FEMModel.loop_function``), a sum of
well-scaled terms, because dense eigensolvers on matrices of norm 1e10-1e14 lose
4-7 digits of them (measured in ``tests/test_spectrum.py``).

The tail (the high modes that no discretization holds) comes from the exact
asymptotics of the PDE loop (:mod:`shearopt.spectrum.asymptotics`). With modal
damping, which has no characteristic function, the law is the undamped chain
shifted by -zeta omega_n (first order in zeta), so it tends to -infinity.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..model import ModalModel, modal_damping
from ..params import ArmParams, Gains
from ..sampled import sampled_loop
from .asymptotics import Tail, tail_law
from .characteristic import Loop
from .exact import _tail
from .loop_gain import high_frequency_gain
from .result import DEFAULT_TOLERANCE, Spectrum

__all__ = [
    "drift",
    "discrete_spectrum",
    "pde_tail",
    "refine_roots",
    "modal_spectrum",
    "fem_spectrum",
    "linear_spectrum",
    "sampled_spectrum",
    "modal_delay_spectrum",
    "cheb_generator",
]

Array = NDArray[Any]

#: Relative drift between two resolutions below which a value counts as resolved. [-]
DRIFT_TOL = 1e-6


def drift(values: NDArray[Any], reference: NDArray[Any], floor: float) -> NDArray[Any]:
    """Absolute distance of each value to the nearest reference value. [s^-1]"""
    if reference.size == 0:
        return np.full(values.shape, np.inf)
    d = np.abs(values[:, None] - reference[None, :]).min(axis=1)
    return np.asarray(d)


def refine_roots(
    fn: Callable[[NDArray[Any]], NDArray[Any]],
    roots: NDArray[Any],
    iterations: int = 30,
    rtol: float = 1e-15,
) -> tuple[NDArray[Any], NDArray[Any]]:
    """Newton (secant-derivative) on a scalar analytic function from each root.

    Returns the refined roots and |last step|; roots that wander off (more than 1 %)
    are returned unchanged with an infinite step."""
    s = np.array(roots, dtype=complex)
    if s.size == 0:
        return s, np.zeros(0)
    start = s.copy()
    last = np.full(s.shape, np.inf)
    for _ in range(iterations):
        h = 1e-7 * np.maximum(np.abs(s), 1e-9)
        with np.errstate(all="ignore"):
            f0 = fn(s)
            df = (fn(s + h) - fn(s - h)) / (2 * h)
            step = f0 / df
        step = np.where(np.isfinite(step), step, 0.0)
        s = s - step
        last = np.abs(step)
        if np.all(last <= rtol * np.maximum(np.abs(s), 1e-300)):
            break
    bad = ~np.isfinite(s) | (np.abs(s - start) > 0.01 * np.maximum(np.abs(start), 1e-12))
    s = np.where(bad, start, s)
    last = np.where(bad, np.inf, last)
    # real parameters: a root that is real to round-off is real
    s = np.where(np.abs(s.imag) <= 1e-12 * np.abs(s), s.real + 0j, s)
    return s, last


def pde_tail(params: ArmParams, gains: Gains, n_from: int) -> Tail | None:
    """The law of the high modes of the PDE loop these parameters describe."""
    p = params.replace(voltage_limit=None)
    zeta = p.damping_ratio
    try:
        loop = Loop.of(p.replace(damping_ratio=0.0), gains)
    except ValueError:
        return None
    if p.input_delay > 0:
        hf = high_frequency_gain(p, gains)
        if hf["limsup"] >= 1.0:
            return Tail(
                "delay_unstable",
                float("inf"),
                float("inf"),
                n_from,
                "Re ~ ln|L(i omega)| / tau_d",
                "the input delay destabilises the high modes: limsup |L(i omega)| = "
                f"{hf['limsup']:.3g} >= 1 (Logemann-Rebarber-Weiss), so Re lambda -> +infinity "
                "along a chain of delay roots",
                {},
                {"loop_gain": {k: v for k, v in hf.items() if k != "peaks"}},
            )
        if zeta == 0:
            return _tail(loop, p, _omega_of(p, n_from))
        loop = Loop.of(p.replace(damping_ratio=0.0, input_delay=0.0), gains)
    t = tail_law(loop, max(3, n_from))
    if zeta == 0:
        return t
    # modal damping: first-order shift -zeta omega_n of every mode of the chain
    n = np.asarray(t.samples["n"])
    re = np.asarray(t.samples["re"]) - zeta * np.abs(np.asarray(t.samples["im"]))
    return replace(
        t,
        form="minus_infinity",
        limit=float("-inf"),
        sup_beyond=float(re.max()),
        closed_form="-zeta omega_n + (undamped law)",
        sentence=(
            f"Re lambda_n ~ -zeta omega_n + ({t.sentence}) -> -infinity (modal damping, "
            "first order in zeta): the high modes do not limit the decay rate"
        ),
        samples={"n": n.tolist(), "re": re.tolist(), "im": t.samples["im"]},
    )


def _omega_of(params: ArmParams, n: int) -> float:
    return math.sqrt(params.alpha) * ((n - 0.5) * math.pi / params.length) ** 2


def _sort(values: NDArray[Any], *arrays: NDArray[Any]) -> tuple[NDArray[Any], ...]:
    order = np.lexsort((values.real, np.abs(values.imag)))
    return (values[order], *[a[order] for a in arrays])


def discrete_spectrum(
    values: NDArray[Any],
    second: NDArray[Any],
    method: str,
    loop_fn: Callable[[NDArray[Any]], NDArray[Any]] | None,
    loop_fn_second: Callable[[NDArray[Any]], NDArray[Any]] | None,
    slow_radius: float,
    tail: Tail | None,
    drift_tol: float = DRIFT_TOL,
    info: dict[str, Any] | None = None,
) -> Spectrum:
    """Assemble a Spectrum from two resolutions (see the module docstring)."""
    v = np.asarray(values, dtype=complex).copy()
    w = np.asarray(second, dtype=complex).copy()
    step_v = np.zeros(v.shape)
    if loop_fn is not None:
        slow = np.abs(v) < slow_radius
        v[slow], step_v[slow] = refine_roots(loop_fn, v[slow])
    if loop_fn_second is not None:
        slow_w = np.abs(w) < slow_radius
        w[slow_w], _ = refine_roots(loop_fn_second, w[slow_w])
    scale = np.maximum(np.abs(v), slow_radius * 1e-6)
    d = drift(v, w, 0.0)
    resolved = d <= drift_tol * scale
    unc = np.maximum(d, np.where(np.isfinite(step_v), step_v, np.inf))
    v, resolved, unc = _sort(v, resolved, unc)
    band = _band(tail, v)
    return Spectrum(
        v,
        resolved,
        method,
        unc,
        tail,
        None,
        None,
        DEFAULT_TOLERANCE,
        {"drift_tol": drift_tol, "slow_radius": slow_radius, **(info or {})},
        band,
    )


def _band(tail: Tail | None, values: NDArray[Any]) -> float | None:
    """|s| up to which the discretization answers for the spectrum: below the first
    mode of the tail law (which covers the rest); None (everything) without a tail."""
    if tail is None or not tail.samples.get("re"):
        return None
    z = np.asarray(tail.samples["re"]) + 1j * np.asarray(tail.samples["im"])
    z = z[np.isfinite(z)]
    return float(np.min(np.abs(z))) if z.size else None


# ---------------------------------------------------------- the delayed modal loop
def _cheb(m: int) -> tuple[Array, Array]:
    """Chebyshev points x_j = cos(j pi / m) on [-1, 1] (x_0 = 1) and the differentiation
    matrix (Trefethen, Spectral Methods in MATLAB, 2000, cheb.m)."""
    j = np.arange(m + 1)
    x = np.cos(np.pi * j / m)
    c = np.where((j == 0) | (j == m), 2.0, 1.0) * (-1.0) ** j
    dx = x[:, None] - x[None, :]
    D = np.outer(c, 1.0 / c) / (dx + np.eye(m + 1))
    D -= np.diag(D.sum(axis=1))
    return x, D


def cheb_generator(A0: Array, b: Array, kc: Array, tau: float, m: int) -> Array:
    """The (n + m) x (n + m) pseudospectral generator of x' = A0 x + b v(t - tau),
    v = kc . x: the history w(theta) = v(t + theta) at theta_j = tau (x_j - 1) / 2,
    j = 1..m (w(0) = kc . x is algebraic)."""
    n = A0.shape[0]
    _, D = _cheb(m)
    D = D * (2.0 / tau)  # d/dtheta on [-tau, 0]
    G = np.zeros((n + m, n + m))
    G[:n, :n] = A0
    G[:n, n + m - 1] = b  # v(t - tau) = w(theta_m)
    G[n:, :n] = np.outer(D[1:, 0], kc)
    G[n:, n:] = D[1:, 1:]
    return G


def modal_delay_spectrum(
    model: ModalModel, gains: Gains, drift_tol: float = 1e-6, m: int | None = None
) -> Any:
    """The closed-loop spectrum of the modal model with the input delay, as a Spectrum
    (method 'modal'; see the module docstring)."""
    p = model.params
    tau = p.input_delay
    gains = Gains.of(gains)
    A0, b, C, _ = model.input_realization()
    kc = -np.array([gains.k1, gains.k2, gains.k]) @ C
    om_top = (
        float(model.coef.omega[-2]) if model.coef.omega.size > 1 else float(model.coef.omega[0])
    )
    m = m or int(min(400, max(24, math.ceil(2.0 * om_top * tau) + 16)))

    def roots(mm: int, mdl: ModalModel, a0: Array, bb: Array, kk: Array) -> Array:
        ev = np.linalg.eigvals(cheb_generator(a0, bb, kk, tau, mm))
        ev = ev[np.isfinite(ev)]
        pol, last = refine_roots(lambda s: mdl.loop_function(s, gains), ev)
        return np.asarray(pol[np.isfinite(last)])

    v = _unique(roots(m, model, A0, b, kc))
    v2 = _unique(roots(m + m // 2 + 8, model, A0, b, kc))
    # keep the values two Chebyshev resolutions agree on
    keep = np.array([np.min(np.abs(v2 - x)) <= 1e-9 * max(abs(x), 1.0) for x in v]) if v.size else v
    v = v[keep.astype(bool)] if v.size else v
    fine = model.second_resolution()
    A2, b2, C2, _ = fine.input_realization()
    kc2 = -np.array([gains.k1, gains.k2, gains.k]) @ C2
    w = _unique(roots(m, fine, A2, b2, kc2))
    tail = pde_tail(p, gains, max(3, model.n_modes // 2))
    return discrete_spectrum(
        v,
        w,
        "modal",
        None,
        None,
        0.0,
        tail,
        drift_tol,
        {
            "n_modes": model.n_modes,
            "second_n_modes": fine.n_modes,
            "chebyshev_points": m,
            "delay_method": "pseudospectral infinitesimal generator (Breda-Maset-Vermiglio)",
        },
    )


def _unique(v: Array, tol: float = 1e-9) -> Array:
    out: list[complex] = []
    for z in sorted(v, key=lambda z: (abs(z), z.imag)):
        if all(abs(z - o) > tol * max(abs(z), 1.0) for o in out):
            out.append(complex(z))
    return np.array(out, dtype=complex)


# ---------------------------------------------------- spectra of the discretizations
def modal_spectrum(model: Any, gains: Any, drift_tol: float = 1e-6) -> Spectrum:
    """The closed-loop eigenvalues of a :class:`~shearopt.model.ModalModel` as a
    :class:`~shearopt.Spectrum` (method 'modal'): a value is resolved when the 2N-mode
    model reproduces it to ``drift_tol`` relative; slow roots are refined on its loop
    function; ``decay_rate`` uses the PDE's law of the high modes. The linearization is
    about the origin (saturation inactive); with an input delay, the pseudospectral
    generator of the delay equation (:func:`modal_delay_spectrum`)."""
    if model.params.input_delay > 0:
        return modal_delay_spectrum(model, Gains.of(gains), drift_tol=drift_tol)  # type: ignore[no-any-return]
    g = Gains(*map(float, model._gain_vector(gains)))
    fine = model.second_resolution()
    v = np.linalg.eigvals(model._jac_a(g))
    w = np.linalg.eigvals(fine._jac_a(g))
    slow = 0.5 * float(model.modes.omega[0])
    tail = pde_tail(model.params, g, max(3, model.n_modes // 2))
    return discrete_spectrum(
        v,
        w,
        "modal",
        lambda s: model.loop_function(s, g),
        lambda s: fine.loop_function(s, g),
        slow,
        tail,
        drift_tol,
        {"n_modes": model.n_modes, "second_n_modes": fine.n_modes, "residual": model.residual},
    )


def fem_spectrum(model: Any, gains: Any, drift_tol: float = 1e-6) -> Spectrum:
    """The closed-loop eigenvalues of a :class:`~shearopt.fem.FEMModel` as a Spectrum
    (method 'fem'): resolved when the mesh with twice the elements reproduces them to
    ``drift_tol`` relative (the top mesh modes are discretization artefacts and are
    not); slow roots refined on its loop function; the PDE's law of the high modes as
    the tail."""
    gains = Gains.of(gains)
    fine = model.second_resolution()
    om, _ = model.structural_modes()
    tail = pde_tail(model.params, gains, max(3, model.n_elements // 4))
    return discrete_spectrum(
        model.eigenvalues(gains),
        fine.eigenvalues(gains),
        "fem",
        lambda x: model.loop_function(x, gains),
        lambda x: fine.loop_function(x, gains),
        0.5 * float(om[0]),
        tail,
        drift_tol,
        {"n_elements": model.n_elements, "second_n_elements": fine.n_elements},
    )


def linear_spectrum(lin: Any, drift_tol: float | None = None) -> Spectrum:
    """The eigenvalues of a :class:`~shearopt.linear.LinearModel` as a Spectrum. From
    ``ModalModel.linearize``: :func:`modal_spectrum` of its model and gains. For a
    system built by hand: method 'linear', every finite eigenvalue resolved (the system
    is finite), with the dense solver's backward-error bound eps ||A||, no tail."""
    if lin.origin is not None:
        model, gains = lin.origin
        kw = {} if drift_tol is None else {"drift_tol": drift_tol}
        return modal_spectrum(model, gains, **kw)
    ev = lin.eigenvalues()
    unc = np.full(ev.shape, 1e-15 * float(np.abs(lin.A).max(initial=0.0)))
    return Spectrum(ev, np.isfinite(ev), "linear", unc, info={"n_states": lin.n_states})


def _continuous_values(z: Array, T: float) -> Array:
    """ln(z) / T, a real negative z on the branch cut taken with Im = +0 (the Nyquist
    oscillation, as the maps take it). [s^-1]"""
    z = np.asarray(z, dtype=complex)
    cut = (z.real < 0) & (np.abs(z.imag) <= 1e-12 * np.abs(z))
    z = np.where(cut, z.real + 0j, z)
    return np.log(z) / T  # type: ignore[no-any-return]


def sampled_spectrum(
    params: ArmParams,
    gains: Any,
    sample_time: float,
    n_modes: int = 16,
    delay: bool = False,
    drift_tol: float = 1e-6,
) -> Spectrum:
    """The spectrum of the digital loop (measure at t_j, hold V over [t_j, t_j + T):
    :func:`shearopt.sampled.sampled_loop`) as a Spectrum (method 'sampled'), its values
    as continuous-time rates ln(z) / T [1/s] (a real negative z at +i pi / T).

    A value is resolved when the 2N-mode loop reproduces its z to ``drift_tol``
    relative. The modes beyond N are open-loop modes of the held arm to leading order,
    decaying like exp(-b_n T / 2) per period (b_n the modal damping coefficient): the
    tail's sup is -min b_n / 2 over the modes N..2N, 0 for an undamped arm (whose
    sampled loop is not exponentially stable in the PDE limit, and does not converge in
    N: see the README's limitations). The structural zeros of the loop (z = 0: the held
    velocity, the delay buffer, Kelvin-Voigt-damped modes, below 1e-10) are left out
    and counted in ``info``. Same decision rule as a sampled map point
    (:func:`shearopt.maps.map_point`)."""
    gains = Gains.of(gains)
    T = float(sample_time)
    p = params.replace(voltage_limit=None)
    fine_n = 2 * n_modes
    zs = [
        np.linalg.eigvals(sampled_loop(p, T, n, delay=delay).closed_loop(gains))
        for n in (n_modes, fine_n)
    ]
    zero = [np.abs(z) < 1e-10 for z in zs]
    v, w = (_continuous_values(z[~nz], T) for z, nz in zip(zs, zero))
    # drift in z (where the discretization acts), reported in rate units
    dz = drift(zs[0][~zero[0]], zs[1][~zero[1]], 0.0)
    resolved = dz <= drift_tol * np.maximum(np.abs(zs[0][~zero[0]]), 1e-9)
    unc = dz / (np.maximum(np.abs(zs[0][~zero[0]]), 1e-300) * T)
    mdl = ModalModel(p, fine_n)
    b = modal_damping(p, mdl.coef.omega[n_modes:fine_n])
    rate = float(-b.min() / 2) if b.size else 0.0
    tail = Tail(
        "constant" if rate < 0 else "zero",
        rate,
        rate,
        n_modes + 1,
        "-min b_n / 2 (open-loop decay of the held modes beyond N)",
        f"the modes beyond N = {n_modes} decay like their open-loop damping: Re >= {rate:.4g} 1/s"
        if rate < 0
        else "the modes beyond N are undamped: Re -> 0, not exponentially stable",
    )
    v, resolved, unc = _sort(v, resolved, unc)
    return Spectrum(
        v,
        resolved,
        "sampled",
        unc,
        tail,
        None,
        None,
        DEFAULT_TOLERANCE,
        {
            "sample_time": T,
            "n_modes": n_modes,
            "second_n_modes": fine_n,
            "delay": delay,
            "structural_zeros": int(zero[0].sum()),
            "drift_tol": drift_tol,
        },
        None,
    )
