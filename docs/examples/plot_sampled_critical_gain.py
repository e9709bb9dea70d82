"""
The 8 ms digital loop caps the shear gain
=========================================

With the experiment's digital controller (sample time 8 ms, zero-order hold) and 1 %
modal damping, the loop is stable only for k below a critical gain
(:func:`shearopt.sampled.scan_shear_gain`). The spectral radius of the sampled loop
against k shows where it leaves the unit circle. ``studies/sampled_critical_gain.py``
is the full study (N-convergence, sensors, the undamped arm).
"""

import matplotlib.pyplot as plt
import numpy as np

import shearopt as so
from shearopt.sampled import sampled_loop, scan_shear_gain

p = so.ArmParams.paper().replace(damping_ratio=0.01)
scan = scan_shear_gain(p, n_modes=8, k_max=3.0)
print("critical shear gain k* (N = 8):", scan.critical_gain)

loop = sampled_loop(p, n_modes=8)
ks = np.linspace(0.0, 3.0, 121)
rho = [loop.spectral_radius(so.Gains(k=k, k1=79.2, k2=0.5)) for k in ks]

fig, ax = plt.subplots(figsize=(6.4, 4.0))
ax.plot(ks, rho)
ax.axhline(1.0, color="k", lw=0.8)
if scan.critical_gain is not None:
    ax.axvline(scan.critical_gain, color="C3", ls="--", label=f"k* = {scan.critical_gain:.3f}")
    ax.legend()
ax.set_xlabel("k [V m^2]")
ax.set_ylabel("spectral radius of the sampled loop [-]")
ax.set_title("8 ms loop, 1 % modal damping")
fig.tight_layout()
