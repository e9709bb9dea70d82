"""One result type for every spectrum shearopt computes: :class:`Spectrum`.

A value counts as *resolved* only when something independent confirms it: for
the exact spectrum, that it is a Newton-converged zero of the characteristic
function counted by the argument principle; for a discretization (modal model,
FEM), that a second resolution reproduces it (the "drift ratio" of eigentools'
``CriticalFinder``: |lambda_N - lambda_2N| / |lambda_N| below a tolerance).

Verdicts come from two fields only:

* ``abscissa``: max Re over the resolved values;
* ``decay_rate``: -sup Re over the whole spectrum of the PDE loop, i.e. the
  resolved values and the asymptotic law of the high modes that no
  discretization holds (:class:`~shearopt.spectrum.asymptotics.Tail`), so it is
  0 when the damping of the high modes vanishes, and -inf when they are
  unstable without bound.

``exponentially_stable`` is ``decay_rate > tolerance``, with the tolerance
stated in the result (default 1e-9 1/s, and never below the uncertainty of the
value that decides it). Stability verdicts anywhere in shearopt use these
fields, never unresolved values.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .asymptotics import Tail

__all__ = ["Spectrum", "DEFAULT_TOLERANCE"]

#: Absolute decay-rate tolerance of the exponential-stability verdict. [s^-1]
DEFAULT_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Spectrum:
    """Eigenvalues of the closed loop with their provenance and verdict.

    Attributes
    ----------
    values : ndarray of complex
        Eigenvalues, sorted by |Im| then Re. [s^-1]
    resolved : ndarray of bool
        Whether each value is confirmed (see the module docstring). [-]
    method : {'exact', 'modal', 'fem'}
        Where the values come from.
    uncertainty : ndarray
        Error estimate of each value: the last Newton step (exact) or the drift
        between resolutions (modal, FEM). [s^-1]
    tail : Tail or None
        The asymptotic law of the high modes of the PDE loop (None when the loop
        is not a PDE loop shearopt can analyse, e.g. a user's LinearModel).
    region : tuple or None
        (re_min, re_max, im_min, im_max) proven complete (exact only): every
        eigenvalue inside is in ``values``. [s^-1]
    counted : int or None
        Zeros counted in ``region`` by the argument principle (exact only).
    tolerance : float
        Decay-rate tolerance of ``exponentially_stable``. [s^-1]
    info : dict
        Resolutions, the far-field radius and how it was derived, excluded sets.
    band : float or None
        Radius |s| up to which a discretization answers for the spectrum (beyond it
        the tail law of the PDE does, and the discretization's own values there are
        artefacts: the FEM's top mesh pairs, the modal residual root, the delay
        generator's spurious high roots); an unresolved value inside it is
        *doubtful* and makes the verdict 'undecided' when taking it at face value
        would change the verdict. None: every unresolved value counts. [s^-1]
    """

    values: NDArray[Any]
    resolved: NDArray[Any]
    method: str
    uncertainty: NDArray[Any]
    tail: Tail | None = None
    region: tuple[float, float, float, float] | None = None
    counted: int | None = None
    tolerance: float = DEFAULT_TOLERANCE
    info: dict[str, Any] = field(default_factory=dict)
    band: float | None = None

    # -- compatibility with 0.1.0's ExactSpectrum -------------------------------------
    @property
    def eigenvalues(self) -> NDArray[Any]:
        """All values (0.1.0 name). [s^-1]"""
        return self.values

    @property
    def residual(self) -> NDArray[Any]:
        """Relative uncertainty |d lambda| / |lambda| of each value (0.1.0 name). [-]"""
        return np.asarray(self.uncertainty / np.maximum(np.abs(self.values), 1e-300))

    # -- selections -------------------------------------------------------------------
    def _sel(self, resolved_only: bool) -> NDArray[Any]:
        return self.values[self.resolved] if resolved_only else self.values

    def oscillatory(self, n: int | None = None, resolved_only: bool = True) -> NDArray[Any]:
        """Values with Im > 0 by increasing frequency (the first n). [s^-1]"""
        ev = self._sel(resolved_only)
        ev = ev[ev.imag > 0]
        ev = ev[np.argsort(ev.imag)]
        return ev if n is None else ev[:n]

    def real(self, resolved_only: bool = True) -> NDArray[Any]:
        """The real values, ascending. [s^-1]"""
        ev = self._sel(resolved_only)
        return np.sort(ev[ev.imag == 0].real)

    # -- verdicts ---------------------------------------------------------------------
    @property
    def abscissa(self) -> float:
        """max Re over the resolved values (nan if none). [s^-1]"""
        ev = self.values[self.resolved]
        return float(np.max(ev.real)) if ev.size else float("nan")

    @property
    def sup_real(self) -> float:
        """sup Re over the whole spectrum: resolved values and the tail. [s^-1]"""
        parts = [self.abscissa]
        if self.tail is not None:
            parts.append(self.tail.sup_beyond)
        parts = [p for p in parts if not math.isnan(p)]
        return float(max(parts)) if parts else float("nan")

    @property
    def decay_rate(self) -> float:
        """-sup Re over the whole spectrum of the PDE loop (0 when the high modes lose
        their damping; negative: a growth rate). [s^-1]"""
        return -self.sup_real

    @property
    def deciding_uncertainty(self) -> float:
        """Uncertainty of what decides the decay rate: the resolved value with the
        largest real part, or 0 when the tail law lies above it (or nothing is
        resolved in an exact spectrum, whose empty window holds no root at all, and a
        tail law is there: a law, not a computed value); inf otherwise (a
        discretization with nothing resolved decides nothing). [s^-1]"""
        tail = self.tail.sup_beyond if self.tail is not None else float("nan")
        if not np.any(self.resolved):
            return 0.0 if self.method == "exact" and not math.isnan(tail) else float("inf")
        i = int(np.argmax(np.where(self.resolved, self.values.real, -np.inf)))
        if not math.isnan(tail) and tail > float(self.values.real[i]):
            return 0.0
        return float(self.uncertainty[i])

    @property
    def doubtful(self) -> NDArray[Any]:
        """Unresolved values inside ``band``: they may be genuine (a second resolution
        did not confirm them, e.g. a drift just above the tolerance) and could decide
        the verdict. [bool per value]"""
        band = math.inf if self.band is None else self.band
        v = self.values
        with np.errstate(invalid="ignore"):
            near = np.abs(v) <= band
        return np.asarray(~self.resolved & np.isfinite(v) & near)

    @property
    def exponentially_stable(self) -> bool:
        """decay_rate > max(tolerance, uncertainty of the deciding value), and no
        doubtful value says otherwise (see :attr:`verdict`)."""
        return self.verdict == "exponentially stable"

    def _category(self, dr: float) -> str:
        tol = max(self.tolerance, self.deciding_uncertainty)
        if dr > tol:
            return "exponentially stable"
        if dr >= -tol:
            return "not exponentially stable"
        return "unstable"

    @property
    def verdict(self) -> str:
        """'exponentially stable', 'not exponentially stable' (sup Re = 0 within the
        tolerance: e.g. undamped high modes), 'unstable', or 'undecided': nothing is
        resolved, or a doubtful value (see :attr:`doubtful`) taken at face value would
        change the verdict (a second resolution did not confirm it, so it can be
        neither trusted nor ignored)."""
        dr = self.decay_rate
        if math.isnan(dr):
            return "undecided"
        out = self._category(dr)
        dv = self.values[self.doubtful]
        if dv.size and self._category(min(dr, -float(np.max(dv.real)))) != out:
            return "undecided"
        return out

    def verdict_line(self) -> str:
        """One line: the verdict with the decay rate and the tail law."""
        tail = f"; high modes: {self.tail.sentence}" if self.tail is not None else ""
        rate = self.decay_rate + 0.0  # + 0.0: no '-0'
        if rate > 0:
            head = f"decay rate {rate:.6g} 1/s"
        else:  # no decay: say how the whole spectrum grows, not a negative 'decay rate'
            sup = "+inf" if rate == -float("inf") else f"{-rate + 0.0:.6g} 1/s"
            head = f"no exponential decay: sup Re lambda = {sup} over the PDE's spectrum"
        return f"verdict: {self.verdict} ({head}, abscissa of the resolved values {self.abscissa:.6g} 1/s{tail})"

    # -- export -----------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        return {
            "method": self.method,
            "values_re": self.values.real.tolist(),
            "values_im": self.values.imag.tolist(),
            "resolved": self.resolved.tolist(),
            "uncertainty": self.uncertainty.tolist(),
            "abscissa": self.abscissa,
            "decay_rate": self.decay_rate,
            "exponentially_stable": self.exponentially_stable,
            "verdict": self.verdict,
            "band": self.band,
            "doubtful": int(np.sum(self.doubtful)),
            "tolerance": self.tolerance,
            "tail": None if self.tail is None else self.tail.to_dict(),
            "region": self.region,
            "counted": self.counted,
            "info": self.info,
        }

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), default=_json_default)

    def __len__(self) -> int:
        return int(self.values.size)


def _json_default(x: Any) -> Any:
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, complex):
        return [x.real, x.imag]
    return str(x)
