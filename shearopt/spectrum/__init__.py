"""Spectra of the closed loop: the exact PDE spectrum from its characteristic function,
the asymptotic law of the high modes, and the drift-ratio spectra of the discretized
models (modal, FEM), all returned as one :class:`Spectrum` type."""
