# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Exploring shear force feedback with shearopt
#
# Pick an arm and gains, look at the closed-loop spectrum (exact and modal),
# the responses of the continuous and the 8 ms digital loop, and a map slice.
# Units are SI; k multiplies the root shear w'''(t, 0) [1/m^2].

# %% tags=["parameters"]
# Parameters (papermill-style: edit here, or set SHEAROPT_QUICK=0 for the full settings)
import os

QUICK = os.environ.get("SHEAROPT_QUICK", "1") != "0"  # small settings (what the tests run)

# %%
import numpy as np

import shearopt as so
from shearopt.maps import stability_map
from shearopt.plotting import plot_map_slice, plot_responses
from shearopt.simulation import simulate

params = so.ArmParams.paper().replace(damping_ratio=0.01)
gains = so.Gains(k=0.85, k1=79.2, k2=0.5)
n_modes = 8 if QUICK else 16

# %% [markdown]
# ## Spectrum
# The exact PDE spectrum needs the undamped arm; the modal model takes any damping.

# %%
exact = so.exact_spectrum(params.replace(damping_ratio=0.0), gains, omega_max=2000.0)
modal = so.ModalModel(params, n_modes).eigenvalues(gains)
print("exact, undamped:", np.round(exact.oscillatory(3), 4))
print(
    "modal, 1 % damping:",
    np.round(modal[modal.imag > 0][np.argsort(modal[modal.imag > 0].imag)][:3], 4),
)

# %% [markdown]
# ## Responses: continuous law against the 8 ms digital controller

# %%
cont = simulate(params, gains, 0.1, 2.0, n_modes=n_modes)
digi = simulate(
    params.replace(sensor="gauges"), gains, 0.1, 2.0, sample_time=0.008, n_modes=n_modes
)
fig = plot_responses(
    [
        {"t": cont.t, "y": 1e3 * cont.tip, "label": "continuous"},
        {"t": digi.t, "y": 1e3 * digi.tip, "label": "digital, 8 ms, gauges"},
    ],
    "tip [mm]",
    "set point 100 mm",
)
tip_settling = digi.metrics(after=1.0)["tip"]["SettlingTime"]
print("digital loop tip settling time (2 %):", tip_settling, "s")

# %% [markdown]
# ## A map slice: the digital loop over (k, k1)

# %%
n = 9 if QUICK else 41
ds = stability_map(
    params,
    k=np.linspace(0, 3, n),
    k1=np.linspace(1, 300, n),
    k2=0.5,
    sample_time=0.008,
    n_modes=n_modes,
    executor="serial",
    progress=False,
)
fig = plot_map_slice(ds, "k", "k1", var="zeta_min")
print("stable share of the slice:", float(ds.stable.mean()))
