"""The exact spectrum of the closed-loop PDE (0.1.0 path; the code lives in
:mod:`shearopt.spectrum`: the characteristic function in ``characteristic``, the
proven-complete root finder in ``exact``, the asymptotic laws in ``asymptotics``). It
re-exports public names only; the pieces of the characteristic function are
``shearopt.spectrum.characteristic.F_exponential``, ``F_krylov``, ``F_scaled``, ``Loop``."""

from __future__ import annotations

from .spectrum.asymptotics import fast_real_estimate
from .spectrum.characteristic import characteristic_function, eigenfunction
from .spectrum.exact import exact_spectrum
from .spectrum.result import Spectrum as ExactSpectrum

__all__ = [
    "characteristic_function",
    "exact_spectrum",
    "ExactSpectrum",
    "eigenfunction",
    "fast_real_estimate",
]
