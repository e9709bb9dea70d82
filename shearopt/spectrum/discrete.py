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

from ..params import ArmParams, Gains
from .asymptotics import Tail, tail_law
from .characteristic import Loop
from .result import DEFAULT_TOLERANCE, Spectrum

__all__ = ["drift", "discrete_spectrum", "pde_tail", "refine_roots"]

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
        from ..delay import high_frequency_gain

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
            from .exact import _tail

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
