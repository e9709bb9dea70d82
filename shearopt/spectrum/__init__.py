"""Spectra of the closed loop: the exact PDE spectrum from its characteristic function,
the asymptotic law of the high modes, and the drift-ratio spectra of the discretized
models (modal, FEM, delayed modal), all returned as one :class:`Spectrum` type.

Where the eigenvalues are computed: ``exact.exact_spectrum`` (the PDE),
``discrete.modal_spectrum``, ``discrete.fem_spectrum``, ``discrete.linear_spectrum``
and ``discrete.modal_delay_spectrum`` (its discretizations), ``verdict.exact_verdict``
(the verdict by argument-principle counts alone)."""
