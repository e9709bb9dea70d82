"""Convergence studies: modal eigenvalues against the exact PDE spectrum."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import _validate as check
from .model import ModalModel
from .params import ArmParams, Gains
from .spectrum.exact import exact_spectrum

__all__ = ["modal_convergence", "ConvergenceTable", "fit_order"]


def fit_order(ns: Any, errors: Any) -> float:
    """Least-squares slope p of log(error) = c - p log(N). [-]"""
    ns = np.asarray(ns, dtype=float)
    errors = np.asarray(errors, dtype=float)
    ok = errors > 0
    if ok.sum() < 2:
        return float("nan")
    return float(-np.polyfit(np.log(ns[ok]), np.log(errors[ok]), 1)[0])


@dataclass(frozen=True)
class ConvergenceTable:
    """Relative errors of the lowest oscillatory modal eigenvalues against the exact
    ones, for each N, and the fitted orders."""

    ns: NDArray[Any]
    exact: NDArray[Any]
    errors_plain: NDArray[Any]  # (len(ns), n_eig)
    errors_residual: NDArray[Any]
    order_plain: float
    order_residual: float

    def rows(self) -> list[list[str]]:
        out = []
        for i, n in enumerate(self.ns):
            out.append(
                [
                    str(int(n)),
                    f"{self.errors_plain[i].max():.3e}",
                    f"{self.errors_residual[i].max():.3e}",
                ]
            )
        return out


def modal_convergence(
    params: ArmParams,
    gains: Gains,
    ns: Any = (4, 8, 16, 32),
    n_eig: int = 3,
    floor: float = 1e-13,
) -> ConvergenceTable:
    """Errors of the n_eig lowest oscillatory eigenvalues for N in ns, plain series and
    residual form, with the order fitted over the N whose error is above ``floor``
    (round-off). [-]"""
    check.instance("params", params, ArmParams)
    gains = Gains.of(gains)
    if isinstance(ns, (str, bytes)) or not isinstance(ns, (list, tuple, np.ndarray)):
        raise check.InputTypeError(f"ns must be a sequence of mode counts [-], got {ns!r}")
    ns = [check.integer(f"ns[{i}]", n, lo=1, hi=2048) for i, n in enumerate(ns)]
    if len(ns) < 2:
        raise ValueError(f"ns needs at least two mode counts to fit an order [-], got {ns!r}")
    n_eig = check.integer("n_eig", n_eig, lo=1, hi=1000)
    floor = check.real("floor", floor, "-", lo=0.0)
    need = 1.3 * float(np.sqrt(params.alpha)) * ((n_eig + 0.5) * np.pi / params.length) ** 2
    ex = exact_spectrum(params, gains, omega_max=max(need, 500.0)).oscillatory(n_eig)
    ep: list[Any] = []
    er: list[Any] = []
    for n in ns:
        for residual, acc in ((False, ep), (True, er)):
            ev = ModalModel(params, int(n), residual=residual).eigenvalues(gains)
            ev = ev[ev.imag > 0]
            ev = ev[np.argsort(ev.imag)][:n_eig]
            acc.append(np.abs(ev - ex) / np.abs(ex))
    ep_a, er_a = np.array(ep), np.array(er)
    ns_a = np.asarray(ns)

    def order(errs: NDArray[Any]) -> float:
        worst = errs.max(axis=1)
        keep = worst > floor
        return fit_order(ns_a[keep], worst[keep])

    return ConvergenceTable(ns_a, ex, ep_a, er_a, order(ep_a), order(er_a))
