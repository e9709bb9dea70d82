"""The exact spectrum of the closed-loop PDE (0.1.0 path; the code lives in
:mod:`shearopt.spectrum`: the characteristic function in ``characteristic``, the
proven-complete root finder in ``exact``, the asymptotic laws in ``asymptotics``)."""

from __future__ import annotations

from .spectrum.asymptotics import fast_real_estimate
from .spectrum.characteristic import F_exponential as _F_exponential
from .spectrum.characteristic import F_krylov as _F_krylov
from .spectrum.characteristic import F_scaled as _F_scaled
from .spectrum.characteristic import Loop as _Loop
from .spectrum.characteristic import characteristic_function, eigenfunction
from .spectrum.exact import exact_spectrum
from .spectrum.result import Spectrum as ExactSpectrum

__all__ = [
    "characteristic_function",
    "exact_spectrum",
    "ExactSpectrum",
    "eigenfunction",
    "fast_real_estimate",
    "_F_exponential",
    "_F_krylov",
    "_F_scaled",
    "_Loop",
]
