"""Linear state-space models: the result of :meth:`ModalModel.linearize`."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

__all__ = ["LinearModel", "DiscreteModel"]


@dataclass(frozen=True)
class LinearModel:
    """x_dot = A x + B u, y = C x + D u, with named states, inputs and outputs.

    Units of each signal are given in ``units`` (name -> unit string).
    """

    A: NDArray[Any]
    B: NDArray[Any]
    C: NDArray[Any]
    D: NDArray[Any]
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]
    units: dict[str, str] = field(default_factory=dict, repr=False)
    origin: Any = field(default=None, repr=False, compare=False)
    """(model, gains) this linearization came from (``ModalModel.linearize``), which
    lets :meth:`spectrum` compute a second resolution; None for a user's system."""

    @property
    def n_states(self) -> int:
        return int(self.A.shape[0])

    def spectrum(self, drift_tol: float | None = None) -> Any:
        """Deprecated (0.3): :func:`shearopt.spectrum.discrete.linear_spectrum`. Removed
        in 0.4."""
        import warnings

        warnings.warn(
            "LinearModel.spectrum is deprecated and will be removed in 0.4: use "
            "shearopt.spectrum.discrete.linear_spectrum(lin)",
            DeprecationWarning,
            stacklevel=2,
        )
        # a deprecated forwarder: the one upward import of this module, until 0.4
        from .spectrum.discrete import linear_spectrum

        return linear_spectrum(self, drift_tol)

    def eigenvalues(self) -> NDArray[Any]:
        """Eigenvalues of A, sorted by imaginary part then real part. [s^-1]"""
        ev = np.linalg.eigvals(self.A)
        return ev[np.lexsort((ev.real, ev.imag))]

    def spectral_abscissa(self) -> float:
        """max Re(eigenvalue). [s^-1]"""
        return float(np.max(np.linalg.eigvals(self.A).real))

    def discretize(self, sample_time: float) -> DiscreteModel:
        """Exact zero-order-hold discretization with inputs held over each period.

        Parameters
        ----------
        sample_time : float
            Sampling period T > 0. [s]
        """
        if not (np.isfinite(sample_time) and sample_time > 0):
            raise ValueError(f"sample_time must be finite and > 0 [s], got {sample_time!r}")
        n, m = self.B.shape
        big = np.zeros((n + m, n + m))
        big[:n, :n] = self.A * sample_time
        big[:n, n:] = self.B * sample_time
        e = scipy.linalg.expm(big)
        return DiscreteModel(
            e[:n, :n],
            e[:n, n:],
            self.C.copy(),
            self.D.copy(),
            float(sample_time),
            self.state_names,
            self.input_names,
            self.output_names,
        )

    def output(self, name: str) -> tuple[NDArray[Any], NDArray[Any]]:
        """The (C row, D row) of one named output."""
        i = self.output_names.index(name)
        return self.C[i], self.D[i]

    def to_control(self) -> Any:
        """A python-control ``StateSpace`` (needs the ``control`` package)."""
        try:
            import control
        except ImportError as exc:  # pragma: no cover - depends on the environment
            raise ImportError("to_control() needs python-control: pip install control") from exc
        return control.ss(
            self.A,
            self.B,
            self.C,
            self.D,
            states=list(self.state_names),
            inputs=list(self.input_names),
            outputs=list(self.output_names),
        )


@dataclass(frozen=True)
class DiscreteModel:
    """x[j+1] = Ad x[j] + Bd u[j], y[j] = C x[j] + D u[j], period ``sample_time``. [s]"""

    Ad: NDArray[Any]
    Bd: NDArray[Any]
    C: NDArray[Any]
    D: NDArray[Any]
    sample_time: float
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]

    def eigenvalues(self) -> NDArray[Any]:
        return np.linalg.eigvals(self.Ad)

    def spectral_radius(self) -> float:
        return float(np.max(np.abs(np.linalg.eigvals(self.Ad))))

    def to_control(self) -> Any:
        """A discrete-time python-control ``StateSpace`` with ``dt = sample_time`` (needs
        the ``control`` package: ``pip install 'shearopt[control]'``)."""
        try:
            import control  # optional dependency
        except ImportError as exc:  # pragma: no cover - depends on the environment
            raise ImportError("to_control() needs python-control: pip install control") from exc
        return control.ss(
            self.Ad,
            self.Bd,
            self.C,
            self.D,
            self.sample_time,
            states=list(self.state_names),
            inputs=list(self.input_names),
            outputs=list(self.output_names),
        )
