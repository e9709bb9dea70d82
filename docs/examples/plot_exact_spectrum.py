"""
The exact spectrum of the closed loop
=====================================

The eigenvalues of the PDE loop at the paper's set-point gains, from the exact
characteristic function (:func:`shearopt.exact_spectrum`), against those of the
residual-mode modal model with N = 8 modes (:class:`shearopt.ModalModel`). The full
convergence study is ``shearopt reproduce`` (its spectrum section) and
:mod:`shearopt.convergence`.
"""

import matplotlib.pyplot as plt
import numpy as np

import shearopt as so
from shearopt.spectrum.discrete import modal_spectrum

p = so.ArmParams.paper()
g = so.Gains.paper_set_point()
exact = so.exact_spectrum(p, g, omega_max=5e3)
modal = modal_spectrum(so.ModalModel(p, n_modes=8), g)

print("three lowest modes (exact):", np.round(exact.oscillatory(3), 3))
print("decay rate of the PDE loop [1/s]:", exact.decay_rate)
print("exponentially stable:", exact.exponentially_stable)

fig, ax = plt.subplots(figsize=(6.4, 4.2))
ev = np.asarray(exact.values)
mv = np.asarray(modal.values)
ax.plot(ev.real, ev.imag, "o", mfc="none", ms=8, label="exact (PDE)")
ax.plot(mv.real, mv.imag, "x", label="modal model, N = 8")
ax.set_xlabel("Re [1/s]")
ax.set_ylabel("Im [rad/s]")
ax.set_ylim(0, 5e3)
ax.set_title("Closed-loop eigenvalues, paper's gains")
ax.legend()
fig.tight_layout()
