"""The divergence policy of every simulation (issue 21: no silent wrong answer), in one
place below the simulators that apply it: :func:`shearopt.simulation.simulate`,
:meth:`shearopt.fem.FEMModel.simulate` and
:meth:`shearopt.design.batched.BatchedLoop.simulate`.

A trace *diverges* at the first sample where it is non-finite or where |x| or |tip|
exceeds the bound ``BOUND_FACTOR`` (max |x_d| + l) [m] (1e3 times the largest distance
the reference and the arm span: no stable response of these loops comes near it, and it
is reached long before float64 overflows). ``on_divergence='raise'`` raises
RuntimeError (:func:`divergence_message`: the time, the bound and the growth rate);
``'flag'`` returns the result cut before that sample, flagged.

Independently, a loop is *unstable* when its linear part has a growing mode: spectral
abscissa > ``STABILITY_TOL`` max(1, max |lambda|) [1/s] for a continuous loop
(:func:`continuous_growth`; the relative tolerance is far above eig's backward error,
~1e-16 ||A||; at the paper's 16-mode spectral scale, 2.4e5 1/s, a rate below it,
2.4e-4 1/s, takes more than an hour to grow by e), or spectral radius >
1 + ``STABILITY_TOL`` for a sampled loop's one-period map (:func:`sampled_growth`).

This module imports nothing from the simulators or the plants: they import it.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from .params import ArmParams

__all__ = [
    "BOUND_FACTOR",
    "STABILITY_TOL",
    "ON_DIVERGENCE",
    "divergence_bound",
    "first_divergence",
    "continuous_growth",
    "sampled_growth",
    "growth_info",
    "divergence_message",
]

BOUND_FACTOR = 1e3
"""A trace diverges past |x| or |tip| > BOUND_FACTOR (max |x_d| + l). [-]"""
STABILITY_TOL = 1e-9
"""Relative tolerance of the eigenvalue test of ``unstable`` (see the module docstring). [-]"""
ON_DIVERGENCE = ("raise", "flag")
"""The values of every simulator's ``on_divergence`` argument."""


def divergence_bound(params: ArmParams, xd: Any) -> float:
    """The bound on |x| and |tip| past which a trace has diverged. [m]"""
    xd = np.asarray(xd, dtype=float)
    return BOUND_FACTOR * (float(np.max(np.abs(xd), initial=0.0)) + float(params.length))


def first_divergence(bound: float, positions: Any, others: Any = ()) -> int | None:
    """Index of the first sample where a position signal (|x|, |tip|) exceeds ``bound`` [m]
    or any signal is non-finite; None if there is none. Signals are 1-D on one grid."""
    bad = None
    with np.errstate(invalid="ignore"):
        for y in positions:
            b = ~(np.abs(y) <= bound)  # NaN fails the comparison: bad
            bad = b if bad is None else bad | b
        for y in others:
            b = ~np.isfinite(y)
            bad = b if bad is None else bad | b
    if bad is None or not bad.any():
        return None
    return int(np.argmax(bad))


def continuous_growth(A: NDArray[Any]) -> tuple[bool, float]:
    """(unstable, spectral abscissa [1/s]) of a continuous closed-loop matrix."""
    ev = np.linalg.eigvals(A)
    rate = float(np.max(ev.real))
    return rate > STABILITY_TOL * max(1.0, float(np.max(np.abs(ev)))), rate


def sampled_growth(M: NDArray[Any], T: float) -> tuple[NDArray[Any], NDArray[Any]]:
    """(unstable, growth rate ln(rho) / T [1/s]) of one-period maps M (P, n, n)."""
    rho = np.abs(np.linalg.eigvals(M)).max(axis=-1)
    with np.errstate(divide="ignore"):
        rate = np.log(rho) / T
    return rho > 1.0 + STABILITY_TOL, rate


def growth_info(rate: float, t_final: float) -> dict[str, float]:
    """``growth_rate`` [1/s] and ``growth`` e^(rate t_final) [-] (inf past float64)."""
    with np.errstate(over="ignore"):
        return {"growth_rate": rate, "growth": float(np.exp(rate * t_final))}


def divergence_message(what: str, t: float, bound: float, rate: float, unstable: bool) -> str:
    """The RuntimeError message of ``on_divergence='raise'``: when, which bound, and why."""
    why = (
        f"it is unstable with these gains (growth rate {rate:.4g} 1/s)"
        if unstable
        else f"the linear loop is stable (growth rate {rate:.4g} 1/s): check the saturation"
    )
    return (
        f"{what} diverged at t = {t:.4g} s (|x| or |tip| beyond {bound:.4g} m = "
        f"{BOUND_FACTOR:g} x (max |reference| + length), or non-finite): {why}; "
        "pass on_divergence='flag' for the trace up to there"
    )
